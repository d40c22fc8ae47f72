"""Tests of the Python target on hand-built models; also the shared model builders."""

from __future__ import annotations

import csv
import io
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from golden import check_golden

from converters.analysis.model import (
    TIME,
    AlgebraicInfo,
    EquationModel,
    ExperimentInfo,
    InputInfo,
    InputSymbol,
    OutputInfo,
    ParamInfo,
    StateInfo,
    TimeEvent,
)
from converters.emitters import python as pyemit
from converters.plan import build_plan
from converters.plan.job import EmitJob
from converters.verify import python_server

t = TIME


def S(name):
    """Return the real symbol of a parameter/state/algebraic called ``name``."""
    return sympy.Symbol(name, real=True)


def U(name):
    """Return the input symbol called ``name``."""
    return InputSymbol(name, real=True)


def P(name, value, expr=None, unit=None, description=None):
    """Return a ParamInfo (literal unless ``expr`` is given)."""
    return ParamInfo(
        name, S(name), float(value), sympy.Float(value) if expr is None else expr, unit, description
    )


def step(t0):
    """Return step(t0) as the analysis writes it."""
    return sympy.Piecewise((1, t >= t0), (0, True))


def pulse(t0, w, per):
    """Return pulse(t0, w, P) as the analysis writes it."""
    return sympy.Piecewise((1, (t >= t0) & (sympy.Mod(t - t0, per) < w)), (0, True))


def rlc(name="rlc", description="Series RLC driven by a voltage step", **names):
    """Series RLC: Se V = V0*step(t0), states q (C) and p (L)."""
    n = {
        "R": "R",
        "L": "L",
        "C": "C",
        "V0": "V0",
        "t0": "t0",
        "q": "q2",
        "p": "p3",
        "Se": "Se",
        **names,
    }
    R, L, C, V0, t0 = (S(n[k]) for k in ("R", "L", "C", "V0", "t0"))
    q, p = S(n["q"]), S(n["p"])
    V = U(n["Se"])
    params = (
        P(n["R"], 1.0, unit="Ohm"),
        P(n["L"], 0.5, unit="H"),
        P(n["C"], 0.2, unit="F"),
        P(n["V0"], 2.0, unit="V"),
        P(n["t0"], 0.5, unit="s"),
        ParamInfo("tau", S("tau"), 0.5, L / R, "s", "time constant L/R"),
    )
    return EquationModel(
        name=name,
        description=description,
        parameters=params,
        states=(
            StateInfo(n["q"], q, "q", sympy.Integer(0), "C1"),
            StateInfo(n["p"], p, "p", sympy.Integer(0), "I1"),
        ),
        inputs=(InputInfo(n["Se"], V, "Se", V0 * step(t0)),),
        derivatives=(p / L, V - R * p / L - q / C),
        outputs=(OutputInfo("C1.e", q / C, "V"), OutputInfo("i", p / L, "A")),
        events=(TimeEvent("at", t0),),
        experiment=ExperimentInfo(0.0, 5.0, 201, 1e-8, 1e-10),
        source="rlc.json",
    )


def dc_motor():
    """DC motor driven by a pulse train; nonlinear friction (Coulomb via tanh, Abs)."""
    Ra, La, k, J, b, fc, V0 = (S(x) for x in ("c1.Ra", "c1.La", "k", "J", "b", "fc", "V0"))
    pL, pJ = S("c1.p2"), S("p5")
    V = U("Se1")
    params = (
        P("c1.Ra", 1.0),
        P("c1.La", 0.01),
        P("k", 0.05),
        P("J", 1e-3),
        P("b", 1e-4),
        P("fc", 1e-3),
        P("V0", 12.0),
    )
    i, w = pL / La, pJ / J
    return EquationModel(
        name="dc_motor",
        description="DC motor, pulse-driven",
        parameters=params,
        states=(
            StateInfo("c1.p2", pL, "p", sympy.Integer(0)),
            StateInfo("p5", pJ, "p", sympy.Integer(0)),
        ),
        inputs=(
            InputInfo(
                "Se1", V, "Se", V0 * pulse(sympy.Float(0.1), sympy.Float(0.3), sympy.Float(0.8))
            ),
        ),
        derivatives=(V - Ra * i - k * w, k * i - b * w - fc * sympy.tanh(100 * w)),
        outputs=(
            OutputInfo("omega", w),
            OutputInfo("current", i),
            OutputInfo("power", sympy.Abs(V * i)),
        ),
        events=(TimeEvent("periodic", sympy.Float(0.1), sympy.Float(0.8), sympy.Float(0.3)),),
        experiment=ExperimentInfo(0.0, 1.95, 391, 1e-7, 1e-10),
        source="dc_motor.xml",
    )


def pendulum():
    """Nonlinear pendulum with Min/Max/sign/Mod/floor in its laws (no inputs)."""
    g, l_, c = S("g"), S("l"), S("c")
    th, om = S("theta"), S("omega")
    return EquationModel(
        name="pendulum",
        description=None,
        parameters=(P("g", 9.81), P("l", 1.0), P("c", 0.1)),
        states=(
            StateInfo("theta", th, "integrator", sympy.Float(1.0)),
            StateInfo("omega", om, "integrator", sympy.Integer(0)),
        ),
        inputs=(),
        derivatives=(
            om,
            -g / l_ * sympy.sin(th)
            - c * om * sympy.Abs(om)
            + 0.01 * sympy.Max(th, 0) * sympy.sign(om),
        ),
        outputs=(
            OutputInfo("theta", th),
            OutputInfo("energy", om**2 / 2 - g / l_ * sympy.cos(th)),
            OutputInfo("wrapped", sympy.Mod(th, 2 * sympy.pi) + sympy.floor(t)),
        ),
        experiment=ExperimentInfo(0.0, 10.0, 301),
        source="pendulum.json",
    )


def dae():
    """x' = u - z with a cubic resistor 0 = z + a*z**3 - x (not solvable explicitly here)."""
    x, z, a, r = S("x1"), S("z1"), S("a"), S("r")
    u = U("Sf")
    table = sympy.Piecewise((0, t < 1), (2 * (t - 1), t < 1.5), (1, True))
    return EquationModel(
        name="loop",
        description="algebraic loop",
        parameters=(P("a", 2.0), P("r", 1.0)),
        states=(StateInfo("x1", x, "q", sympy.Float(0.5)),),
        inputs=(InputInfo("Sf", u, "Sf", table),),
        derivatives=(u - z / r,),
        outputs=(OutputInfo("x1", x), OutputInfo("z1", z)),
        algebraics=(AlgebraicInfo("z1", z, z + a * z**3 - x, sympy.Integer(0), "loop"),),
        events=(TimeEvent("at", sympy.Integer(1)), TimeEvent("at", sympy.Float(1.5))),
        experiment=ExperimentInfo(0.0, 3.0, 151),
        source="loop.json",
    )


def stiff():
    """A stiff linear 2-state system (rates 1 and 1e5)."""
    x1, x2 = S("x1"), S("x2")
    k = S("k")
    return EquationModel(
        name="stiff",
        description=None,
        parameters=(P("k", 1e5),),
        states=(
            StateInfo("x1", x1, "q", sympy.Integer(1)),
            StateInfo("x2", x2, "q", sympy.Integer(0)),
        ),
        inputs=(),
        derivatives=(-x1, k * (x1 - x2)),
        outputs=(OutputInfo("x2", x2),),
        experiment=ExperimentInfo(0.0, 3.0, 61),
        source="stiff.json",
    )


def chain(n, name="chain"):
    """A linear RC ladder with ``n`` cells driven by a step: one C and one R per cell."""
    params, states, derivs = [], [], []
    qs = [S(f"c{i}.q") for i in range(n)]
    Cs = [S(f"c{i}.C") for i in range(n)]
    Rs = [S(f"c{i}.R") for i in range(n)]
    u = U("Se")
    for i in range(n):
        params += [P(f"c{i}.C", 1.0 + (i % 3) * 0.1), P(f"c{i}.R", 1.0)]
        states.append(StateInfo(f"c{i}.q", qs[i], "q", sympy.Integer(0)))
    for i in range(n):
        e = qs[i] / Cs[i]
        left = u if i == 0 else qs[i - 1] / Cs[i - 1]
        flow_in = (left - e) / Rs[i]
        flow_out = (e - qs[i + 1] / Cs[i + 1]) / Rs[i + 1] if i + 1 < n else 0
        derivs.append(flow_in - flow_out)
    return EquationModel(
        name=name,
        description=f"RC ladder of {n} cells",
        parameters=tuple(params),
        states=tuple(states),
        inputs=(InputInfo("Se", u, "Se", step(sympy.Float(0.5))),),
        derivatives=tuple(derivs),
        outputs=(OutputInfo("e_last", qs[-1] / Cs[-1]), OutputInfo("q0", qs[0])),
        events=(TimeEvent("at", sympy.Float(0.5)),),
        experiment=ExperimentInfo(0.0, 10.0, 101),
        source=f"{name}.json",
    )


MODELS = {
    "rlc": rlc,
    "dc_motor": dc_motor,
    "pendulum": pendulum,
    "dae": dae,
    "stiff": stiff,
    "chain30": lambda: chain(30),
}


def write_files(files: dict, where: Path) -> Path:
    """Write emitted files under ``where``; return the directory."""
    where.mkdir(parents=True, exist_ok=True)
    for rel, text in files.items():
        target = where / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            target.write_bytes(text)
        else:
            target.write_text(text, encoding="utf-8")
    return where


def read_csv(text: str):
    """Return (header, array) of a CSV text."""
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def run_python(model, where: Path, *, csv_path=None) -> str:
    """Emit ``model`` to Python under ``where`` and run it as a script; return its CSV."""
    files = pyemit.emit(EmitJob.of(model))
    write_files(files, where)
    (script,) = files
    args = ["--csv", str(csv_path)] if csv_path else []
    env = dict(os.environ)
    # A process of its own, forked from one that has imported numpy and scipy (as verify runs
    # the target), or a new interpreter where the script's folder could shadow a module.
    server = python_server.shared(env) if python_server.forkable(where / script) else None
    if server is not None:
        res = server.run(script, args, where, env, 600, text=False)
    else:
        res = subprocess.run(
            [sys.executable, script, *args], cwd=where, capture_output=True, timeout=600
        )
    assert res.returncode == 0, res.stderr.decode(errors="replace")
    # Bytes, not universal newlines: a name may hold a carriage return.
    return (Path(csv_path).read_bytes() if csv_path else res.stdout).decode("utf-8")


def load_module(model, where: Path):
    """Emit ``model`` and import the module from ``where``."""
    import importlib.util

    files = pyemit.emit(EmitJob.of(model))
    write_files(files, where)
    (script,) = files
    spec = importlib.util.spec_from_file_location(
        f"emitted_{model.name}_{os.getpid()}", where / script
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def range_error(ref_t, ref_y, t_, y, floor=1e-6):
    """Max over columns of |y - ref| / (range of ref), after interpolating on ref's grid.

    ``floor`` bounds the range from below: signals at the level of the solvers'
    absolute tolerance carry no relative accuracy.
    """
    err = 0.0
    for k in range(ref_y.shape[1]):
        yi = np.interp(ref_t, t_, y[:, k])
        span = max(np.ptp(ref_y[:, k]), floor)
        err = max(err, float(np.max(np.abs(yi - ref_y[:, k])) / span))
    return err


def reference(model):
    """Simulate ``model`` with a tight independent integration of the sympy equations."""
    from scipy.integrate import solve_ivp

    vals = {q.symbol: q.value for q in model.parameters}
    sub = dict(vals)
    u_exprs = [i.value.xreplace(sub) for i in model.inputs]
    xs = [s.symbol for s in model.states]
    us = [i.symbol for i in model.inputs]
    zs = [a.symbol for a in model.algebraics]
    f = sympy.lambdify([t, xs, us, zs], [d.xreplace(sub) for d in model.derivatives])
    h = sympy.lambdify([t, xs, us, zs], [o.expr.xreplace(sub) for o in model.outputs])
    uf = sympy.lambdify([t], u_exprs)
    g = sympy.lambdify([t, xs, us, zs], [a.residual.xreplace(sub) for a in model.algebraics])
    from scipy.optimize import fsolve

    def zsolve(tt, x):
        if not zs:
            return []
        return fsolve(lambda zz: g(tt, x, uf(tt), zz), np.zeros(len(zs)), xtol=1e-13)

    grid = model.experiment.grid()
    x0 = [float(s.initial.xreplace(sub)) for s in model.states]
    sol = solve_ivp(
        lambda tt, x: f(tt, x, uf(tt), zsolve(tt, x)),
        (grid[0], grid[-1]),
        x0,
        method="Radau",
        t_eval=grid,
        rtol=1e-10,
        atol=1e-12,
        max_step=0.01,
    )
    ys = np.array(
        [h(tt, xx, uf(tt), zsolve(tt, xx)) for tt, xx in zip(sol.t, sol.y.T, strict=True)]
    )
    return grid, ys


@pytest.mark.parametrize("key", sorted(MODELS))
def test_script_writes_csv(key, tmp_path):
    model = MODELS[key]()
    text = run_python(model, tmp_path)
    header, data = read_csv(text)
    assert header == ["time"] + [o.name for o in model.outputs]
    assert data.shape == (model.experiment.points, 1 + len(model.outputs))
    np.testing.assert_allclose(data[:, 0], model.experiment.grid(), rtol=0, atol=1e-15)
    assert np.all(np.isfinite(data))
    out = tmp_path / "out.csv"
    assert run_python(model, tmp_path, csv_path=out) == text


@pytest.mark.parametrize("key", ["rlc", "dc_motor", "pendulum", "dae", "stiff"])
def test_matches_independent_reference(key, tmp_path):
    model = MODELS[key]()
    header, data = read_csv(run_python(model, tmp_path))
    grid, ref = reference(model)
    assert range_error(grid, ref, data[:, 0], data[:, 1:]) < 1e-4


def test_module_api(tmp_path):
    mod = load_module(rlc(), tmp_path)
    assert mod.PARAMS == {"R": 1.0, "L": 0.5, "C": 0.2, "V0": 2.0, "t0": 0.5, "tau": 0.5}
    assert mod.STATE_NAMES == ("q2", "p3") and mod.INPUT_NAMES == ("Se",)
    assert mod.OUTPUT_NAMES == ("C1.e", "i")
    p = mod.param_values({"R": 2.0})
    assert p["tau"] == 0.25  # dependent parameter recomputed
    with pytest.raises(KeyError):
        mod.param_values({"nope": 1})
    assert mod.breakpoints(p) == [0.5]
    assert mod.breakpoints(mod.param_values({"t0": 2.5})) == [2.5]
    a, b, c, d = mod.A(p), mod.B(p), mod.C(p), mod.D(p)
    x = np.array([0.3, -0.2])
    np.testing.assert_allclose(mod.rhs(1.0, x, p), a @ x + b @ mod.inputs(1.0, p))
    np.testing.assert_allclose(mod.outputs(1.0, x, p), c @ x + d @ mod.inputs(1.0, p))
    np.testing.assert_allclose(mod.jacobian(1.0, x, p), a)
    t1, x1, y1 = mod.simulate(params={"t0": 2.5})
    assert np.all(y1[t1 < 2.5] == 0) and np.any(y1[t1 > 2.6] != 0)


def test_jacobian_is_analytic(tmp_path):
    mod = load_module(pendulum(), tmp_path)
    x = np.array([0.7, -1.3])
    jac = mod.jacobian(0.0, x, None)
    eps = 1e-7
    num = np.column_stack(
        [
            (mod.rhs(0.0, x + eps * e, None) - mod.rhs(0.0, x - eps * e, None)) / (2 * eps)
            for e in np.eye(2)
        ]
    )
    np.testing.assert_allclose(jac, num, rtol=1e-6, atol=1e-8)


def test_dae_newton_and_reduced_jacobian(tmp_path):
    mod = load_module(dae(), tmp_path)
    x = np.array([3.0])
    dx = mod.rhs(2.0, x, None)
    z = 1.0 - dx[0]
    assert abs(z + 2 * z**3 - 3.0) < 1e-12
    eps = 1e-6
    num = (mod.rhs(2.0, x + eps, None) - mod.rhs(2.0, x - eps, None)) / (2 * eps)
    np.testing.assert_allclose(mod.jacobian(2.0, x, None)[0], num, rtol=1e-6)


def test_dae_newton_reports_failure(tmp_path):
    model = dae()
    z, x = S("z1"), S("x1")
    bad = AlgebraicInfo("z1", z, z**2 + 1 + 0 * x, sympy.Integer(0), "loop")  # no real root
    from dataclasses import replace

    mod = load_module(replace(model, algebraics=(bad,)), tmp_path)
    with pytest.raises(RuntimeError, match="did not converge"):
        mod.rhs(0.0, np.array([1.0]), None)


def test_stiff_and_large_pick_implicit_methods(tmp_path):
    mod = load_module(stiff(), tmp_path)
    fun, jac = mod._integrand(mod._DEFAULT, mod._input_function(mod._DEFAULT, None), mod._Failure())
    assert mod._method(jac, 0.0, mod.initial(), 3.0) == "Radau"
    mod2 = load_module(rlc(), tmp_path / "b")
    fun, jac = mod2._integrand(
        mod2._DEFAULT, mod2._input_function(mod2._DEFAULT, None), mod2._Failure()
    )
    assert mod2._method(jac, 0.0, mod2.initial(), 5.0) == "LSODA"


def test_large_linear_is_sparse(tmp_path):
    import scipy.sparse

    model = chain(300)
    assert build_plan(model).linear
    mod = load_module(model, tmp_path)
    assert scipy.sparse.issparse(mod.A()) and scipy.sparse.issparse(mod.jacobian(0, None))
    assert mod.A().nnz == 3 * 300 - 2
    t_, x_, y_ = mod.simulate()
    assert np.all(np.isfinite(y_)) and y_[-1, 1] > 0


def test_a_large_algebraic_loop_is_solved_sparse(tmp_path):
    """A ladder of 150 R is one loop of 598 unknowns: its dg/dz is sparse and the emitted
    model runs and matches the verifier's reference (dense, the 2,000-R one ran for minutes)."""
    import scipy.sparse
    from conftest import benchmark_shape

    from converters.pipeline import load_checked
    from converters.verify.verifier import verify

    path = tmp_path / "ladder150.xml"
    path.write_text(benchmark_shape("ladder", 150), encoding="utf-8")
    checked = load_checked(str(path))
    mod = load_module(checked.model, tmp_path / "module")
    x, z0 = mod.initial(), mod._guess(0.0, mod.initial(), mod._DEFAULT, mod.inputs(0.0))
    g, gz = mod._residual(0.0, x, z0, mod._DEFAULT, mod.inputs(0.0))
    assert scipy.sparse.issparse(gz) and gz.shape == (598, 598) and gz.nnz < 4 * 598
    report = verify(checked, ["python"], workdir=tmp_path / "verify")
    assert report.targets[0].status == "pass", report.targets[0].error


def test_nonlinear_not_linear():
    assert not build_plan(pendulum()).linear
    assert not build_plan(dc_motor()).linear
    assert build_plan(rlc()).linear


def test_emit_twice_identical():
    for key in sorted(MODELS):
        assert pyemit.emit(EmitJob.of(MODELS[key]())) == pyemit.emit(EmitJob.of(MODELS[key]()))


def test_header(tmp_path):
    (text,) = pyemit.emit(EmitJob.of(rlc())).values()
    head = text.splitlines()[:4]
    assert head[0].startswith("# Generated by bgconvert ") and "rlc.json" in head[0]
    assert "bgconvert rlc.json --to python" in head[1]
    assert "Series RLC" in head[3]


@pytest.mark.parametrize("key", ["rlc", "dc_motor"])
def test_golden_python(key):
    (text,) = pyemit.emit(EmitJob.of(MODELS[key]())).values()
    check_golden(f"python/{key}.py", text)


#: A current source into a capacitor and a resistor in parallel, through the real analysis.
PARALLEL_RC = """<?xml version="1.0" encoding="UTF-8"?>
<bondgraph xmlns="urn:bgconvert:bondgraph" version="1" name="parallel_rc">
  <parameters>
    <parameter name="C" value="0.5"/><parameter name="R" value="2"/>
  </parameters>
  <elements>
    <element id="SRC" kind="Sf" value="step(0.5)"/>
    <element id="J0" kind="J0"/>
    <element id="C2" kind="C" c="C"/>
    <element id="R3" kind="R" r="R"/>
  </elements>
  <bonds>
    <bond id="1" from="SRC" to="J0"/><bond id="2" from="J0" to="C2"/>
    <bond id="3" from="J0" to="R3"/>
  </bonds>
  <outputs><output name="v" value="e2"/></outputs>
  <experiment start="0" stop="3" points="61"/>
</bondgraph>
"""


def parallel_rc(external: bool = False):
    """PARALLEL_RC analysed; with ``external`` its source is a free input (step as test signal)."""
    from dataclasses import replace

    from converters.analysis import analyze
    from converters.io.xml_format import read_xml

    model = analyze(read_xml(PARALLEL_RC.encode(), "parallel_rc.xml"))
    if external:
        model = replace(model, inputs=tuple(replace(u, external=True) for u in model.inputs))
    return model


def test_input_override_bonds_and_free_inputs(tmp_path):
    """Issue 13/12: simulate() takes a function of time per input (a free input's test signal
    is its default), and records every bond's effort and flow."""
    mod = load_module(parallel_rc(external=True), tmp_path)
    assert mod.EXTERNAL_INPUTS == ("SRC",) and mod.BOND_NAMES == (
        "e1",
        "f1",
        "e2",
        "f2",
        "e3",
        "f3",
    )
    t_, x_, y_ = mod.simulate(inputs={"SRC": lambda t: 2.0 * np.sin(t)}, bonds=True)
    assert y_.shape == (61, 1 + 6)
    # v' = (u - v/R)/C with u = 2 sin t, from 0: the closed form.
    a = 1 / (mod.PARAMS["R"] * mod.PARAMS["C"])
    exact = 2 / mod.PARAMS["C"] * (a * np.sin(t_) - np.cos(t_) + np.exp(-a * t_)) / (1 + a * a)
    np.testing.assert_allclose(y_[:, 0], exact, atol=1e-5)
    e1, f1, e2, f2, e3, f3 = y_[:, 1:].T
    np.testing.assert_allclose(f1, 2.0 * np.sin(t_), atol=1e-12)
    np.testing.assert_allclose(f1, f2 + f3, atol=1e-12)  # the 0-junction's flows
    np.testing.assert_allclose(e1, e2) and np.testing.assert_allclose(e3, e2)
    _, _, y0 = mod.simulate()
    assert y0[0, 0] == 0 and y0[-1, 0] > 0.5  # the test signal: the file's step
    with pytest.raises(KeyError, match="unknown inputs"):
        mod.simulate(inputs={"nope": 1.0})
    header = run_python(parallel_rc(), tmp_path / "csv").splitlines()[0]
    assert header == "time,v"


def test_a_run_of_the_fork_server_ends_with_its_caller(tmp_path) -> None:
    """A verification job killed at its time limit closes its end of the fork server's socket;
    the emitted script that server was running went on alone, outliving the job."""
    import threading
    import time

    from converters.verify.python_server import PythonServer

    (tmp_path / "long.py").write_text(
        "import os, pathlib, time\n"
        "pathlib.Path('pid').write_text(str(os.getpid()))\n"
        "time.sleep(120)\n"
    )
    server = PythonServer(dict(os.environ))
    errors: list[BaseException] = []

    def run() -> None:
        try:
            server.run("long.py", [], tmp_path, dict(os.environ), 300)
        except (OSError, EOFError) as exc:  # the caller's own end, closed under it
            errors.append(exc)

    caller = threading.Thread(target=run, daemon=True)
    caller.start()
    deadline = time.monotonic() + 60
    while not (tmp_path / "pid").exists() or not (tmp_path / "pid").read_text():
        assert time.monotonic() < deadline, "the script did not start"
        time.sleep(0.05)
    pid = int((tmp_path / "pid").read_text())
    server.sock.shutdown(socket.SHUT_RDWR)  # as the kernel does for a caller killed
    deadline = time.monotonic() + 10
    while os.path.exists(f"/proc/{pid}") and "zombie" not in _state(pid):
        assert time.monotonic() < deadline, "the run outlived its caller"
        time.sleep(0.05)
    server.process.wait(10)


def test_a_run_of_the_fork_server_ends_with_the_server_however_it_ends(tmp_path) -> None:
    """A run outlived its job in the service's CI: the server can end without killing it (killed
    outright, or on an error as its caller went); the run has the parent-death signal."""
    import signal
    import threading
    import time

    from converters.verify.python_server import PythonServer

    (tmp_path / "long.py").write_text(
        "import os, pathlib, time\n"
        "pathlib.Path('pid').write_text(str(os.getpid()))\n"
        "time.sleep(120)\n"
    )
    server = PythonServer(dict(os.environ))

    def run() -> None:
        try:
            server.run("long.py", [], tmp_path, dict(os.environ), 300)
        except (OSError, EOFError):  # the server's end, gone under it
            pass

    threading.Thread(target=run, daemon=True).start()
    deadline = time.monotonic() + 60
    while not (tmp_path / "pid").exists() or not (tmp_path / "pid").read_text():
        assert time.monotonic() < deadline, "the script did not start"
        time.sleep(0.05)
    pid = int((tmp_path / "pid").read_text())
    os.kill(server.process.pid, signal.SIGKILL)
    server.process.wait(10)
    deadline = time.monotonic() + 10
    while os.path.exists(f"/proc/{pid}") and "zombie" not in _state(pid):
        assert time.monotonic() < deadline, "the run outlived its server"
        time.sleep(0.05)


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split("\n")[0].lower()
    except (OSError, IndexError):
        return "zombie"


def test_a_fork_server_still_importing_ends_with_its_caller(tmp_path) -> None:
    """The server's imports take seconds (python-control's: 1.5 s); a verification job killed
    meanwhile left it running in the job's deleted scratch until they were done."""
    import time

    from converters.verify.python_server import PythonServer

    (tmp_path / "bg_never_imported.py").write_text("import time\ntime.sleep(600)\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    server = PythonServer(env, ("bg_never_imported",))
    time.sleep(1.0)  # starting, or importing: the hang-up is seen either way
    server.sock.shutdown(socket.SHUT_RDWR)  # as the kernel does for a caller killed
    try:
        server.process.wait(60)  # without the watch: the 600 s of the import
    except subprocess.TimeoutExpired:
        server.process.kill()
        raise AssertionError("the fork server outlived its caller") from None
