"""The analysis against hand-derived equations (Granda 2002 and textbook cases)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from converters.analysis import analyze, analyze_full
from converters.analysis.model import TIME
from converters.analysis.statespace import state_space
from converters.core.errors import AnalysisError, BgError
from converters.io.xml_format import read_xml
from converters.linear import linear_system
from converters.linear.numeric import evaluate, exact_system
from tests import analysis_cases as cases


def model_of(data: bytes):
    return analyze(read_xml(data, "case.xml"))


def symbols_of(model):
    table = {s.name: s.symbol for s in model.states}
    table.update({u.name: u.symbol for u in model.inputs})
    table.update({p.name: p.symbol for p in model.parameters})
    return table


def assert_same(actual, expected):
    assert sympy.simplify(actual - expected) == 0, f"{actual} != {expected}"


def rates(model):
    return {s.name: r for s, r in zip(model.states, model.derivatives)}


def test_dc_motor_matches_granda_eq_11():
    m = model_of(cases.DC_MOTOR)
    S = symbols_of(m)
    assert [s.name for s in m.states] == ["p3", "p7", "q9", "p12"]
    assert [u.name for u in m.inputs] == ["SE1"]
    r = rates(m)
    # dP12 = Q9/C9 - P12/I12*R11 with C9 = 1/ks
    assert_same(r["p12"], S["q9"] * S["ks"] - S["p12"] / S["JL"] * S["bL"])
    # dP7 = P3/I3*G4x5 - P7/I7*R6 - Q9/C9
    assert_same(
        r["p7"], S["p3"] / S["La"] * S["K"] - S["p7"] / S["Jm"] * S["bm"] - S["q9"] * S["ks"]
    )
    # dQ9 = P7/I7 - P12/I12
    assert_same(r["q9"], S["p7"] / S["Jm"] - S["p12"] / S["JL"])
    # dP3 = SE1 - P3/I3*R2 - P7/I7*G4x5
    assert_same(r["p3"], S["SE1"] - S["p3"] / S["La"] * S["Ra"] - S["p7"] / S["Jm"] * S["K"])
    outs = {o.name: o.expr for o in m.outputs}
    assert_same(outs["omega_load"], S["p12"] / S["JL"])  # eq. 13: f12 = P12/I12
    ss = state_space(m)
    assert ss is not None
    assert ss.A.shape == (4, 4) and ss.B.shape == (4, 1)
    assert list(ss.B) == [1, 0, 0, 0]
    assert_same(ss.C[0, 3], 1 / S["JL"])
    assert m.events and float(m.events[0].time) == pytest.approx(0.01)


def test_dc_motor_transfer_function_is_fraction_free_and_correct():
    m = model_of(cases.DC_MOTOR)
    ss = state_space(m)
    (tf,) = exact_system(m, ss).transfer_functions(output="omega_load")
    S = symbols_of(m)
    s = sympy.Symbol("s")
    A = sympy.Matrix(ss.A)
    expected = (sympy.Matrix(ss.C[0, :]) * (s * sympy.eye(4) - A).inv() * sympy.Matrix(ss.B))[0]
    assert_same(tf.num / tf.den, expected)
    assert_same(tf.num, S["K"] * S["ks"] / (S["JL"] * S["Jm"] * S["La"]))
    assert sympy.Poly(tf.den, s).degree() == 4


def test_opamp_charge_amplifier_matches_granda_eq_3():
    m = model_of(cases.OPAMP)
    S = symbols_of(m)
    assert [s.name for s in m.states] == ["q12"]
    # dQ12 = SF6 - Q12/C12/R13 ; e11 = Q12/C12
    assert_same(m.derivatives[0], S["SF6"] - S["q12"] / S["C12"] / S["R13"])
    assert_same(m.outputs[0].expr, S["q12"] / S["C12"])


def test_rlc_series():
    m = model_of(cases.RLC)
    S = symbols_of(m)
    r = rates(m)
    assert_same(r["p3"], S["V"] - S["R"] * S["p3"] / S["L"] - S["q4"] / S["C"])
    assert_same(r["q4"], S["p3"] / S["L"])
    ss = state_space(m)
    (tf_i, tf_v) = exact_system(m, ss).transfer_functions()
    s = sympy.Symbol("s")
    assert_same(tf_v.num / tf_v.den, 1 / (S["L"] * S["C"] * s**2 + S["R"] * S["C"] * s + 1))


def test_two_mass_with_gear_and_gyrator():
    m = model_of(cases.TWO_MASS)
    S = symbols_of(m)
    r = rates(m)
    w1 = S["p6"] / S["J1"]
    w2 = S["p11"] / S["J2"]
    i = S["p3"] / S["La"]
    torque = S["k"] * S["q9"]
    assert_same(r["p3"], S["U"] - S["Ra"] * i - S["K"] * w1)
    # TF: e1 = n e2 (torque on the motor side), f2 = n f1 (shaft side speed)
    assert_same(r["p6"], S["K"] * i - S["n"] * torque)
    assert_same(r["q9"], S["n"] * w1 - w2)
    assert_same(r["p11"], torque)
    assert state_space(m) is not None


def test_derivative_causality_is_eliminated():
    a = analyze_full(read_xml(cases.TWO_INERTIAS, "x.xml"))
    m = a.model
    S = symbols_of(m)
    assert m.derivative_causality == ("I2",)
    assert [s.name for s in m.states] == ["p2"]
    assert m.is_explicit
    w = S["p2"] / S["J1"]
    # The two inertias move as one: (J1 + J2) dw/dt = T - b w
    assert_same(m.derivatives[0] / S["J1"], (S["SE"] - S["b"] * w) / (S["J1"] + S["J2"]))
    outs = {o.name: o.expr for o in m.outputs}
    assert_same(outs["T2"], S["J2"] * (S["SE"] - S["b"] * w) / (S["J1"] + S["J2"]))
    assert_same(outs["mom2"], S["J2"] * w)  # the dependent momentum stays computable


def _junction_chain(junction: str, n: int) -> bytes:
    """A source driving n same-kind junctions in a row, each with a storage and an R.

    J1: an Sf and inertias (they all move with the source: derivative causality);
    J0: an Se and capacitors (all at the source's effort).  Chain bond j enters
    junction j; the last junction ends in an R.
    """
    source, storage, attr = ("Sf", "I", "i") if junction == "J1" else ("Se", "C", "c")
    params = {f"s{k}": str(k) for k in range(1, n + 1)}
    params.update({f"r{k}": str(k + 1) for k in range(1, n + 2)})
    elements = [
        f'<element id="U" kind="{source}" value="3*t"/>',
        f'<element id="END" kind="R" r="r{n + 1}"/>',
    ]
    bonds = [(1, "U", "J1")] + [(k + 1, f"J{k}", f"J{k + 1}") for k in range(1, n)]
    bonds.append((n + 1, f"J{n}", "END"))
    for k in range(1, n + 1):
        elements += [
            f'<element id="J{k}" kind="{junction}"/>',
            f'<element id="S{k}" kind="{storage}" {attr}="s{k}"/>',
            f'<element id="R{k}" kind="R" r="r{k}"/>',
        ]
        bonds += [(f"{k}0", f"J{k}", f"S{k}"), (f"{k}1", f"J{k}", f"R{k}")]
    return cases.xml(
        f"chain_{junction}", params, elements, bonds, {"drive": "e1" if junction == "J1" else "f1"}
    )


@pytest.mark.parametrize("junction", ["J1", "J0"])
def test_a_chain_of_same_kind_junctions_sums_as_one_junction(junction):
    """The sum along the chain (built once, not junction by junction) and every partial sum."""
    n = 6
    a = analyze_full(read_xml(_junction_chain(junction, n), "chain.xml"))
    m, d = a.model, a.derivation
    S = symbols_of(m)
    u = S["U"]
    assert m.states == () and len(m.derivative_causality) == n
    du = d.input_rates[u]  # du/dt, until the packager puts in the source's course
    var = "e" if junction == "J1" else "f"

    def resistor(k):  # the R's effort r u (J1) or flow u / r (J0)
        return S[f"r{k}"] * u if junction == "J1" else u / S[f"r{k}"]

    for j in range(1, n + 1):  # chain bond j carries what junctions j..n and END take
        rest = resistor(n + 1) + sum(S[f"s{k}"] * du + resistor(k) for k in range(j, n + 1))
        assert sympy.expand(d.bond_values[(var, str(j))] - rest) == 0, j
    (drive,) = m.outputs
    assert sympy.expand(drive.expr - d.bond_values[(var, "1")].subs(du, 3)) == 0


def test_algebraic_loop_is_found_and_solved():
    m = model_of(cases.LOOP)
    S = symbols_of(m)
    assert len(m.algebraic_loops) == 1
    assert {"RA", "RB"} <= set(m.algebraic_loops[0])
    assert m.is_explicit
    # Node voltage v: (V - v)/R1 = v/R2 + (v - q/C)/R1
    q, R1, R2, C = S["q6"], S["R1"], S["R2"], S["C"]
    v = (S["SE"] / R1 + q / (C * R1)) / (2 / R1 + 1 / R2)
    assert_same(m.derivatives[0], (v - q / C) / R1)


def test_nonlinear_laws_hardening_spring_and_quadratic_drag():
    m = model_of(cases.NONLINEAR)
    S = symbols_of(m)
    r = rates(m)
    v = S["p2"] / S["m"]
    assert_same(
        r["p2"], S["F"] - (S["k"] * S["q3"] + S["k3"] * S["q3"] ** 3) - S["cd"] * v * sympy.Abs(v)
    )
    assert state_space(m) is None
    A, B, C, D = linear_system(m, at="initial").dense()
    assert A[0, 1] == pytest.approx(-10.0)  # -k at q = 0


def test_law_inversion_and_its_refusal():
    # On a 1-junction with a C, the R must give the flow: its law e = g(f) is inverted.
    def graph(law):
        return cases.xml(
            "inv",
            {"r": "2"},
            [
                '<element id="E" kind="Se" value="1"/>',
                f'<element id="R" kind="R"><law>{law}</law></element>',
                '<element id="J" kind="J1"/>',
                '<element id="C" kind="C" c="1"/>',
            ],
            [("E", "J"), ("J", "R"), ("J", "C")],
        )

    m = model_of(graph("e = r*f + 3"))
    S = symbols_of(m)
    assert_same(m.derivatives[0], (S["E"] - S["q3"] - 3) / S["r"])
    with pytest.raises(AnalysisError) as err:
        model_of(graph("e = r*f^2"))
    assert "2 branches" in str(err.value) and "'R'" in str(err.value)
    with pytest.raises(AnalysisError) as err:
        model_of(graph("e = r*sin(f) + f^5*cos(f)"))
    assert "inverted" in str(err.value) or "branches" in str(err.value)


def test_causal_conflict_names_the_sources():
    conflict = cases.xml(
        "conflict",
        {},
        [
            '<element id="E1" kind="Se" value="1"/>',
            '<element id="E2" kind="Se" value="2"/>',
            '<element id="J" kind="J0"/>',
            '<element id="C" kind="C" c="1"/>',
        ],
        [("E1", "J"), ("E2", "J"), ("J", "C")],
    )
    with pytest.raises(AnalysisError) as err:
        model_of(conflict)
    text = str(err.value)
    assert "causal conflict" in text and "E1" in text and "E2" in text


def test_unknown_name_in_expression_is_located():
    bad = cases.RLC.replace(b'i="L"', b'i="Lx"')
    with pytest.raises(BgError) as err:
        model_of(bad)
    assert "Lx" in str(err.value) and "case.xml:" in str(err.value)


def test_submodel_instances_flatten_with_overrides():
    doc = b"""<?xml version="1.0"?>
<bondgraph xmlns="urn:bgconvert:bondgraph" version="1" name="subs">
  <parameters><parameter name="k" value="4"/></parameters>
  <elements>
    <element id="F" kind="Se" value="1"/>
    <element id="J" kind="J0"/>
  </elements>
  <bonds>
    <bond id="1" from="F" to="J"/>
    <bond id="2" from="J" to="a.port"/>
    <bond id="3" from="J" to="b.port"/>
  </bonds>
  <submodels>
    <submodel name="cell">
      <parameters><parameter name="m" value="1"/><parameter name="r" value="2"/></parameters>
      <elements>
        <element id="J1" kind="J1"/>
        <element id="M" kind="I" i="m"/>
        <element id="R" kind="R" r="r"/>
      </elements>
      <bonds>
        <bond id="1" from="J1" to="M"/>
        <bond id="2" from="J1" to="R"/>
      </bonds>
      <ports><port name="port" element="J1"/></ports>
    </submodel>
  </submodels>
  <instances>
    <instance id="a" of="cell"/>
    <instance id="b" of="cell"><parameter name="m" value="k"/></instance>
  </instances>
</bondgraph>
"""
    a = analyze_full(read_xml(doc, "subs.xml"))
    m = a.model
    assert [s.name for s in m.states] == ["a.p1", "b.p1"]
    assert {"a.M", "b.M", "a.R"} <= set(a.flat.elements)
    values = m.param_values()
    assert values["b.m"] == 4.0 and values["a.m"] == 1.0
    S = symbols_of(m)
    assert_same(m.derivatives[1], S["F"] - S["b.r"] * S["b.p1"] / S["b.m"])


def test_time_events_from_step_and_pulse():
    doc = cases.RLC.replace(b'value="1"/>', b'value="step(0.2) + pulse(0.5, 0.1, 0.3)"/>')
    m = model_of(doc)
    from converters.plan import build_plan

    times = build_plan(m).breakpoints(start=0.0, stop=1.2)
    # The pulse's switching function Mod(t - 0.5, 0.3) - 0.1 is a periodic event for every
    # integer k, before the pulse starts too (0.3): an extra instant is a restart and nothing
    # else (converters.plan.schedule), a missing one would step over an edge.
    assert times == pytest.approx([0.2, 0.3, 0.5, 0.6, 0.8, 0.9, 1.1])
    u = m.inputs[0].value
    assert float(u.subs(TIME, 0.2)) == 1.0  # step is 1 from t0 on
    assert float(u.subs(TIME, 0.55)) == 2.0
    assert float(u.subs(TIME, 0.5)) == 2.0  # pulse is on from t0
    assert float(u.subs(TIME, 0.6 + 1e-9)) == 1.0  # and off after t0 + width


def test_linear_state_space_reproduces_the_rhs_numerically():
    for data in (cases.DC_MOTOR, cases.TWO_MASS, cases.LOOP, cases.TWO_INERTIAS):
        m = model_of(data)
        ss = state_space(m)
        A, B, C, D = evaluate(ss, m)
        rng = np.random.default_rng(1)
        from converters.analysis.api import parameter_substitution

        subs = parameter_substitution(m)
        x = rng.normal(size=len(m.states))
        u = rng.normal(size=len(m.inputs))
        point = dict(subs)
        point.update({s.symbol: v for s, v in zip(m.states, x)})
        point.update({i.symbol: v for i, v in zip(m.inputs, u)})
        f = np.array([float(r.xreplace(point)) for r in m.derivatives])
        np.testing.assert_allclose(A @ x + B @ u, f, rtol=1e-12, atol=1e-12)


def _parallel_branches(n: int) -> bytes:
    """A flow source into n x n parallel I+R branches in two levels of sub-models (issue 26)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from shapes import nested

    return nested(n).encode()


def _linearised(n: int):
    from converters.linear import linear_system

    analysis = analyze_full(read_xml(_parallel_branches(n), "branches.xml"))
    lin = linear_system(analysis.model, sparse=False)
    # The columns of the model's own inputs: the explicit routes' exact split adds the
    # ramp's slope as a time input, which a DAE, linearised at a point, holds frozen.
    own = [lin.inputs.index(u.name) for u in analysis.model.inputs]
    return analysis.model, lin.A, lin.B[:, own]


@pytest.mark.parametrize("route", ["dense", "sparse", "dae"])
def test_one_constraint_over_many_branches_is_solved_alike_every_way(route, monkeypatch):
    """Issue 26: the substituted dense solve, the sparse elimination and the semi-explicit
    DAE of one dependent inertia among 4 parallel branches give the same linear model."""
    from converters.analysis import equations

    model, a_ref, b_ref = _linearised(2)  # 3 followed states: the dense route
    assert model.is_explicit and len(model.states) == 3
    if route == "sparse":
        monkeypatch.setattr(equations, "_FEW_FOLLOWED", 0)
    elif route == "dae":
        monkeypatch.setattr(equations, "_FEW_FOLLOWED", 0)
        monkeypatch.setattr(equations, "BLOCK_LIMIT", 0)
    model, a, b = _linearised(2)
    assert model.is_explicit == (route != "dae")
    assert np.allclose(a, a_ref, rtol=1e-12, atol=0) and np.allclose(b, b_ref, rtol=1e-12)


def test_one_constraint_over_many_branches_is_linear_in_their_number():
    """Issue 26: 100 parallel branches took minutes (N squared terms in the constraint);
    now every rate is a few terms and the residuals grow with the branches, not their square."""
    sizes = {}
    for n in (6, 12):  # 36 and 144 branches
        model = analyze_full(read_xml(_parallel_branches(n), "branches.xml")).model
        rate_ops = [sympy.count_ops(r) for r in model.derivatives]
        residual_ops = sum(sympy.count_ops(a.residual) for a in model.algebraics)
        assert len(model.states) == n * n - 1 and max(rate_ops) <= 8
        sizes[n] = residual_ops
    assert sizes[12] <= 4.5 * sizes[6]  # 4 times the branches


def _shape(name: str, n: int) -> bytes:
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from shapes import SHAPES

    return SHAPES[name][0](n).encode()


def test_a_ladders_one_loop_is_listed_once_in_the_report():
    """Issue 23: every implicit equation of a 2,000-R ladder named the loop's 4,000
    elements (200 MB of analyze text); each now names a few, the loop is listed once."""
    from converters.pipeline import check
    from converters.report import ELEMENTS_SHOWN, analysis_text

    checked = check(read_xml(_shape("ladder", 20), "ladder20.xml"))
    (loop,) = checked.model.algebraic_loops
    assert len(loop) == 40 and all(a.elements == loop for a in checked.model.algebraics)
    lines = analysis_text(checked).splitlines()
    equations = [line for line in lines if line.startswith("  0 = ")]
    assert len(equations) == len(checked.model.algebraics) == 78
    shown = ", ".join(loop[:ELEMENTS_SHOWN])
    assert all(
        line.endswith(f"[loop: {shown} and {40 - ELEMENTS_SHOWN} more]") for line in equations
    )
    assert lines.count("algebraic loop through: " + ", ".join(loop)) == 1


def test_instances_in_derivative_causality_keep_their_own_states():
    """Issue 23: each dependent inertia's state was found by a search of all of them
    (quadratic); every instance's momentum is still its own, in order."""
    analysis = analyze_full(read_xml(_shape("instances", 6), "instances6.xml"))
    assert not analysis.model.states
    dependent = analysis.derivation.dependent_states
    assert [(str(s), str(q)) for s, q in dependent.items()] == [
        (f"c{k}.p1", f"SF*c{k}.m") for k in range(1, 7)
    ]
