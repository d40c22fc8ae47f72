"""The model's equations as numeric functions (sympy's lambdify): the one numeric model.

Nothing here is emitted: the plan uses these functions to estimate the
states' nominal magnitudes, the verifier's reference simulation and ``bgconvert
plot`` integrate them, and the linear-systems package finds its operating
points with them (:func:`converters.linear.operating_point`).  One Newton
solve (:meth:`NumericModel.solve_z`) gives the algebraic unknowns to all of
them.  Table lookups become calls of the tables' own interpolation
(:mod:`converters.analysis.lookup`).
"""

from __future__ import annotations

import math

import numpy as np
import sympy
from sympy.core.relational import Relational
from sympy.functions.elementary.piecewise import ExprCondPair
from sympy.logic.boolalg import Boolean, BooleanFunction

from converters.analysis.api import parameter_substitution
from converters.analysis.canonical import add, mul
from converters.analysis.derivative import derivative, gradient
from converters.analysis.lookup import Interp, InterpSlope
from converters.analysis.model import SPARSE_STATES, TIME, EquationModel
from converters.analysis.subs import replace
from converters.printing.python import BgNumpyPrinter, BgPythonPrinter

#: Analytic ODE Jacobians are compiled up to this many states (beyond, the solver differences).
JACOBIAN_LIMIT = 60
#: Relative step of a one-sided difference: sqrt of the double precision.
FD_STEP = 2.0**-26
#: Newton's method on the algebraic unknowns stops when a step is below this, relative.
NEWTON_TOL = 1e-14
#: Newton's method gives up after this many steps.
NEWTON_STEPS = 100


# Rebuilt as they are: their constructors would simplify the conditions again.
_UNEVALUATED = (sympy.Min, sympy.Max, Relational, BooleanFunction)


#: Subtrees taller than this are computed first, as temporaries of the compiled function:
#: CPython refuses source nested deeper than 200 parentheses.
MAX_HEIGHT = 60


def prepare(exprs, symbols):
    """Return ``exprs`` ready for lambdify, the stand-in of each symbol, and the lookups' functions.

    One walk replaces ``symbols`` by stand-ins named ``_a0``, ``_a1``... (no
    name from the file becomes an identifier: file names cannot start with
    an underscore) and table lookups by calls of named functions, rebuilding
    conditionals unevaluated.  lambdify's own ``dummify`` uses ``xreplace``,
    which re-simplifies every Min, Max and Piecewise (minutes on an engine),
    and it applies to any argument that is a Dummy.  Subtrees taller than
    :data:`MAX_HEIGHT` become temporaries ``_h0``, ``_h1``..., returned as
    (symbol, expression) pairs in the order they must be computed.
    """
    dummies = {s: sympy.Symbol(f"_a{k}") for k, s in enumerate(symbols)}
    namespace: dict[str, object] = {}
    names: dict = {}
    memo: dict = dict(dummies)
    height: dict = {}
    temps: list = []

    def function_of(node):
        key = (type(node), node.args[0])
        if key not in names:
            data = node.args[0]
            name = f"bg_lookup_{len(names)}"
            names[key] = sympy.Function(name)
            # Scalars only: the compiled functions print conditionals as Python's.
            namespace[name] = data.value if isinstance(node, Interp) else data.slope
        return names[key]

    def walk(root):
        stack = [(root, False)]
        while stack:
            node, done = stack.pop()
            if node in memo:
                continue
            if not node.args:
                memo[node] = node
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if a not in memo)
                continue
            args = [memo[a] for a in node.args]
            if isinstance(node, (Interp, InterpSlope)):
                new = function_of(node)(args[1])
            elif all(a is b for a, b in zip(args, node.args)):
                new = node
            elif isinstance(node, (sympy.Piecewise, ExprCondPair)):
                new = sympy.Basic.__new__(type(node), *args)
            elif isinstance(node, _UNEVALUATED):
                new = node.func(*args, evaluate=False)
            elif node.func is sympy.Add:  # sympy's own sum, without flatten where it needs none
                new = add(*args)
            elif node.func is sympy.Mul:
                new = mul(*args)
            else:
                new = node.func(*args)
            h = 1 + max(height.get(a, 0) for a in args)
            if h > MAX_HEIGHT and isinstance(new, sympy.Expr) and not isinstance(new, Boolean):
                temp = sympy.Symbol(f"_h{len(temps)}")
                temps.append((temp, new))
                new, h = temp, 0
            memo[node] = new
            height[new] = h
        return memo[root]

    out = [walk(sympy.sympify(e)) if isinstance(e, sympy.Basic) else e for e in exprs]
    return out, [dummies[s] for s in symbols], namespace, temps


def lambdify(args, exprs, scalar: bool = False, cse: bool = True):
    """Compile sympy expressions to a Python function of ``args``.

    ``scalar`` functions use the math module: several times faster than
    numpy on single numbers, which is what the solver passes.  Otherwise
    numpy functions give ``inf`` and ``nan`` where ``math`` raises.  Either
    way a domain error (sqrt of a negative number, a division by zero) gives
    NaN.  ``cse`` shares common subexpressions: slower to compile, faster to
    run.  The expressions are printed by bgconvert's own printers, which
    print conditionals as they stand (sympy's would simplify them first).
    """
    single = not isinstance(exprs, (list, sympy.MatrixBase))
    shape = exprs.shape if isinstance(exprs, sympy.MatrixBase) else None
    flat = [exprs] if single else list(exprs)
    listed, dummies, namespace, temps = prepare(flat, list(args))
    settings = {"allow_unknown_functions": True}  # the lookups' functions
    printer = (BgPythonPrinter if scalar else BgNumpyPrinter)(None, settings=settings)
    source = _source(printer, dummies, temps, listed, single, shape, share=cse)
    # The text is bgconvert's printer's, of stand-ins named here (_a0, _h0, _c0...) and of
    # the math and numpy functions: no name or text from a file (as sympy's lambdify, whose
    # walks of the expressions, once per shared subtree, cost more than printing them).
    # The printers qualify every function (math.sin, numpy.sin): the modules are the scope
    # (a walk over numpy's names would import numpy.testing and its unittest).
    scope: dict = {"math": math, "numpy": np, "__builtins__": __builtins__, **namespace}
    exec(compile(source, "<bgconvert compiled equations>", "exec"), scope)  # noqa: S102
    fn = scope["_bg_compiled"]
    size = 1 if single else len(listed)

    def guarded(*values):
        try:
            with np.errstate(all="ignore"):
                out = fn(*values)
        except (ValueError, ZeroDivisionError, OverflowError, TypeError):
            return np.nan if single else np.full(shape or size, np.nan)
        return out if single or shape is None else np.asarray(out, dtype=float)

    return guarded


def _source(
    printer, dummies: list, temps: list, exprs: list, single: bool, shape, share: bool
) -> str:
    """The text of ``def _bg_compiled(<dummies>)`` returning ``exprs`` (one, a list or rows).

    The tall subtrees ``temps`` (:func:`prepare`) are computed first, in order;
    with ``share``, every subtree that occurs more than once
    (:func:`converters.printing.statements.lower`, one walk) is computed once,
    as ``_c<k>``, just before the first statement that reads it, and printed
    once.
    """
    from converters.printing.statements import first_uses, shared_values

    statements = [(t.name, sympy.sympify(e)) for t, e in temps] + [
        (None, sympy.sympify(e)) for e in exprs
    ]
    shared: set = set()
    if share:
        shared = shared_values([e for _, e in statements], MAX_HEIGHT)
    lines = [f"def _bg_compiled({', '.join(d.name for d in dummies)}):"]
    seen: set = set()
    printer.shared = {}

    def declare(root) -> None:
        for node in first_uses(root, shared, seen):
            name = f"_c{len(printer.shared)}"
            lines.append(f"    {name} = {printer.print_expr(node)}")
            printer.shared[node] = name

    values = []
    try:
        for name, e in statements:
            if shared:
                declare(e)
            text = printer.print_expr(e)
            if name is None:
                values.append(text)
            else:
                lines.append(f"    {name} = {text}")
    finally:
        printer.shared = {}
    if single:
        lines.append(f"    return {values[0]}")
    elif shape is not None:
        rows = [values[i * shape[1] : (i + 1) * shape[1]] for i in range(shape[0])]
        lines.append("    return [" + ", ".join("[" + ", ".join(r) + "]" for r in rows) + "]")
    else:
        lines.append("    return [" + ", ".join(values) + "]")
    return "\n".join(lines) + "\n"


def fix_jacobian(
    jac: np.ndarray, rates, t: float, x: np.ndarray, scale: np.ndarray, f0: np.ndarray | None = None
) -> np.ndarray:
    """Replace every column of ``jac`` that holds a non-finite entry by a difference quotient.

    The analytic derivative of ``sqrt``, ``abs``, ``sign`` or a fractional
    power is infinite or undefined at the law's singular point; there the
    column is ``(f(x + h e_j) - f(x)) / h`` with ``h = FD_STEP * max(|x_j|,
    scale_j)``, then with ``-h``, and 0 where neither is finite.  Every
    target does the same in its generated Jacobian.
    """
    bad = np.nonzero(~np.all(np.isfinite(jac), axis=0))[0]
    if bad.size == 0:
        return jac
    jac = np.array(jac, dtype=float)
    f0 = np.asarray(rates(t, x), dtype=float) if f0 is None else f0
    for j in bad:
        column = np.zeros(jac.shape[0])
        h = FD_STEP * max(abs(x[j]), scale[j])
        for step in (h, -h):
            xs = np.array(x, dtype=float)
            xs[j] += step
            trial = (np.asarray(rates(t, xs), dtype=float) - f0) / step
            if np.all(np.isfinite(trial)):
                column = trial
                break
        jac[:, j] = column
    return jac


class NumericModel:
    """Numeric rate, output and residual functions of an EquationModel.

    Parameters
    ----------
    model : EquationModel
        The analysis result.
    values : dict, optional
        Parameter overrides by name.
    extra_rates : list of sympy.Expr, optional
        More rates integrated beside the states (the verifier's energy integrals).
    scale : sequence of float, optional
        The states' nominal magnitudes, for the difference steps of
        :func:`fix_jacobian` (1 when not given).
    analytic_jacobian : bool
        Compile d(rates)/dx (up to :data:`JACOBIAN_LIMIT` states); False
        leaves :meth:`jacobian` to the solver's differences.
    cse : bool
        Share common subexpressions in the compiled functions (for many
        evaluations; False compiles faster for a few).
    """

    def __init__(
        self,
        model: EquationModel,
        values: dict[str, float] | None = None,
        extra_rates: list[sympy.Expr] | None = None,
        scale=None,
        analytic_jacobian: bool = True,
        cse: bool = True,
    ):
        self.model = model
        subs = parameter_substitution(model, values)
        self.subs = subs
        params = [p.symbol for p in model.parameters]
        # Parameters are arguments, not substituted: replacing symbols by
        # numbers in large laws costs more than compiling them.
        self.pv = tuple(float(subs[p]) for p in params)
        inputs = {u.symbol: u.value for u in model.inputs}

        def numeric(e):
            return replace(e, inputs)

        self.xs = [s.symbol for s in model.states]
        self.zs = [a.symbol for a in model.algebraics]
        args = [TIME] + self.xs + self.zs + params
        rates = [numeric(r) for r in model.derivatives] + [numeric(r) for r in extra_rates or []]
        self.n = len(self.xs)
        self.extra = len(extra_rates or [])
        self.scale = (
            np.ones(self.n + self.extra)
            if scale is None
            else np.concatenate([np.asarray(scale, dtype=float), np.ones(self.extra)])
        )
        self._rates = lambdify(args, rates, scalar=True, cse=cse)
        self._outputs = lambdify(
            args, [numeric(o.expr) for o in model.outputs], scalar=True, cse=cse
        )
        self.x0 = np.array(
            [float(replace(s.initial, subs)) for s in model.states] + [0.0] * self.extra,
            dtype=float,
        )
        self._inputs = (
            lambdify([TIME] + params, [u.value for u in model.inputs], scalar=True, cse=False)
            if model.inputs
            else None
        )
        if self.zs:
            residuals = [numeric(a.residual) for a in model.algebraics]
            self._residual = lambdify(args, residuals, scalar=True, cse=cse)
            # Only the structural nonzeros of d(residuals)/dz are compiled: a large loop's
            # local equations hold O(1) unknowns each.
            col = {z: j for j, z in enumerate(self.zs)}
            unknowns = set(col)  # once: a set per residual was quadratic in a large loop
            entries = [
                (i, col[z], derivative(g, z))
                for i, g in enumerate(residuals)
                for z in sorted(sympy.sympify(g).free_symbols & unknowns, key=str)
            ]
            self._rjac_rows = np.array([i for i, _, _ in entries], dtype=int)
            self._rjac_cols = np.array([j for _, j, _ in entries], dtype=int)
            self._rjac = lambdify(args, [e for _, _, e in entries], scalar=True, cse=cse)
            self.z = np.array([float(replace(a.guess, subs)) for a in model.algebraics])
        else:
            self.z = np.zeros(0)
        # Rows for the energy integrals too: a Jacobian that leaves them out
        # makes LSODA's corrector fail when their tolerance is tight.
        jac_x = None
        if analytic_jacobian and self.n <= JACOBIAN_LIMIT and not self.zs:
            # One walk per rate for all the states (the same partials as derivative()).
            wanted = frozenset(self.xs)
            rows = [gradient(r, wanted) for r in rates]
            jac_x = sympy.Matrix([[row.get(x, sympy.S.Zero) for x in self.xs] for row in rows])
        self._jac = lambdify(args, jac_x) if jac_x is not None else None

    def _residual_at(self, t: float, x, z) -> np.ndarray:
        return np.atleast_1d(np.asarray(self._residual(t, *x, *z, *self.pv), dtype=float))

    @property
    def has_jacobian(self) -> bool:
        """True when d(rates)/dx is compiled (:meth:`jacobian` gives it)."""
        return self._jac is not None

    def inputs(self, t: float) -> np.ndarray:
        """Return the inputs' values at time ``t``."""
        if self._inputs is None:
            return np.zeros(0)
        return np.atleast_1d(np.asarray(self._inputs(t, *self.pv), dtype=float))

    def _residual_jacobian(self, t: float, x, z, g: np.ndarray):
        m = len(self.zs)
        vals = np.atleast_1d(np.asarray(self._rjac(t, *x, *z, *self.pv), dtype=float))
        if m > SPARSE_STATES and np.all(np.isfinite(vals)):
            import scipy.sparse as sp  # on first use: most models never need it

            return sp.csc_matrix((vals, (self._rjac_rows, self._rjac_cols)), shape=(m, m))
        jac = np.zeros((m, m))
        np.add.at(jac, (self._rjac_rows, self._rjac_cols), vals)
        return fix_jacobian(
            jac, lambda tt, zz: self._residual_at(tt, x, zz), t, z, np.maximum(np.abs(z), 1.0), g
        )

    def solve_z(self, t: float, x) -> np.ndarray:
        """Return the algebraic unknowns at (t, x) by Newton's method, warm-started.

        The one Newton solve of the model's algebraic unknowns: dense below
        :data:`~converters.analysis.model.SPARSE_STATES` unknowns (a column
        whose derivative is not finite is differenced, as in every target),
        sparse LU above.

        Raises
        ------
        RuntimeError
            When the Jacobian is singular or the iteration does not converge.
        """
        z = self.z.copy()
        for _ in range(NEWTON_STEPS):
            g = self._residual_at(t, x, z)
            jac = self._residual_jacobian(t, x, z, g)
            try:
                if isinstance(jac, np.ndarray):
                    step = np.linalg.solve(jac, g)
                else:
                    import scipy.sparse.linalg as spla

                    step = spla.splu(jac).solve(g)
            except (np.linalg.LinAlgError, RuntimeError):
                raise RuntimeError(f"Newton's method met a singular Jacobian at t={t}") from None
            z = z - step
            if np.max(np.abs(step)) <= NEWTON_TOL * (1.0 + np.max(np.abs(z))):
                break
        else:
            raise RuntimeError(f"Newton's method did not converge at t={t}")
        self.z = z
        return z

    def rates(self, t: float, x) -> np.ndarray:
        """Return dx/dt (and the extra rates) at (t, x)."""
        xs = x[: self.n]
        z = self.solve_z(t, xs) if self.zs else ()
        return np.asarray(self._rates(t, *xs, *z, *self.pv), dtype=float).reshape(-1)

    def jacobian(self, t: float, x):
        """Return d(rates)/dx, non-finite columns differenced (None when not compiled)."""
        xs = x[: self.n]
        if self._jac is None:
            return None
        jac = np.asarray(self._jac(t, *xs, *self.pv), dtype=np.float64).reshape(
            self.n + self.extra, self.n
        )
        if self.extra:
            full = np.zeros((self.n + self.extra, self.n + self.extra))
            full[:, : self.n] = jac
            jac = full
        return fix_jacobian(jac, self.rates, t, np.asarray(x, dtype=float), self.scale)

    def outputs(self, t: np.ndarray, states: np.ndarray) -> dict[str, np.ndarray]:
        """Return every output on the grid ``t`` given the states (one column per time)."""
        result = {o.name: np.empty(len(t)) for o in self.model.outputs}
        names = [o.name for o in self.model.outputs]
        for k in range(len(t)):
            x = states[: self.n, k]
            z = self.solve_z(t[k], x) if self.zs else ()
            values = self._outputs(t[k], *x, *z, *self.pv)
            for name, v in zip(names, np.atleast_1d(values)):
                result[name][k] = float(v)
        return result
