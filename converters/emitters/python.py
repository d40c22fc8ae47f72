"""Emit a standalone Python module (numpy + scipy only) that simulates a model.

The module exposes ``PARAMS``, ``STATE_NAMES``, ``INPUT_NAMES``,
``EXTERNAL_INPUTS``, ``OUTPUT_NAMES``, ``BOND_NAMES``, ``NOMINAL``,
``param_values``, ``initial``, ``inputs``, ``rhs``, ``outputs``,
``jacobian``, ``breakpoints``, ``simulate`` and, for linear models, ``A``,
``B``, ``C``, ``D``.  Run as a script it writes the CSV of the file's
experiment.  The model-specific functions are printed from the plan
(:mod:`converters.plan`); the harness that integrates them
(``python_runtime.py.tmpl``) is the same text in every module.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import sympy
from sympy.printing.precedence import precedence

from converters.analysis.model import BOND_LIMIT, SPARSE_STATES, TIME, EquationModel
from converters.core.deep import run_deep
from converters.emitters.header import generated_header
from converters.plan import STIFF_RATIO, EmitPlan, csv_header
from converters.plan import algebraic as newton
from converters.plan.job import EmitJob
from converters.printing.naming import NameMap, comment_text
from converters.printing.python import NAMING, BgNumpyPrinter, BgPythonPrinter
from converters.printing.statements import deep_subtrees

#: Module-level names of the emitted file that do not start with an underscore;
#: mapped identifiers must avoid them (underscored names cannot be mapped ones).
MODULE_NAMES = (
    "A",
    "B",
    "C",
    "D",
    "PARAMS",
    "STATE_NAMES",
    "INPUT_NAMES",
    "EXTERNAL_INPUTS",
    "OUTPUT_NAMES",
    "BOND_NAMES",
    "BOND_HEADER",
    "ALGEBRAIC_NAMES",
    "EXPERIMENT",
    "NOMINAL",
    "CSV_HEADER",
    "MODEL_NAME",
    "IS_LINEAR",
    "param_values",
    "initial",
    "inputs",
    "rhs",
    "outputs",
    "jacobian",
    "breakpoints",
    "simulate",
    "write_csv",
    "main",
    "solve_ivp",
    "scipy",
    "np",
    "numpy",
    "math",
    "os",
    "sys",
    "argparse",
    "overrides",
    "SimulationError",
)
#: Module names the emitted file may not take: it would shadow them when run.
SHADOWED = frozenset(sys.stdlib_module_names) | {"numpy", "scipy", "sympy", "converters"}

_IND = "    "
#: The helpers the model's functions call (tables, schedules, Jacobian columns, Newton),
#: shared with the modules built on them (:mod:`converters.emitters.control`).
HELPERS = Path(__file__).with_name("python_helpers.py.tmpl")
_RUNTIME = Path(__file__).with_name("python_runtime.py.tmpl")


if TYPE_CHECKING:
    from converters.printing.base import MappedPrinter as _MemoBase
else:
    _MemoBase = object


class _Memo(_MemoBase):
    """Each distinct subexpression, symbol and number printed once per printer, sums term by term.

    A model's bond values share their terms (along a chain of junctions each
    sum holds the rest of the chain): printed afresh, every occurrence costs
    sympy's printing and precedence tests again.  A text depends only on the
    expression (the parentheses a parent needs are added by the parent), so
    it is kept; a subexpression that becomes a temporary (``shared``) is
    looked up before the memo, as in :class:`~converters.printing.base.MappedPrinter`.
    """

    def _print(self, expr, **kwargs):
        if kwargs:
            return super()._print(expr, **kwargs)
        if not getattr(expr, "args", None):
            if not (getattr(expr, "is_Symbol", False) or getattr(expr, "is_Number", False)):
                return super()._print(expr)
            # A symbol or a number, by its class too: Float(1.0) == Integer(1) in sympy.
            atoms = self.__dict__.setdefault("_atoms", {})
            key = (type(expr), expr)
            text = atoms.get(key)
            if text is None:
                text = atoms[key] = super()._print(expr)
            return text
        if self.shared:
            name = self.shared.get(expr)
            if name is not None:
                return name
        texts = self.__dict__.setdefault("_texts", {})
        text = texts.get(expr)
        if text is None:
            text = texts[expr] = super()._print(expr)
        return text

    def _print_Add(self, expr, order=None):
        # sympy's rule, each term's sign and parentheses found once per distinct term: a
        # leading minus becomes the operator; a term that binds looser, or a sum, is
        # parenthesised.
        addends = self.__dict__.setdefault("_addends", {})
        prec = precedence(expr)
        parts = []
        for term in self._as_ordered_terms(expr, order=order):
            found = addends.get((term, prec))
            if found is None:
                text = self._print(term)
                sign = "+"
                if text.startswith("-") and not term.is_Add:
                    sign, text = "-", text[1:]
                if precedence(term) < prec or term.is_Add:
                    text = f"({text})"
                found = addends[term, prec] = (sign, text)
            parts.extend(found)
        first = parts.pop(0)
        return ("" if first == "+" else first) + " ".join(parts)


class _PythonPrinter(_Memo, BgPythonPrinter):
    """The scalar printer of the module, memoised."""


class _NumpyPrinter(_Memo, BgNumpyPrinter):
    """The Jacobian's printer, memoised."""


def _free_symbols(exprs) -> set:
    """The free symbols of ``exprs``, each distinct subexpression looked at once.

    The bond values share most of their terms; ``free_symbols`` would walk
    each again for every sum that holds it.
    """
    used: set = set()
    seen: set = set()
    pending = list(exprs)
    while pending:
        e = pending.pop()
        if e in seen:
            continue
        seen.add(e)
        if e.is_Add or e.is_Mul or e.is_Pow:  # exactly the union of their arguments'
            pending.extend(e.args)
        else:
            used |= e.free_symbols
    return used


def _chunks(values, per_line=16):
    for k in range(0, len(values), per_line):
        yield ", ".join(values[k : k + per_line])


@dataclass
class _Context:
    """The identifiers, printers and plan one module is printed with."""

    plan: EmitPlan
    ids: dict[sympy.Symbol, str]
    tables: dict
    lines: list[str] = field(default_factory=list)

    def __post_init__(self):
        self.matrices = 0
        self.pr = _PythonPrinter(self.ids, self.tables)
        self.np = _NumpyPrinter(self.ids, self.tables)
        self.m = self.plan.model
        self.uindex = {s: k for k, s in enumerate(self.plan.u)}

    def out(self, *lines: str) -> None:
        self.lines.extend(lines)

    def ex(self, e) -> str:
        return self.pr.print_expr(e)

    def function(self, head: str, doc: str, body: list[str]) -> None:
        self.out("", "", f"def {head}:", f'{_IND}"""{doc}"""', *body)

    def unpack(self, exprs, *, z: bool, numeric: bool = False) -> list[str]:
        """Lines binding every parameter, state, input (and z) that ``exprs`` use.

        ``numeric`` binds them as numpy scalars, for the expressions of the
        numpy printer (IEEE results at singular points).
        """
        s = self.plan
        used = _free_symbols(exprs)
        wrap = (lambda v: f"_f64({v})") if numeric else (lambda v: v)
        lines = [
            f"{_IND}{self.ids[q]} = {wrap(f'p[{self.m.parameters[k].name!r}]')}"
            for k, q in enumerate(s.p)
            if q in used
        ]
        lines += [
            f"{_IND}{self.ids[v]} = {wrap(f'x[{k}]')}" for k, v in enumerate(s.x) if v in used
        ]
        lines += [
            f"{_IND}{self.ids[v]} = {wrap(f'u[{k}]')}" for k, v in enumerate(s.u) if v in used
        ]
        if z and s.z and (used & set(s.z)):
            lines.append(f"{_IND}_z = _solve_z(t, x, p, u)")
            lines += [f"{_IND}{self.ids[v]} = {wrap(f'_z[{k}]')}" for k, v in enumerate(s.z)]
        if numeric:
            lines.insert(0, f"{_IND}t = _f64(t)")
        return lines

    def defaults(self, *, inputs: bool = True) -> list[str]:
        lines = [f"{_IND}if p is None:", f"{_IND * 2}p = _DEFAULT"]
        if inputs:
            lines += [f"{_IND}if u is None:", f"{_IND * 2}u = inputs(t, p)"]
        return lines

    def matrix(self, entries, shape, name, sparse, numeric=False) -> list[str]:
        """Lines building the matrix ``name`` from (i, j, expr) entries."""
        if sparse:
            return self.sparse(entries, shape, name, numeric)
        lines = [f"{_IND}{name} = np.zeros({shape!r})"]
        lines += self.assign([(f"{name}[{i}, {j}]", e) for i, j, e in entries], numeric)
        return lines

    def sparse(self, entries, shape, name, numeric) -> list[str]:
        """A sparse matrix from its distinct coefficients and module-level index arrays.

        Large models repeat a few coefficients (a chain of identical cells has
        six for 50,000 entries): each is printed and evaluated once, and the
        positions are integer arrays built when the module is imported.
        """
        coef: dict = {}
        which = [coef.setdefault(e, len(coef)) for _, _, e in entries]
        self.matrices += 1
        const = f"_M{self.matrices}"
        ints = (
            ", ".join(str(i) for i, _, _ in entries),
            ", ".join(str(j) for _, j, _ in entries),
            ", ".join(map(str, which)),
        )
        self.out(
            "",
            f"#: Rows, columns and coefficient of every entry of a sparse {name}.",
            f"{const} = (" + ", ".join(f"np.array([{v}], dtype=np.int64)" for v in ints) + ")",
        )
        lines = [f"{_IND}_c = np.empty({len(coef)})"]
        lines += self.assign([(f"_c[{k}]", e) for e, k in coef.items()], numeric)
        lines += [
            f"{_IND}{name} = scipy.sparse.csc_matrix((_c[{const}[2]], ({const}[0], "
            f"{const}[1])), shape={shape!r})"
        ]
        return lines

    def assign(self, assignments, numeric=False, depth=1, names=None) -> list[str]:
        """Lines assigning each (target, expression): subtrees too deep for Python's
        parser (200 nested parentheses) first become temporaries ``_s1``, ``_s2``...

        ``names`` maps further symbols to their text (the bond values' slots)."""
        exprs = [e for _, e in assignments]
        temps = deep_subtrees(exprs)
        ids = {**self.ids, **names} if names else self.ids
        pr = (_NumpyPrinter if numeric else _PythonPrinter)(ids, self.tables)
        ind = _IND * depth
        lines = []
        for k, node in enumerate(temps):
            lines.append(f"{ind}_s{k + 1} = {pr.print_expr(node)}")
            pr.shared[node] = f"_s{k + 1}"
        lines += [f"{ind}{target} = {pr.print_expr(e)}" for target, e in assignments]
        return lines

    def vector(self, var: str, size: str, exprs, numeric=False) -> list[str]:
        return [f"{_IND}{var} = np.empty({size})"] + self.assign(
            [(f"{var}[{k}]", v) for k, v in enumerate(exprs)], numeric
        )


def _names(job: EmitJob, avoid: tuple[str, ...] = MODULE_NAMES) -> tuple[dict, dict]:
    _, ids = job.identifiers(NAMING, avoid=avoid)
    return {TIME: "t", **ids}, {}


def _preamble(c: _Context, src: str) -> None:
    c.out(
        *(f"# {line}" for line in generated_header(c.m, src, "python")),
        '"""Simulation module of a bond-graph model, generated by bgconvert.',
        "",
        "Needs only numpy and scipy.  Run ``python <this file> [--csv PATH] [--bonds]``",
        "to simulate the experiment of the source file and write its outputs as CSV.",
        "Parameters are passed as dicts keyed by the names used in the source file;",
        "see ``param_values`` for overriding them and ``simulate`` for inputs.",
        '"""',
        "",
        "import argparse",
        "import math",
        "import os",
        "import sys",
        "",
        "# One BLAS thread: on vectors of this size threads only wait for each other.",
        "os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')",
        "",
        "import numpy  # noqa: E402",
        "import numpy as np  # noqa: E402",
        "import scipy.sparse  # noqa: E402",
        "from scipy.integrate import solve_ivp  # noqa: E402",
        "",
    )


def _constants(c: _Context) -> None:
    m, s = c.m, c.plan
    c.out(
        f"MODEL_NAME = {m.name!r}",
        f"IS_LINEAR = {s.linear!r}",
        "#: Parameter values under the source file's names (dependent ones included).",
        "PARAMS = {",
    )
    for q in m.parameters:
        note = " ".join(
            x
            for x in (
                f"[{q.unit}]" if q.unit else "",
                "" if q.is_literal else "(dependent)",
                q.description or "",
            )
            if x
        )
        tail = f"  # {comment_text(note, 'python')}" if note else ""
        c.out(f"{_IND}{q.name!r}: {float(q.value)!r},{tail}")
    c.out("}")
    bonds = list(s.bonds.names)
    for label, items in (
        ("STATE_NAMES", [x.name for x in m.states]),
        ("INPUT_NAMES", [u.name for u in m.inputs]),
        ("EXTERNAL_INPUTS", [u.name for u in m.inputs if u.external]),
        ("OUTPUT_NAMES", [o.name for o in m.outputs]),
        ("BOND_NAMES", bonds),
        ("ALGEBRAIC_NAMES", [a.name for a in m.algebraics]),
    ):
        c.out(f"{label} = (", *(f"{_IND}{name!r}," for name in items), ")")
    e = m.experiment
    header = csv_header(m)
    extra = csv_header(m, tuple(bonds))[len(header) :]
    c.out(
        "#: The source file's experiment.  atol is relative to each state's nominal",
        "#: magnitude: the solver's absolute tolerances are atol * NOMINAL.",
        f"EXPERIMENT = {{'start': {float(e.start)!r}, 'stop': {float(e.stop)!r}, "
        f"'points': {int(e.points)!r}, 'rtol': {float(e.rtol)!r}, 'atol': {float(e.atol)!r}}}",
        "#: Each state's nominal magnitude, estimated from the model by bgconvert.",
        "NOMINAL = np.array([",
        *(f"{_IND}{row}," for row in _chunks([repr(float(v)) for v in s.nominal], 6)),
        "], dtype=float)",
        f"CSV_HEADER = {header!r}",
        f"BOND_HEADER = {extra!r}",
        f"_BONDS_NOTE = {_bonds_note(m)!r}",
        f"_N = {s.n}",
        f"_LARGE = {SPARSE_STATES}",
        f"_STIFF_RATIO = {STIFF_RATIO!r}",
        f"_NEWTON_ITERATIONS = {newton.MAX_ITERATIONS}",
        f"_NEWTON_TOL = {newton.STEP_TOL!r}",
        f"_NEWTON_BACKTRACK = {newton.BACKTRACK}",
        f"_NEWTON_FAILURE = {s.algebraic.failure()!r}",
        "_Z_LAST = [None]  # warm start of the Newton iteration: the last solution",
        "_f64 = np.float64",
    )


def _tables(c: _Context) -> None:
    for k, data in enumerate(c.plan.tables):
        name = f"_T{k}"
        c.tables[data] = name
        c.out(f"#: Table {comment_text(data.table_name, 'python')}: x, y and the slopes.")
        c.out(f"{name} = (")
        for values in (data.x, data.y, data.slopes):
            c.out(
                f"{_IND}np.array([",
                *(f"{_IND * 2}{row}," for row in _chunks([repr(v) for v in values], 6)),
                f"{_IND}], dtype=float),",
            )
        c.out(")")
    c.pr.tables = c.np.tables = c.tables


def _params(c: _Context) -> None:
    body = [
        f"{_IND}_given = dict(overrides or {{}})",
        f"{_IND}_unknown = sorted(set(_given) - set(PARAMS))",
        f"{_IND}if _unknown:",
        f"{_IND * 2}raise KeyError(f'unknown parameters: {{_unknown}}')",
        f"{_IND}_p = {{}}",
    ]
    for q in c.m.parameters:
        ident, key = c.ids[q.symbol], repr(q.name)
        if q.is_literal:
            body.append(f"{_IND}{ident} = _p[{key}] = float(_given.get({key}, PARAMS[{key}]))")
        else:
            body.append(
                f"{_IND}{ident} = _p[{key}] = (float(_given[{key}]) if {key} in _given"
                f" else {c.ex(q.expr)})"
            )
    body.append(f"{_IND}return _p")
    c.function(
        "param_values(overrides=None) -> dict",
        "Return all parameter values, dependent ones recomputed from the overrides.\n\n"
        f"{_IND}Parameters\n{_IND}----------\n{_IND}overrides : dict, optional\n"
        f"{_IND}    Values by source-file name; a dependent parameter given here is kept as given.\n"
        f"{_IND}",
        body,
    )
    c.out("", "", "_DEFAULT = param_values()")


def _vectors(c: _Context) -> None:
    m = c.m
    init = [st.initial for st in m.states]
    c.function(
        "initial(p=None) -> np.ndarray",
        "Return the initial state vector (order of STATE_NAMES).",
        c.defaults(inputs=False)
        + c.unpack(init, z=False)
        + c.vector("_x0", "_N", init)
        + [f"{_IND}return _x0"],
    )
    vals = [i.value for i in m.inputs]
    c.function(
        "inputs(t, p=None) -> np.ndarray",
        "Return the input values at time t (order of INPUT_NAMES); the test signal "
        "of a free input.",
        c.defaults(inputs=False)
        + c.unpack(vals, z=False)
        + c.vector("_u", str(len(vals)), vals)
        + [f"{_IND}return _u"],
    )
    f = list(m.derivatives)
    if c.plan.linear and c.plan.large:
        # The sparse matrices hold the equations: 20,000 lines would only slow the import.
        body = c.defaults() + [f"{_IND}return A(p) @ x + B(p) @ u"]
    else:
        body = c.defaults() + c.unpack(f, z=True) + c.vector("_dx", "_N", f) + [f"{_IND}return _dx"]
    c.function(
        "rhs(t, x, p=None, u=None) -> np.ndarray",
        "Return dx/dt at time t for state x, parameters p (a dict) and inputs u.",
        body,
    )
    y = [o.expr for o in m.outputs]
    c.function(
        "outputs(t, x, p=None, u=None) -> np.ndarray",
        "Return the outputs (order of OUTPUT_NAMES) at time t.",
        c.defaults() + c.unpack(y, z=True) + c.vector("_y", str(len(y)), y) + [f"{_IND}return _y"],
    )
    rec = c.plan.bonds
    # Each value after the ones it names (a junction's sum holds its neighbours' values).
    c.function(
        "_record_bonds(t, x, p=None, u=None) -> np.ndarray",
        "Return the effort and the flow of every bond (order of BOND_NAMES).",
        c.defaults()
        + c.unpack(rec.values, z=True)
        + [f"{_IND}_b = np.empty({len(rec.names)})"]
        + c.assign([(f"_b[{k}]", v) for k, v in rec.steps], names=rec.symbols(lambda k: f"_b[{k}]"))
        + [f"{_IND}return _b"],
    )


def _algebraics(c: _Context) -> None:
    alg = c.plan.algebraic
    nz = alg.size
    body = c.unpack(alg.residuals + [e for _, _, e in alg.gz], z=False, numeric=True)
    body += [f"{_IND}{c.ids[v]} = _f64(z[{k}])" for k, v in enumerate(alg.unknowns)]
    body += [f"{_IND}with np.errstate(all='ignore'):"]
    inner = c.vector("_g", str(nz), alg.residuals, numeric=True)
    # Sparse when large, as the states' Jacobian is: a loop of 8,000 unknowns (a ladder of
    # 2,000 R) gave a dense 512 MB matrix and a dense solve at every Newton step.
    inner += c.matrix(alg.gz, (nz, nz), "_gz", nz > SPARSE_STATES, numeric=True)
    body += [_IND + line for line in inner] + [f"{_IND}return _g, _gz"]
    c.function(
        "_residual(t, x, z, p, u)",
        "Return the algebraic residuals g and their Jacobian dg/dz (IEEE arithmetic).",
        body,
    )
    body = c.unpack(alg.guesses, z=False)
    body += [f"{_IND}return np.array([{', '.join(c.ex(v) for v in alg.guesses)}], dtype=float)"]
    c.function("_guess(t, x, p, u)", "Return the first guess of the algebraic unknowns.", body)


def _jacobian(c: _Context) -> None:
    s = c.plan
    n = s.n
    body = c.defaults()
    if s.linear:
        body += [f"{_IND}return A(p)"]
        doc = "Return d(rhs)/dx: the constant matrix A (sparse when large)."
    else:
        if s.z:
            nz = len(s.z)
            exprs = [e for _, _, e in s.fx + s.fz + s.gx + s.gz]
            inner = (
                c.matrix(s.fx, (n, n), "_fx", False, True)
                + c.matrix(s.fz, (n, nz), "_fz", False, True)
                + c.matrix(s.gx, (nz, n), "_gx", False, True)
                + c.matrix(s.gz, (nz, nz), "_gz", False, True)
                + [f"{_IND}_J = _fx - _fz @ np.linalg.solve(_gz, _gx)"]
            )
            doc = (
                "Return the Jacobian of the reduced ODE, fx - fz gz^-1 gx (implicit "
                "function theorem; dense), non-finite columns differenced."
            )
        else:
            exprs = [e for _, _, e in s.fx]
            inner = c.matrix(s.fx, (n, n), "_J", s.large, True)
            doc = (
                "Return d(rhs)/dx at time t (scipy.sparse when large); a column that is "
                "not finite at a law's singular point is differenced instead."
            )
        body += c.unpack(exprs, z=True, numeric=True)
        body += [f"{_IND}with np.errstate(all='ignore'):"]
        body += [_IND + line for line in inner]
        body += [
            f"{_IND}return _fix_columns(_J, lambda t_, x_: rhs(t_, x_, p, u), t, "
            "np.asarray(x, dtype=float))"
        ]
    c.function("jacobian(t, x, p=None, u=None)", doc, body)


def _state_space(c: _Context) -> None:
    s = c.plan
    n, nu, ny = s.n, len(s.u), len(c.m.outputs)
    for name, entries, shape in (
        ("A", s.a, (n, n)),
        ("B", s.b, (n, nu)),
        ("C", s.c, (ny, n)),
        ("D", s.d, (ny, nu)),
    ):
        body = c.defaults(inputs=False)
        body += c.unpack([e for _, _, e in entries], z=False)
        body += c.matrix(entries, shape, "_m", s.large)
        body += [f"{_IND}return _m"]
        c.function(
            f"{name}(p=None)",
            f"Return the state-space matrix {name} (scipy.sparse when large).",
            body,
        )


def _schedule(c: _Context) -> None:
    events = c.plan.events
    exprs = []
    for ev in events:
        exprs += [x for x in (ev.time, ev.period, ev.scale) if x is not None]
    at = [c.ex(ev.time) for ev in events if ev.kind == "at"]
    periodic = [f"({c.ex(ev.time)}, {c.ex(ev.period)})" for ev in events if ev.kind == "periodic"]
    knots = [
        f"({c.tables[ev.table]}, {c.ex(ev.time)}, {c.ex(ev.scale)})"
        for ev in events
        if ev.kind == "knots"
    ]
    body = c.defaults(inputs=False) + c.unpack(exprs, z=False)
    body += [
        f"{_IND}return _expand([{', '.join(at)}], [{', '.join(periodic)}],",
        f"{_IND}               [{', '.join(knots)}], start, stop)",
    ]
    c.function(
        "breakpoints(p=None, start=EXPERIMENT['start'], stop=EXPERIMENT['stop']) -> list",
        "Return the sorted instants in (start, stop) where an input or law jumps.",
        body,
    )


def _body(c: _Context) -> None:
    """The model's constants and functions, from ``MODEL_NAME`` to ``breakpoints``."""
    _constants(c)
    _tables(c)
    _params(c)
    _vectors(c)
    if c.plan.z:
        _algebraics(c)
    _jacobian(c)
    if c.plan.linear:
        _state_space(c)
    _schedule(c)


def _module(job: EmitJob) -> str:
    ids, tables = _names(job)
    c = _Context(job.plan, ids, tables)
    _preamble(c, job.source)
    _body(c)
    return (
        "\n".join(c.lines)
        + "\n"
        + HELPERS.read_text(encoding="utf-8")
        + _RUNTIME.read_text(encoding="utf-8")
    )


def model_functions(
    job: EmitJob, avoid: tuple[str, ...]
) -> tuple[list[str], dict[sympy.Symbol, str]]:
    """Return the lines of the model's constants and functions and the identifier of every
    symbol, as this target prints them, for a module built on them.

    The lines are those of the Python target from ``MODEL_NAME`` to
    ``breakpoints`` (``PARAMS``, ``param_values``, ``initial``, ``inputs``,
    ``rhs``, ``outputs``, ``jacobian``, ``A``..``D`` of a linear model); they
    call the helpers of :data:`HELPERS`, which the module appends after them.
    Identifiers avoid ``avoid`` (the other module's own names) besides
    :data:`MODULE_NAMES`.
    """
    ids, tables = _names(job, tuple(dict.fromkeys(MODULE_NAMES + tuple(avoid))))
    c = _Context(job.plan, ids, tables)
    run_deep(_body, c)
    return c.lines, ids


def module_name(model: EquationModel) -> str:
    """Return the file stem of the emitted module: a safe identifier that shadows no module."""
    return NameMap(NAMING, avoid=SHADOWED).add(model.name)


def emit(job: EmitJob) -> dict[str, str | bytes]:
    """Return ``{"<name>.py": text}``: a standalone simulation module of the job's model.

    Parameters
    ----------
    job : EmitJob
        The conversion: the model, its plan and the source name shown in the header.
    """
    # On a big stack: printing recurses as deep as the expressions are.
    return {f"{module_name(job.model)}.py": run_deep(_module, job)}


def _bonds_note(model) -> str:
    """What ``--bonds`` says when the model is too large for its bonds to be recorded."""
    if not model.bonds_left_out:
        return ""
    return (
        f"bond values are recorded for models of up to {BOND_LIMIT:,} bonds; this one has "
        f"{model.bonds_left_out:,}, so --bonds adds no columns"
    )
