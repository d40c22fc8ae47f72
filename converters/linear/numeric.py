"""The numeric linear system of a model: one object for A, B, C, D and what is done with them.

:class:`LinearSystem` is modelled on python-control's ``StateSpace``: the
matrices of ``dx/dt = A x + B u``, ``y = C x + D u`` with the names of the
states, inputs and outputs, the outputs' units, where it was linearised (the
offsets ``x0``, ``u0``), its sparsity, and the operations on it (a subsystem,
eigenvalues and modes, DC gains, transfer functions, frequency and time
responses, conversion to python-control and interconnection through it).
:func:`linear_system` makes one from a checked model (or an equation model):

    system = linear_system(checked)                    # linear: exact
    system = linear_system(checked, at="equilibrium")  # linearised there

A linear model (every rate and output linear in states and inputs with
coefficients in the parameters) evaluates its symbolic split with the
parameter values; any other model is linearised: the Jacobians of the rates
and outputs at an operating point (:func:`operating_point`), found with the
model's one numeric form (:class:`converters.plan.numeric.NumericModel`,
whose Newton solve gives the algebraic unknowns).  Algebraic unknowns are
eliminated at that point (``A = fx - fz gz^-1 gx``, and likewise for B, C, D).

Sizes: past :data:`~converters.analysis.model.SPARSE_STATES` states ``A`` and
``C`` are scipy.sparse CSR (``B`` and ``D``, a few inputs wide, stay dense);
eigenvalues, modes and transfer functions are dense computations and stop at
:data:`EIGEN_LIMIT` states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
import sympy
from scipy.linalg import matrix_balance

from converters.analysis.api import parameter_substitution
from converters.analysis.derivative import gradient
from converters.analysis.model import SPARSE_STATES, TIME, EquationModel
from converters.analysis.statespace import StateSpace, state_space
from converters.core.deep import run_deep
from converters.core.errors import AnalysisError, BgError, Problem
from converters.core.ir import Loc
from converters.linear.symbolic import (
    SYMBOLIC_TF_LIMIT,
    TransferFunction,
    poly_expr,
    symbolic_transfer_functions,
)
from converters.plan.numeric import FD_STEP, NumericModel
from converters.plan.schedule import MAX_BREAKPOINTS

if TYPE_CHECKING:
    import control

    from converters.linear.responses import FrequencyResponse, TimeResponse

#: More states than this: no eigenvalues, modes or transfer functions (dense O(n^3) work).
EIGEN_LIMIT = 500
#: More states than this: ``analyze`` leaves transfer functions out unless asked (``--tf``).
TF_AUTO_LIMIT = 30
#: The operating points :func:`operating_point` knows by name.
POINT_KINDS = ("initial", "equilibrium")

#: The rate evaluations a run to an operating time may take (tens of seconds of CPU at
#: most); ``--at 1e9`` on a model with millisecond dynamics is refused rather than run
#: for hours.
MAX_RATE_EVALUATIONS = 2_000_000

Matrix = Any  # a dense numpy array, or a scipy.sparse matrix


@dataclass(frozen=True)
class OperatingPoint:
    """Where a model is linearised: time, states, inputs and algebraic unknowns.

    ``kind`` is ``"initial"``, ``"time"``, ``"equilibrium"`` or ``"given"``.
    """

    kind: str
    time: float
    states: np.ndarray
    inputs: np.ndarray
    algebraics: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: Where the point is one of several (equilibria that form a set, or isolated ones).
    note: str | None = None

    def describe(self) -> str:
        """Return one line saying which point this is."""
        if self.kind == "initial":
            return f"the initial state, inputs at t = {self.time:g}"
        if self.kind == "time":
            return f"the state reached at t = {self.time:g} along the experiment"
        if self.kind == "equilibrium":
            return (
                f"an equilibrium (dx/dt = 0) with the inputs held at their t = {self.time:g} values"
            )
        return f"a given point at t = {self.time:g}"


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of A with its natural frequency and damping ratio.

    ``damping`` is None for an eigenvalue at the origin (no frequency to
    relate the decay to); a negative value is an unstable mode.
    """

    eigenvalue: complex
    omega: float  # natural frequency |lambda| in rad/s
    hz: float  # omega / (2 pi)
    damping: float | None  # -Re(lambda) / |lambda|


@dataclass(frozen=True)
class DCGain:
    """The steady-state gain of one output/input pair.

    ``value`` is finite, or ``inf`` when the pair integrates; ``integrating``
    names the states whose integration the input drives and the output sees.
    """

    output: str
    input: str
    output_index: int
    input_index: int
    value: float
    integrating: tuple[str, ...] = ()

    @property
    def finite(self) -> bool:
        """True for a finite gain."""
        return bool(np.isfinite(self.value))


@dataclass(frozen=True)
class LinearSystem:
    """``dx/dt = A x + B u``, ``y = C x + D u`` at the parameter values, with its names.

    Attributes
    ----------
    A, C : ndarray or scipy.sparse matrix
        Dense arrays, or CSR past :data:`~converters.analysis.model.SPARSE_STATES` states.
    B, D : ndarray
        Always dense (a few inputs wide).
    states, inputs, outputs : tuple of str
        The names of the rows and columns.
    units : tuple of str or None
        The outputs' units.
    exact : bool
        True when these are the linear model's own matrices; False for a
        linearisation at ``point``.
    point : OperatingPoint, optional
        Where a nonlinear model was linearised (its offsets ``x0``, ``u0``).
    symbolic : StateSpace, optional
        The symbolic ``A, B, C, D`` of a linear model (sympy in the parameters).
    model : EquationModel, optional
        The equations the system comes from.
    source : str, optional
        The model's file, for messages.
    """

    A: Matrix
    B: np.ndarray
    C: Matrix
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    units: tuple[str | None, ...] = ()
    exact: bool = True
    point: OperatingPoint | None = None
    symbolic: StateSpace | None = field(default=None, repr=False)
    model: EquationModel | None = field(default=None, repr=False, compare=False)
    source: str | None = None
    #: The constant terms of an affine model: ``dx/dt = A x + B u + f0``, ``y = C x + D u + y0``
    #: (None: zero).
    f0: np.ndarray | None = field(default=None, repr=False, compare=False)
    y0: np.ndarray | None = field(default=None, repr=False, compare=False)

    # ------------------------------------------------------------ shape and names
    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def sparse(self) -> bool:
        """True when ``A`` is a scipy.sparse matrix."""
        return sp.issparse(self.A)

    @property
    def x0(self) -> np.ndarray:
        """The state offset: the operating point's states (zeros for a linear model's own)."""
        return np.zeros(self.n) if self.point is None else np.asarray(self.point.states)

    @property
    def u0(self) -> np.ndarray:
        """The input offset: the operating point's inputs (zeros for a linear model's own)."""
        return np.zeros(len(self.inputs)) if self.point is None else np.asarray(self.point.inputs)

    @property
    def where(self) -> str | None:
        """Return None for a linear model's own matrices, else where it was linearised."""
        return (
            None if self.exact or self.point is None else f"linearised at {self.point.describe()}"
        )

    @property
    def affine(self) -> bool:
        """True when the rates or the outputs have a constant term."""
        return bool(
            (self.f0 is not None and np.any(self.f0)) or (self.y0 is not None and np.any(self.y0))
        )

    def rate_offset(self) -> np.ndarray:
        """Return f0, the constant term of the rates (zeros when there is none)."""
        return np.zeros(self.n) if self.f0 is None else np.asarray(self.f0, dtype=float)

    def output_offset(self) -> np.ndarray:
        """Return y0, the constant term of the outputs (zeros when there is none)."""
        return np.zeros(len(self.outputs)) if self.y0 is None else np.asarray(self.y0, dtype=float)

    def dense(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return A, B, C, D as dense numpy arrays."""
        return (_dense(self.A), _dense(self.B), _dense(self.C), _dense(self.D))

    def symbolic_matrices(self) -> tuple[sympy.Matrix, ...] | None:
        """Return the symbolic (A, B, C, D) as sympy matrices, or None for a linearisation."""
        if self.symbolic is None:
            return None
        return tuple(sympy.Matrix(m) for m in self.symbolic.matrices())

    def pairs(self) -> list[tuple[int, int]]:
        """Return the (output, input) index pairs in MATLAB's order: by input, then output."""
        return [(i, j) for j in range(len(self.inputs)) for i in range(len(self.outputs))]

    def pair_name(self, i: int, j: int) -> str:
        """Return ``output<-input``: how columns and legends name a pair."""
        return f"{self.outputs[i]}<-{self.inputs[j]}"

    def select(
        self, outputs: list[str] | None = None, inputs: list[str] | None = None
    ) -> LinearSystem:
        """Return the subsystem of the named outputs and inputs (all when None).

        Raises
        ------
        BgError
            For a name that is not an output (input), listing the names that exist.
        """
        rows = _indices("output", outputs, self.outputs, self.source)
        cols = _indices("input", inputs, self.inputs, self.source)
        return replace(
            self,
            B=self.B[:, cols],
            C=self.C[rows, :],
            D=self.D[np.ix_(rows, cols)],
            inputs=tuple(self.inputs[j] for j in cols),
            outputs=tuple(self.outputs[i] for i in rows),
            units=tuple(self.units[i] for i in rows) if self.units else (),
            symbolic=None if (outputs, inputs) != (None, None) else self.symbolic,
        )

    # ------------------------------------------------------------ modes and gains
    def eigenvalues(self) -> np.ndarray:
        """Return the eigenvalues of ``A``: all of them, or the extreme ones when sparse.

        A dense ``A`` gives all, sorted by real, then imaginary part; a sparse
        one the few of largest and of smallest magnitude (ARPACK, the latter
        by shift-invert at 0), which is what the default grids need, without
        the O(n^3) of a full solve.
        """
        if self.n == 0:
            return np.zeros(0, dtype=complex)
        if not self.sparse:
            return eigenvalues(self.A)
        return clean_eigenvalues(_extreme_eigenvalues(sp.csc_matrix(self.A)))

    def poles(self) -> np.ndarray:
        """Return the poles: the eigenvalues of ``A`` (python-control's name)."""
        return self.eigenvalues()

    def modes(self) -> list[Mode]:
        """Return one :class:`Mode` per eigenvalue of ``A`` (the extreme ones when sparse)."""
        return modes_of(self.eigenvalues())

    def stable(self) -> bool:
        """True when every eigenvalue has a negative real part (or there are no states)."""
        return self.n == 0 or bool(np.all(self.eigenvalues().real < 0))

    def dc_gain(self) -> np.ndarray:
        """Return G(0) (outputs x inputs): ``inf`` where a pair's gain is infinite.

        Each output/input pair is decided on its own (:meth:`dc_gains`): a
        model that integrates somewhere (a free mass, a cart's position) has
        finite gains on every pair that does not see the integration.
        """
        G = np.array(_dense(self.D), dtype=float, copy=True)
        for gain in self.dc_gains():
            G[gain.output_index, gain.input_index] = gain.value if gain.finite else np.inf
        return G

    def dc_gains(self) -> list[DCGain]:
        """Return the DC gain of every output/input pair, finite or infinite.

        A pair's gain is ``D - c A^-1 b`` of the part of the system that its
        input reaches and its output sees (the minimal realisation of the pair:
        Krylov bases of the controllable, then observable subspaces, on the
        system balanced by powers of two, so that units such as a bulk modulus
        of 1.4e9 Pa beside a volume of 1e-4 m3 do not decide anything).  It is
        infinite when that part has an eigenvalue at 0 (an integration the
        input drives and the output sees), and the states that integrate are
        named; an integration elsewhere (a conserved quantity the input does
        not move, a position the output does not see) leaves it finite.
        Sparse systems are factorised sparsely when A is regular.
        """
        return _dc_gains(self)

    # ------------------------------------------------------------ transfer functions
    def transfer_functions(
        self, output: str | None = None, input: str | None = None, symbolic: bool | None = None
    ) -> list[TransferFunction]:
        """Return H(s) = C (sI - A)^-1 B + D for every selected output/input pair.

        Symbolic in the parameters (:mod:`converters.linear.symbolic`) for a
        linear model's own matrices up to :data:`SYMBOLIC_TF_LIMIT` states
        (``symbolic`` forces either way); numeric otherwise, every pair from
        one eigendecomposition of A (:func:`numeric_transfer_functions`).
        Either way the numeric coefficients, poles and zeros are filled in.
        """
        numeric = {
            (t.output, t.input): t
            for t in numeric_transfer_functions(self, output=output, input=input)
        }
        if symbolic is None:
            symbolic = self.n <= SYMBOLIC_TF_LIMIT
        if symbolic and self.symbolic is not None and self.model is not None:
            return symbolic_transfer_functions(self.model, self.symbolic, numeric, output, input)
        return list(numeric.values())

    # ------------------------------------------------------------ responses
    def frequency_response(self, omega: np.ndarray | None = None) -> FrequencyResponse:
        """Return ``H(jw)`` on ``omega`` (rad/s), or on the default grid (:mod:`~converters.linear.responses`)."""
        from converters.linear import responses

        return responses.bode(self, omega)

    def step_response(self, t: np.ndarray | None = None) -> TimeResponse:
        """Return the responses to a unit step of each input from rest."""
        from converters.linear import responses

        return responses.step(self, t)

    def impulse_response(self, t: np.ndarray | None = None) -> TimeResponse:
        """Return the responses to a unit impulse of each input from rest."""
        from converters.linear import responses

        return responses.impulse(self, t)

    # ------------------------------------------------------------ python-control
    def to_control(self) -> control.StateSpace:
        """Return the system as a named python-control ``StateSpace`` (dense).

        Raises
        ------
        AnalysisError
            Past :data:`EIGEN_LIMIT` states: python-control's systems are dense.
        """
        import control

        _check_size(self.n, "python-control systems")
        A, B, C, D = self.dense()
        return control.ss(
            A,
            B,
            C,
            D,
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
        )

    @classmethod
    def from_control(
        cls, system: control.StateSpace, units: tuple[str | None, ...] = ()
    ) -> LinearSystem:
        """Return the :class:`LinearSystem` of a python-control ``StateSpace``, names kept."""
        A, B, C, D = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
        return cls(
            A,
            B,
            C,
            D,
            tuple(system.state_labels),
            tuple(system.input_labels),
            tuple(system.output_labels),
            units or (None,) * len(system.output_labels),
        )

    def feedback(self, other: LinearSystem | float = 1.0, sign: int = -1) -> LinearSystem:
        """Return this system with ``other`` in its feedback path (python-control's ``feedback``).

        The loop keeps this system's inputs and outputs; its states are this
        system's, then ``other``'s.
        """
        other_sys = other.to_control() if isinstance(other, LinearSystem) else other
        states = self.states + (other.states if isinstance(other, LinearSystem) else ())
        return self._named(
            self.to_control().feedback(other_sys, sign=sign),
            states,
            self.inputs,
            self.outputs,
            self.units,
        )

    def series(self, other: LinearSystem) -> LinearSystem:
        """Return ``other`` driven by this system's outputs (python-control's ``series``)."""
        import control

        return self._named(
            control.series(self.to_control(), other.to_control()),
            self.states + other.states,
            self.inputs,
            other.outputs,
            other.units,
        )

    def parallel(self, other: LinearSystem) -> LinearSystem:
        """Return the sum of two systems with the same inputs and outputs."""
        import control

        return self._named(
            control.parallel(self.to_control(), other.to_control()),
            self.states + other.states,
            self.inputs,
            self.outputs,
            self.units,
        )

    @staticmethod
    def _named(
        system: control.StateSpace,
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        outputs: tuple[str, ...],
        units: tuple[str | None, ...],
    ) -> LinearSystem:
        """Return python-control's interconnection with the names it dropped given back."""
        made = LinearSystem.from_control(system, units)
        if len(states) != made.n:  # python-control reordered or reduced the states
            states = made.states
        return replace(made, states=states, inputs=inputs, outputs=outputs)


# ---------------------------------------------------------------------- making one


def linear_system(
    source: Any,
    at: str | float | OperatingPoint | None = None,
    values: dict[str, float] | None = None,
    sparse: bool | None = None,
) -> LinearSystem:
    """Return the numeric linear system of a model, linearised when it is not linear.

    Parameters
    ----------
    source : CheckedModel or EquationModel
        What :func:`converters.pipeline.check` returned (its linear split is
        reused), or the equations alone.
    at : None, "initial", "equilibrium", float or OperatingPoint
        Where a nonlinear model is linearised; None means ``"initial"``.  A
        float is a time: the state the experiment reaches then.  A linear
        model ignores it unless it is given explicitly, and is then
        linearised there too (its Jacobians are the same matrices).
    values : dict, optional
        Parameter overrides by name.
    sparse : bool, optional
        scipy.sparse ``A`` and ``C``; default: past
        :data:`~converters.analysis.model.SPARSE_STATES` states.

    Raises
    ------
    AnalysisError
        When the operating point cannot be found or has no linearisation.
    """
    model: EquationModel = getattr(source, "model", source)
    sparse = len(model.states) > SPARSE_STATES if sparse is None else sparse
    units = tuple(o.unit for o in model.outputs)
    names = (
        tuple(s.name for s in model.states),
        tuple(u.name for u in model.inputs),
        tuple(o.name for o in model.outputs),
    )
    ss = None
    if at is None:
        ss = source.state_space if hasattr(source, "state_space") else run_deep(state_space, model)
    if ss is not None:
        return exact_system(model, ss, values, sparse)
    point = (
        at if isinstance(at, OperatingPoint) else operating_point(model, at or "initial", values)
    )
    A, B, C, D = jacobians(model, point, values, sparse)
    return LinearSystem(
        A, _dense(B), C, _dense(D), *names, units, False, point, None, model, model.source
    )


def exact_system(
    model: EquationModel,
    ss: StateSpace,
    values: dict[str, float] | None = None,
    sparse: bool | None = None,
) -> LinearSystem:
    """Return a linear model's own system: its symbolic split ``ss`` at the parameter values."""
    sparse = len(model.states) > SPARSE_STATES if sparse is None else sparse
    A, B, C, D = evaluate(ss, model, values, sparse)
    f0, y0 = evaluate_offsets(ss, model, values) if ss.affine else (None, None)
    return LinearSystem(
        A,
        _dense(B),
        C,
        _dense(D),
        ss.states,
        ss.inputs,
        ss.outputs,
        tuple(o.unit for o in model.outputs),
        True,
        None,
        ss,
        model,
        model.source,
        f0,
        y0,
    )


def evaluate_offsets(
    ss: StateSpace, model: EquationModel, values: dict[str, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the constant terms (f0, y0) of an affine split at the parameter values."""
    subs = parameter_substitution(model, values)
    out = []
    for offsets, size in zip(ss.offsets, (ss.shapes[0][0], ss.shapes[2][0]), strict=True):
        vec = np.zeros(size)
        for i, e in offsets.items():
            vec[i] = float(e.xreplace(subs)) if e.free_symbols else float(e)
        out.append(vec)
    return out[0], out[1]


def response_system(source: Any, at: str | float | OperatingPoint | None = None) -> LinearSystem:
    """Return the linear system the response commands use, refusing one without inputs.

    As :func:`linear_system`, with its analysis faults located at the model's
    file (exit 2).

    Raises
    ------
    BgError
        When the model has no inputs (there is nothing to respond to), or the
        operating point cannot be found.
    """
    model: EquationModel = getattr(source, "model", source)
    where = Loc(model.source or "<input>")
    try:
        system = linear_system(source, at=at)
    except AnalysisError as err:
        if not model.inputs:
            system = None
        else:
            raise BgError(
                [p if p.loc is not None else Problem(p.message, where) for p in err.problems]
            ) from None
    if system is None or not system.inputs:
        # A linear model's functions of time (a reference inside a controller) are inputs.
        raise BgError(
            f"model {model.name!r} has no inputs (no Se or Sf, no function of time): "
            "there is no response to compute; its time course is what "
            "'bgconvert plot' shows",
            where,
        )
    return system


def evaluate(
    ss: StateSpace,
    model: EquationModel,
    values: dict[str, float] | None = None,
    sparse: bool | None = None,
) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    """Return the symbolic (A, B, C, D) at the parameter values: CSR when sparse, else arrays.

    Each distinct entry is evaluated once: the coefficients of a large
    model repeat (every cell of a chain shares its parameters).
    """
    subs = parameter_substitution(model, values)
    n = ss.shapes[0][0]
    sparse = n > SPARSE_STATES if sparse is None else sparse
    seen: dict[sympy.Expr, float] = {}

    def number(v: sympy.Expr) -> float:
        found = seen.get(v)
        if found is None:
            found = seen[v] = float(v.xreplace(subs)) if v.free_symbols else float(v)
        return found

    mats = []
    for entries, shape in zip(ss.entries, ss.shapes, strict=True):
        rows = [i for i, _ in entries]
        cols = [j for _, j in entries]
        vals = [number(v) for v in entries.values()]
        if sparse:
            mats.append(sp.csr_matrix((vals, (rows, cols)), shape=shape))
        else:
            dense = np.zeros(shape)
            if vals:
                dense[rows, cols] = vals
            mats.append(dense)
    return mats[0], mats[1], mats[2], mats[3]


# ------------------------------------------------------------------ operating points


def operating_point(
    model: EquationModel, at: str | float = "initial", values: dict[str, float] | None = None
) -> OperatingPoint:
    """Return the operating point ``at`` of ``model``.

    ``"initial"``: the initial state with the inputs at the start time.
    A number T: the state the experiment reaches at time T (scipy LSODA
    from the initial state, restarted at every breakpoint), inputs at T.
    ``"equilibrium"``: a state where dx/dt = 0 with the inputs held at
    their values at the experiment's stop time (after the steps): the one
    the experiment reaches, found by scipy's root finder from the state at
    the stop time, else from the initial state (tanks that start empty,
    where the rates have infinite slopes, are found from where they fill
    to).  Where the equilibria are not unique the point says so in its
    ``note``: a set (the Jacobian there is singular: a conserved quantity,
    a free integrator), with the states that are free along it, the point
    being the nearest one to where the experiment ends; or several isolated
    points (the root finder from the initial state finds another one).
    """
    if isinstance(at, str) and at not in POINT_KINDS:
        try:
            at = float(at)
        except ValueError:
            raise AnalysisError(
                Problem(f"unknown operating point {at!r}: give 'initial', 'equilibrium' or a time")
            ) from None
    num = NumericModel(model, values, analytic_jacobian=False, cse=False)
    x0 = num.x0
    exp = model.experiment

    def point(kind: str, t: float, x: np.ndarray) -> OperatingPoint:
        return OperatingPoint(kind, t, x, num.inputs(t), _unknowns(num, t, x))

    if at == "initial":
        return point("initial", exp.start, x0)
    if at == "equilibrium":
        return _equilibrium(model, num, values, point)
    t_end = float(at)
    if not math.isfinite(t_end) or t_end < exp.start:
        raise AnalysisError(
            Problem(f"operating time {t_end:g} is before the experiment's start {exp.start:g}")
        )
    x = x0
    if len(x) and t_end > exp.start:
        from scipy.integrate import solve_ivp

        cuts = _event_times(model, num.subs, exp.start, t_end)
        edges = [exp.start, *cuts, t_end]
        budget = [MAX_RATE_EVALUATIONS]

        def rates(t: float, x: np.ndarray) -> np.ndarray:
            budget[0] -= 1
            if budget[0] < 0:
                raise AnalysisError(
                    Problem(
                        f"reaching the operating time {t_end:g} s takes more than "
                        f"{MAX_RATE_EVALUATIONS:,} evaluations of the rates (t = {t:.6g} s after "
                        "them): give an earlier time, or 'equilibrium'"
                    )
                )
            return _rates(num, t, x)

        for a, b in zip(edges[:-1], edges[1:], strict=True):
            # Inside a segment the inputs hold their segment value (as in every target).
            sol = solve_ivp(rates, (a, b), x, method="LSODA", rtol=exp.rtol, atol=exp.atol)
            if sol.status < 0:
                raise AnalysisError(Problem(f"simulation to t = {t_end:g} failed: {sol.message}"))
            x = sol.y[:, -1]
    return point("time", t_end, x)


def _equilibrium(model: EquationModel, num: NumericModel, values, point) -> OperatingPoint:
    """The equilibrium the experiment reaches, with a note where it is not the only one."""
    from scipy.optimize import root

    exp = model.experiment
    t = exp.stop
    x0 = num.x0
    if not len(x0):
        return point("equilibrium", t, x0)

    def found(start: np.ndarray) -> tuple[Any, bool]:
        with np.errstate(all="ignore"):  # the finder may step where a law is undefined
            sol = root(lambda x: _rates(num, t, x), start, method="hybr")
            residual = np.max(np.abs(_rates(num, t, sol.x)))
        scale = max(1.0, float(np.max(np.abs(sol.x))))
        return sol, bool(sol.success and residual <= 1e-8 * scale)

    reached = None
    if t > exp.start:
        try:
            reached = operating_point(model, t, values).states
        except AnalysisError:
            reached = None
    starts = ([reached] if reached is not None else []) + [x0]
    results = [(start, *found(start)) for start in starts]
    good = [(start, sol) for start, sol, ok in results if ok]
    if not good:
        sol = results[0][1]
        raise AnalysisError(
            Problem(
                f"no equilibrium found from the state at t = {t:g}, nor from the initial state, "
                f"with the inputs at t = {t:g} ({sol.message.strip()}); linearise at a time instead "
                f"(--at TIME)"
            )
        )
    start, sol = good[0]
    x = np.asarray(sol.x, dtype=float)
    scale = np.maximum(np.abs(x), np.maximum(np.abs(x0), np.abs(start)))
    free = _free_directions(model, point("equilibrium", t, x), values)
    note = None
    if free is not None:
        k, along, left = free
        # A set of equilibria: the one the run tends to keeps what it conserves (w'x).
        x = _reached_equilibrium(num, t, start, x, left, scale)
        names = ", ".join(model.states[j].name for j in along)
        origin = (
            f"the state the experiment reaches at t = {t:g}"
            if reached is not None
            else "the initial state"
        )
        note = (
            f"the equilibria are not unique: they form a set with {k} free direction(s) "
            f"(along {names}); this is the one {origin} tends to, with the same values "
            f"of what the model conserves"
        )
    elif len(good) > 1:
        other = np.asarray(good[1][1].x, dtype=float)
        size = np.maximum(np.maximum(np.abs(x), np.abs(other)), 1e-300)
        if np.max(np.abs(x - other) / size) > 1e-6:
            where = ", ".join(
                f"{s.name} = {v:.6g}" for s, v in zip(model.states, other, strict=True)
            )
            note = (
                f"the equilibria are not unique: this is the one the experiment reaches "
                f"at t = {t:g}; from the initial state the root finder finds another "
                f"({where})"
            )
    return replace(point("equilibrium", t, x), note=note)


def _free_directions(
    model: EquationModel, pt: OperatingPoint, values
) -> tuple[int, list[int], np.ndarray] | None:
    """Return (k, the states along them, the left null vectors) when A at ``pt`` is singular.

    Decided on A balanced by powers of two (so that units do not decide), by
    its singular values: k of them below 1e-10 of the largest.
    """
    try:
        A = jacobians(model, pt, values)[0]
    except AnalysisError:
        return None
    if A.size == 0 or not np.all(np.isfinite(A)):
        return None
    Ab, (d, _perm) = matrix_balance(A, permute=False, separate=True)
    d = np.asarray(d, dtype=float)
    u, sv, vt = np.linalg.svd(Ab)
    top = float(sv.max()) if sv.size else 0.0
    null = sv <= 1e-10 * top if top > 0 else np.ones(len(sv), dtype=bool)
    k = int(np.sum(null))
    if k == 0:
        return None
    directions = vt[null].T * d[:, None]
    weight = np.max(np.abs(directions), axis=1)
    along = [int(j) for j in np.nonzero(weight > 1e-6 * weight.max())[0]]
    # Left null vectors of A = D Ab D^-1: w' A = 0 for w = D^-1 u.
    left = u[:, null] / d[:, None]
    return k, along, left


def _reached_equilibrium(
    num: NumericModel,
    t: float,
    start: np.ndarray,
    guess: np.ndarray,
    left: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray:
    """Return the equilibrium with the conserved quantities ``left' x`` of ``start``.

    Newton's method on ``f(x) = 0`` together with ``left' (x - start) = 0``
    (least squares: the rows of f along the left null vectors are
    redundant), with difference quotients on the states' own scales.
    """
    x = np.asarray(guess, dtype=float).copy()
    h = FD_STEP * np.where(scale > 0, scale, 1.0)
    target = left.T @ start
    for _ in range(50):
        f = _rates(num, t, x)
        J = np.empty((len(f), len(x)))
        for j in range(len(x)):
            xs = x.copy()
            xs[j] += h[j]
            J[:, j] = (_rates(num, t, xs) - f) / h[j]
        M = np.vstack([J, left.T])
        r = np.concatenate([-f, target - left.T @ x])
        w = 1.0 / np.maximum(np.abs(M).max(axis=1), 1e-300)  # each row on its own scale
        step, *_ = np.linalg.lstsq(M * w[:, None], r * w, rcond=None)
        x = x + step
        if np.max(np.abs(step) / np.where(scale > 0, scale, 1.0)) <= 1e-12:
            break
    return x if np.all(np.isfinite(_rates(num, t, x))) else guess


def _rates(num: NumericModel, t: float, x: np.ndarray) -> np.ndarray:
    try:
        return num.rates(t, x)
    except RuntimeError as exc:  # Newton's method failed on the algebraic unknowns
        raise AnalysisError(
            Problem(f"the algebraic equations have no solution near t = {t:g} ({exc})")
        ) from None


def _unknowns(num: NumericModel, t: float, x: np.ndarray) -> np.ndarray:
    if not num.zs:
        return np.zeros(0)
    try:
        return num.solve_z(t, x)
    except RuntimeError as exc:
        raise AnalysisError(
            Problem(f"the algebraic equations have no solution near t = {t:g} ({exc})")
        ) from None


def _event_times(model: EquationModel, subs: dict, start: float, stop: float) -> list[float]:
    """Return the instants in (start, stop) where an input or law jumps (the model's events)."""
    times: set[float] = set()
    for ev in model.events:
        t0 = float(ev.time.xreplace(subs))
        if ev.kind == "at":
            times.add(t0)
            continue
        period, width = float(ev.period.xreplace(subs)), float(ev.width.xreplace(subs))
        if period <= 0:
            raise AnalysisError(Problem(f"pulse period {period:g} must be positive"))
        k = max(0, math.floor((start - t0) / period) - 1)
        while t0 + k * period < stop:
            times.update((t0 + k * period, t0 + k * period + width))
            k += 1
            if len(times) > MAX_BREAKPOINTS:
                raise AnalysisError(
                    Problem(
                        f"a pulse of period {period:g} s switches more than {MAX_BREAKPOINTS:,} "
                        f"times before t = {stop:g} s: give an earlier operating time"
                    )
                )
    return sorted(t for t in times if start < t < stop)


def jacobians(
    model: EquationModel,
    point: OperatingPoint,
    values: dict[str, float] | None = None,
    sparse: bool = False,
) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    """Return (A, B, C, D): the Jacobians of rates and outputs at ``point``.

    Dense numpy arrays, or scipy.sparse CSR with ``sparse``.  Algebraic
    unknowns are eliminated: ``A = fx - fz gz^-1 gx`` and so on.

    Raises
    ------
    AnalysisError
        Where a derivative is infinite or undefined at the point, or the
        algebraic equations are singular there.
    """
    subs = parameter_substitution(model, values)
    xs = [s.symbol for s in model.states]
    us = [u.symbol for u in model.inputs]
    zs = [a.symbol for a in model.algebraics]
    at = dict(subs)
    at.update(zip(xs, map(sympy.Float, point.states), strict=True))
    at.update(zip(us, map(sympy.Float, point.inputs), strict=True))
    at.update(zip(zs, map(sympy.Float, point.algebraics), strict=True))
    at[TIME] = sympy.Float(point.time)

    # Each distinct partial is evaluated once: a large loop's thousands of entries are a few
    # coefficients (1, -1, R, 1/R), and sympy's evalf costs a hundred microseconds each.
    value_of: dict = {}

    def value(partial: sympy.Expr) -> float:
        found = value_of.get(partial)
        if found is None:
            found = value_of[partial] = complex(partial.xreplace(at).evalf()).real
        return found

    def jac(exprs: list[sympy.Expr], wrt: list[sympy.Symbol]) -> sp.csr_matrix:
        rows, cols, vals = [], [], []
        col = {v: j for j, v in enumerate(wrt)}
        for i, e in enumerate(exprs):
            for v, partial in gradient(e, col).items():
                rows.append(i)
                cols.append(col[v])
                vals.append(value(partial))
        return sp.csr_matrix((vals, (rows, cols)), shape=(len(exprs), len(wrt)))

    f = list(model.derivatives)
    h = [o.expr for o in model.outputs]
    A, B, C, D = jac(f, xs), jac(f, us), jac(h, xs), jac(h, us)
    _require_finite(model, point, A, "the rate of", [s.name for s in model.states], xs)
    _require_finite(model, point, B, "the rate of", [s.name for s in model.states], us)
    _require_finite(model, point, C, "output", [o.name for o in model.outputs], xs)
    _require_finite(model, point, D, "output", [o.name for o in model.outputs], us)
    if zs:
        import scipy.sparse.linalg as spla

        g = [a.residual for a in model.algebraics]
        try:
            lu = spla.splu(jac(g, zs).tocsc())
        except RuntimeError:
            raise AnalysisError(
                Problem(
                    "the algebraic equations are singular at the "
                    "operating point: no linearisation there"
                )
            ) from None
        gx, gu = (
            sp.csr_matrix(lu.solve(jac(g, v).toarray())) if v else sp.csr_matrix((len(zs), 0))
            for v in (xs, us)
        )
        fz, hz = jac(f, zs), jac(h, zs)
        A, B = A - fz @ gx, B - fz @ gu
        C, D = C - hz @ gx, D - hz @ gu
    if not sparse:
        return (_dense(A), _dense(B), _dense(C), _dense(D))
    return (sp.csr_matrix(A), sp.csr_matrix(B), sp.csr_matrix(C), sp.csr_matrix(D))


def _require_finite(
    model: EquationModel,
    point: OperatingPoint,
    mat: Matrix,
    what: str,
    rows: list[str],
    wrt: list[sympy.Symbol],
) -> None:
    """Refuse a Jacobian with an infinite or undefined entry: no linearisation exists there.

    A law with an infinite slope at the point (``abs(f)^(1/3)`` or
    ``sqrt(abs(e))`` at 0) makes the partial derivative infinite; the
    message names the first such entry and where to linearise instead.
    """
    coo = mat.tocoo()
    bad = ~np.isfinite(coo.data)
    if not bad.any():
        return
    k = int(np.argmax(bad))
    row, col = rows[coo.row[k]], str(wrt[coo.col[k]])
    value = "undefined" if np.isnan(coo.data[k]) else "infinite"
    raise AnalysisError(
        Problem(
            f"model {model.name!r} has no linearisation at {point.describe()}: the derivative of "
            f"{what} {row} with respect to {col} is {value} there (a law with an infinite "
            "slope at that point, such as a root of abs(f) at 0); linearise elsewhere: --at TIME "
            "or --at equilibrium"
        )
    )


# ---------------------------------------------------------------------- eigenvalues


def _check_size(n: int, what: str) -> None:
    if n > EIGEN_LIMIT:
        raise AnalysisError(
            Problem(
                f"{what} of a model with {n} states are not computed: "
                f"the limit is {EIGEN_LIMIT} states (dense O(n^3) work)"
            )
        )


def eigenvalues(A: Matrix) -> np.ndarray:
    """Return the eigenvalues of A sorted by real part, then imaginary part."""
    A = _dense(A)
    _check_size(A.shape[0], "eigenvalues")
    if not A.size:
        return np.zeros(0, dtype=complex)
    return clean_eigenvalues(np.linalg.eigvals(A))


def clean_eigenvalues(lam: np.ndarray) -> np.ndarray:
    """Return eigenvalues with round-off cleaned, sorted by real, then imaginary part.

    An imaginary part below 1e-12 of the largest magnitude is round-off of a
    real eigenvalue and is dropped.  Also for eigenvalues found another way
    (the extreme ones of a large sparse A).
    """
    lam = np.asarray(lam).astype(complex)
    if not lam.size:
        return lam
    scale = max(1.0, float(np.max(np.abs(lam))))
    lam = np.where(np.abs(lam.imag) <= 1e-12 * scale, lam.real + 0j, lam)
    return np.array(sorted(lam, key=lambda z: (round(z.real, 12), z.imag)))


def modes_of(eigs: np.ndarray) -> list[Mode]:
    """Return one :class:`Mode` per given eigenvalue, in the order given."""
    out = []
    for lam in eigs:
        omega = abs(lam)
        scale = 1e-12 * max(1.0, omega)
        damping = None if omega <= scale else -lam.real / omega + 0.0  # no -0
        out.append(
            Mode(
                complex(lam),
                float(omega),
                float(omega / (2 * math.pi)),
                None if damping is None else float(damping),
            )
        )
    return out


def _extreme_eigenvalues(A: sp.csc_matrix, k: int = 6) -> np.ndarray:
    """Return up to ``k`` eigenvalues of largest and ``k`` of smallest magnitude of sparse ``A``."""
    from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, eigs

    k = min(k, A.shape[0] - 2)
    found = [eigs(A, k=k, which="LM", return_eigenvectors=False)]
    try:
        found.append(eigs(A, k=k, sigma=0, which="LM", return_eigenvectors=False))
    except (ArpackError, ArpackNoConvergence, RuntimeError):
        pass  # A singular at 0 (an integrator): the grid's low end then comes from the rest
    values = np.concatenate(found)
    # Both halves of each complex pair, whatever ARPACK returned.
    return np.unique(np.concatenate([values, values.conj()]))


# ------------------------------------------------------------------ transfer functions


def _deflate(den: np.ndarray, root: complex) -> np.ndarray:
    """Return den(s) / (s - root) by synthetic division (den monic, root a root of it)."""
    out = np.empty(len(den) - 1, dtype=complex)
    acc = 0j
    for k in range(len(den) - 1):
        acc = acc * root + den[k]
        out[k] = acc
    return out


def numeric_transfer_functions(
    system: LinearSystem, output: str | None = None, input: str | None = None
) -> list[TransferFunction]:
    """Return H(s) = C (sI - A)^-1 B + D numerically for every selected pair.

    One eigendecomposition ``A = V diag(lambda) V^-1`` serves every pair:
    the residues ``(C V)_ik (V^-1 B)_kj`` weight the polynomials
    ``den(s) / (s - lambda_k)``, so all numerators cost one matrix product.
    A defective A (a Jordan block: its eigenvectors are nearly parallel)
    falls back to ``det(sI - A + b_j c_i)`` per pair, which is exact there.
    """
    A, B, C, D = system.dense()
    n = A.shape[0]
    _check_size(n, "transfer functions")
    outs = [i for i, o in enumerate(system.outputs) if output is None or o == output]
    ins = [j for j, u in enumerate(system.inputs) if input is None or u == input]
    if n == 0:
        return [
            _numeric_tf(
                system,
                i,
                j,
                np.array([D[i, j]]),
                np.array([1.0]),
                np.zeros(0, complex),
                np.zeros(0, complex),
            )
            for i in outs
            for j in ins
        ]
    lam, V = np.linalg.eig(A)
    den = np.real_if_close(np.poly(lam), tol=1e6).real
    nums: dict[tuple[int, int], np.ndarray] = {}
    if np.linalg.cond(V) < 1e8:
        W = np.linalg.solve(V, B[:, ins])  # V^-1 B
        CV = C[outs, :] @ V
        basis = np.array([_deflate(np.poly(lam), lam_k) for lam_k in lam])  # n x n
        for a, i in enumerate(outs):
            residues = CV[a, :, None] * W  # n x len(ins)
            polys = residues.T @ basis  # len(ins) x n
            for b, j in enumerate(ins):
                nums[(i, j)] = np.concatenate([[0.0], polys[b].real]) + D[i, j] * den
    else:
        for i in outs:
            for j in ins:
                shifted = np.poly(A - np.outer(B[:, j], C[i, :]))
                nums[(i, j)] = (shifted - np.poly(A)) + D[i, j] * np.poly(A)
    poles = eigenvalues(A)
    out = []
    for (i, j), num in nums.items():
        num = np.real(num)
        # Coefficients of different powers of s differ in units: trim relative to the
        # largest coefficient after scaling s by the characteristic frequency.
        w = max(abs(den[-1]) ** (1.0 / n), 1e-300) if den[-1] != 0 else 1.0
        scaled = num * w ** (np.arange(len(num))[::-1] - (len(num) - 1))
        mags = np.abs(scaled)
        k = 0
        while k < len(num) - 1 and mags[k] <= 1e-9 * max(mags.max(), 1e-300):
            k += 1
        # A coefficient below the others' round-off, at that same frequency scale, is zero
        # (rlc_series' current: 100*s + 3.6e-12); a fast mode's powers are not taken for it.
        num = np.where(mags <= 1e-12 * mags.max(), 0.0, num)[k:]
        if np.all(num == 0):
            num = np.zeros(1)
        zeros = np.roots(num) if len(num) > 1 else np.zeros(0, complex)
        out.append(
            _numeric_tf(
                system,
                i,
                j,
                num,
                den,
                poles,
                np.array(sorted(zeros, key=lambda z: (z.real, z.imag))),
            )
        )
    return out


def _numeric_tf(
    system: LinearSystem,
    i: int,
    j: int,
    num: np.ndarray,
    den: np.ndarray,
    poles: np.ndarray,
    zeros: np.ndarray,
) -> TransferFunction:
    return TransferFunction(
        system.outputs[i],
        system.inputs[j],
        poly_expr(num),
        poly_expr(den),
        False,
        tuple(map(float, num)),
        tuple(map(float, den)),
        tuple(complex(p) for p in poles),
        tuple(complex(z) for z in zeros),
    )


# ---------------------------------------------------------------------- DC gains

#: An eigenvalue below this, relative to the norm of the balanced matrix, is an integration.
ZERO_EIGENVALUE = 1e-11
#: A Laurent coefficient of a pair below this, relative to its scale, is round-off.
LAURENT_TOL = 1e-8


def _dc_gains(system: LinearSystem) -> list[DCGain]:
    """Every pair's gain from one block-diagonal split of A: integrations apart from the rest.

    A (balanced by powers of two) is put in real Schur form with its zero
    eigenvalues first, ``A = U [[T11, T12], [0, T22]] U'``, and decoupled by
    the Sylvester solution of ``T11 X - X T22 = -T12``; then
    ``G(s) = c1 (sI - T11)^-1 b1 + c2 (sI - T22)^-1 b2 + d`` with T11
    nilpotent, so a pair is infinite when some ``c1 T11^k b1`` is not zero
    (the input drives an integration the output sees) and otherwise its gain
    is ``d - c2 T22^-1 b2``.
    """
    from scipy.linalg import schur, solve_sylvester

    n, m, p = system.n, len(system.inputs), len(system.outputs)
    D = _dense(system.D)
    if n == 0 or m == 0 or p == 0:
        return [
            DCGain(system.outputs[i], system.inputs[j], i, j, float(D[i, j]))
            for j in range(m)
            for i in range(p)
        ]
    if n > EIGEN_LIMIT:
        return _sparse_dc_gains(system)
    A, B, C, _ = system.dense()
    Ab, (d, _perm) = matrix_balance(A, permute=False, separate=True)
    d = np.asarray(d, dtype=float)
    Bb, Cb = B / d[:, None], C * d[None, :]
    norm = max(float(np.linalg.norm(Ab, 1)), 1e-300)
    mags = np.sort(np.abs(np.linalg.eigvals(Ab)))
    zero = mags <= ZERO_EIGENVALUE * norm
    # The split point in the middle of the gap above the zero eigenvalues, so that the
    # reordered Schur form's round-off cannot move one across it.
    if zero.all() or not zero.any():
        tol = ZERO_EIGENVALUE * norm
    else:
        k = int(np.sum(zero))
        tol = math.sqrt(max(float(mags[k - 1]), 1e-300 * norm) * float(mags[k]))
    k = int(np.sum(mags <= tol))
    try:
        T, U, q = schur(Ab, output="real", sort=lambda re, im: abs(complex(re, im)) <= tol)
    except np.linalg.LinAlgError:
        q = -1
    X = None
    if q == k:
        T11, T12, T22 = T[:q, :q], T[:q, q:], T[q:, q:]
        X = solve_sylvester(T11, -T22, -T12) if q and q < n else np.zeros((q, n - q))
        if not np.all(np.isfinite(X)) or (X.size and float(np.max(np.abs(X))) > 1e8):
            X = None
    if X is None:
        # A cluster of eigenvalues at 0 that the reordered Schur form cannot split from the
        # rest (a defective one, scattered by round-off): a pair whose input or output does
        # not touch the states has its gain D; every other pair is taken to integrate.
        return _unsplit_gains(system, A, B, C, D, Ab, d)
    S = np.eye(n)
    S[:q, q:] = X
    S_inv = np.eye(n)
    S_inv[:q, q:] = -X
    W = U @ S  # A = W diag(T11, T22) W^-1
    Bt = S_inv @ U.T @ Bb
    Ct = Cb @ W
    lu = None
    if q < n:
        import scipy.linalg as sla

        lu = sla.lu_factor(T22)
    regular = sla.lu_solve(lu, Bt[q:]) if lu is not None else np.zeros((0, m))
    powers = [np.eye(q)]
    for _ in range(1, q):
        powers.append(powers[-1] @ T11)
    out = []
    for j in range(m):
        for i in range(p):
            c1, b1 = Ct[i, :q], Bt[:q, j]
            integrating: tuple[str, ...] = ()
            infinite = False
            if q:
                laurent = np.array([c1 @ P @ b1 for P in powers])
                scale = np.array([np.abs(c1) @ np.abs(P) @ np.abs(b1) for P in powers])
                size = max(float(np.abs(Ct[i]) @ np.abs(Bt[:, j])), 1e-300)
                infinite = bool(np.any(np.abs(laurent) > LAURENT_TOL * np.maximum(scale, size)))
                if infinite:
                    driven = (W[:, :q] @ sum(P @ b1 for P in powers)) * d
                    weight = np.abs(driven)
                    top = float(weight.max())
                    integrating = (
                        tuple(system.states[k] for k in np.nonzero(weight > 1e-6 * top)[0])
                        if top > 0
                        else ()
                    )
            if infinite:
                value = float("inf")
            else:
                terms = Ct[i, q:] * regular[:, j] if q < n else np.zeros(0)
                value = float(D[i, j] - terms.sum())
                # A gain that is zero (a zero at s = 0) comes out as round-off of its terms.
                # Its scale is |c2| |T22^-1 b2|, not the terms' own sizes: an output that sees
                # the states T22^-1 b2 leaves alone (an undamped mode's velocity) has every
                # term at round-off.
                scale = (
                    float(np.linalg.norm(Ct[i, q:]) * np.linalg.norm(regular[:, j]))
                    if q < n
                    else 0.0
                )
                if abs(value) <= 1e-10 * (abs(float(D[i, j])) + scale):
                    value = 0.0
            out.append(DCGain(system.outputs[i], system.inputs[j], i, j, value, integrating))
    return out


def _unsplit_gains(system: LinearSystem, A, B, C, D, Ab, d) -> list[DCGain]:
    """The gains when the integrations cannot be split off: D, or infinite."""
    u, sv, vt = np.linalg.svd(Ab)
    null = sv <= ZERO_EIGENVALUE * max(float(sv.max()), 1e-300)
    weight = np.max(np.abs(vt[null].T * d[:, None]), axis=1) if null.any() else np.zeros(len(d))
    top = float(weight.max()) if weight.size else 0.0
    named = tuple(system.states[k] for k in np.nonzero(weight > 1e-6 * top)[0]) if top else ()
    out = []
    for j in range(B.shape[1]):
        for i in range(C.shape[0]):
            idle = not np.any(B[:, j]) or not np.any(C[i])
            out.append(
                DCGain(
                    system.outputs[i],
                    system.inputs[j],
                    i,
                    j,
                    float(D[i, j]) if idle else float("inf"),
                    () if idle else named,
                )
            )
    return out


def _sparse_dc_gains(system: LinearSystem) -> list[DCGain]:
    """The gains of a large system: one sparse factorisation when A is regular."""
    import scipy.sparse.linalg as spla

    D = _dense(system.D)
    m, p = len(system.inputs), len(system.outputs)
    try:
        lu = spla.splu(sp.csc_matrix(system.A))
        X = lu.solve(_dense(system.B))
        ok = bool(np.all(np.isfinite(X)))
    except RuntimeError:
        ok = False
    if ok:
        G = D - np.asarray(system.C @ X)
        return [
            DCGain(system.outputs[i], system.inputs[j], i, j, float(G[i, j]))
            for j in range(m)
            for i in range(p)
        ]
    return [
        DCGain(system.outputs[i], system.inputs[j], i, j, float("inf"))
        for j in range(m)
        for i in range(p)
    ]


# ---------------------------------------------------------------------- helpers


def _dense(mat: Matrix) -> np.ndarray:
    return np.asarray(mat.toarray() if sp.issparse(mat) else mat, dtype=float)


def _indices(
    what: str, wanted: list[str] | None, names: tuple[str, ...], source: str | None
) -> list[int]:
    if wanted is None:
        return list(range(len(names)))
    index = {name: k for k, name in enumerate(names)}
    unknown = [w for w in wanted if w not in index]
    if unknown:
        known = ", ".join(names) if names else "(none)"
        raise BgError(
            f"no {what} {unknown[0]!r}; the {what}s are: {known}", Loc(source or "<input>")
        )
    return [index[w] for w in wanted]
