"""The MATLAB and Octave targets, run for real in GNU Octave and compared with Python."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from golden import check_golden
from test_emit_python import MODELS, chain, range_error, read_csv, run_python, write_files

from converters.emitters import matlab, octave
from converters.emitters.mfiles import mstring
from converters.plan.job import EmitJob

EMITTERS = {"matlab": matlab, "octave": octave}
_PY_CSV: dict[str, str] = {}


def octave_cli() -> str:
    """Return the octave-cli executable; fail (never skip) with install advice when absent."""
    exe = shutil.which("octave-cli")
    if exe is None:
        pytest.fail("GNU Octave is required: install it with `apt-get install -y octave`")
    return exe


def run_m(files: dict, where: Path, csv_name="out.csv", call=None) -> str:
    """Write .m files into ``where``, run ``<name>_simulate(csv)`` in Octave; return the CSV."""
    write_files(files, where)
    (sim,) = [f[:-2] for f in files if f.endswith("_simulate.m")]
    code = call or f"{sim}('{csv_name}');"
    res = subprocess.run(
        [octave_cli(), "--no-gui", "--norc", "--quiet", "--eval", code],
        cwd=where,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    return (where / csv_name).read_bytes().decode("utf-8") if call is None else res.stdout


def python_csv(key: str, tmp_path: Path) -> str:
    if key not in _PY_CSV:
        _PY_CSV[key] = run_python(MODELS[key](), tmp_path / "py")
    return _PY_CSV[key]


@pytest.mark.parametrize("dialect", sorted(EMITTERS))
@pytest.mark.parametrize("key", sorted(MODELS))
def test_runs_in_octave_and_matches_python(key, dialect, tmp_path):
    model = MODELS[key]()
    text = run_m(EMITTERS[dialect].emit(EmitJob.of(model)), tmp_path / dialect)
    header, data = read_csv(text)
    pyheader, pydata = read_csv(python_csv(key, tmp_path))
    assert header == pyheader
    assert data.shape == pydata.shape
    assert range_error(pydata[:, 0], pydata[:, 1:], data[:, 0], data[:, 1:]) < 1e-4


# -- MATLAB syntax -------------------------------------------------------

_FORBIDDEN = re.compile(
    r'#|!|"|\+\+|--|\+=|-=|\*=|/=|\b(endfunction|endif|endfor|endwhile|'
    r"endswitch|end_try_catch|unwind_protect|printf|puts|fputs|disp_)\b"
)
_OPEN = re.compile(r"^\s*(function|if|for|while|switch|try|parfor)\b")
_END = re.compile(r"^\s*end\s*;?\s*$")


def _code(line: str) -> str:
    """Return ``line`` without its char literals and % comment (transpose kept)."""
    out, k, prev = [], 0, ""
    while k < len(line):
        ch = line[k]
        if ch == "%":
            break
        if ch == "'" and not (prev.isalnum() or prev in ")]}'._"):
            k += 1
            while k < len(line):
                if line[k] == "'" and line[k + 1 : k + 2] == "'":
                    k += 2
                elif line[k] == "'":
                    break
                else:
                    k += 1
            out.append("''")
            prev = "'"
            k += 1
            continue
        out.append(ch)
        prev = ch
        k += 1
    return "".join(out)


def matlab_violations(name: str, text: str) -> list[str]:
    """Return the Octave-only constructs found in one emitted .m file."""
    bad = []
    depth = 0
    code_lines = [(n, _code(ln)) for n, ln in enumerate(text.splitlines(), 1)]
    first = next((c for _, c in code_lines if c.strip()), "")
    if name != "Contents.m" and not first.lstrip().startswith("function"):
        bad.append(f"{name}: not a function file (a script)")
    if name == "Contents.m" and first.strip():
        bad.append("Contents.m holds code")
    for n, c in code_lines:
        m = _FORBIDDEN.search(c)
        if m:
            bad.append(f"{name}:{n}: {m.group(0)!r} in {c.strip()!r}")
        if _OPEN.match(c):
            depth += 1
        elif _END.match(c):
            depth -= 1
    if depth != 0:
        bad.append(f"{name}: {depth} block(s) not closed by end")
    return bad


@pytest.mark.parametrize("key", sorted(MODELS))
def test_matlab_output_has_no_octave_only_syntax(key):
    for name, text in matlab.emit(EmitJob.of(MODELS[key]())).items():
        assert matlab_violations(name, text) == []


def test_syntax_scanner_catches_octave_only():
    assert matlab_violations("f.m", "function y = f(x)\n  y = x != 1;\nendfunction\n")
    assert matlab_violations("f.m", "function y = f(x)\n  # c\n  y = 1;\nend\n")
    assert matlab_violations("f.m", 'function y = f(x)\n  y = "s";\nend\n')
    assert matlab_violations("f.m", "function y = f(x)\n  y = 1;\n")
    assert matlab_violations("s.m", "y = 1;\nfunction g()\nend\n")
    assert not matlab_violations(
        "f.m", "function y = f(x)\n  y = x.' + 1; % note # !\n  s = 'it''s # !';\nend\n"
    )


def test_mstring_cannot_escape():
    assert mstring("a'b") == "'a''b'"
    assert mstring("x\ny") == "['x' char(10) 'y']"
    assert mstring("") == "''"


def test_large_models_are_sparse_and_run():
    files = matlab.emit(EmitJob.of(chain(300)))
    (ss,) = [t for f, t in files.items() if f.endswith("_ss.m")]
    assert "A = sparse([" in ss
    (jac,) = [t for f, t in files.items() if f.endswith("_jacobian.m")]
    assert "_ss(p)" in jac


@pytest.mark.parametrize("dialect", sorted(EMITTERS))
def test_large_chain_runs_sparse(dialect, tmp_path):
    model = chain(300)
    text = run_m(EMITTERS[dialect].emit(EmitJob.of(model)), tmp_path / dialect)
    header, data = read_csv(text)
    pyheader, pydata = read_csv(run_python(model, tmp_path / "py"))
    assert range_error(pydata[:, 0], pydata[:, 1:], data[:, 0], data[:, 1:]) < 1e-4


@pytest.mark.parametrize("dialect", sorted(EMITTERS))
def test_ss_and_params_api(dialect, tmp_path):
    files = EMITTERS[dialect].emit(EmitJob.of(MODELS["rlc"]()))
    out = run_m(
        files,
        tmp_path,
        call=(
            "p = rlc_params(); q = rlc_params(struct('R', 2)); "
            "[A, B, C, D] = rlc_ss(p); "
            "fprintf('%.17g %.17g %.17g %d %d\\n', q.tau, p.tau, A(2, 2), size(B, 1), size(D, 2)); "
            "try, rlc_params(struct('nope', 1)); disp('no error'); catch err, disp('error ok'); end"
        ),
    )
    assert out.split()[:5] == ["0.25", "0.5", "-2", "2", "1"]
    assert "error ok" in out


def test_emit_twice_identical_m():
    for key in sorted(MODELS):
        for mod in EMITTERS.values():
            assert mod.emit(EmitJob.of(MODELS[key]())) == mod.emit(EmitJob.of(MODELS[key]()))


@pytest.mark.parametrize("dialect", sorted(EMITTERS))
@pytest.mark.parametrize("key", ["rlc", "dc_motor"])
def test_golden_m(key, dialect):
    for name, text in EMITTERS[dialect].emit(EmitJob.of(MODELS[key]())).items():
        check_golden(f"{dialect}/{key}/{name}", text)


# -- the corpus, through the real analysis ------------------------------

CORPUS = sorted(
    p
    for p in (Path(__file__).parent.parent / "corpus").glob("*/*.*")
    if p.suffix in (".xml", ".json") and p.name != "expected.json"
)


@pytest.mark.parametrize("path", CORPUS, ids=[p.name for p in CORPUS])
def test_corpus_model_emits_stably_in_matlab_syntax(path):
    """Every corpus model: emitting twice gives the same text, and MATLAB output stays MATLAB.

    Running each target and comparing it with the reference is the job of
    ``bgconvert check corpus`` (scripts/test.sh), which does it once for all targets.
    """
    from converters.emitters import modelica, modelica_equations
    from converters.emitters import python as pyemit
    from converters.pipeline import load_checked

    # Two conversions, each with its one job (and plan) for every target.
    job, again = (load_checked(str(path)).emit_job(path.name) for _ in range(2))
    emitters = {
        "python": pyemit.emit,
        **{d: m.emit for d, m in EMITTERS.items()},
        "modelica-equations": modelica_equations.emit,
        "modelica": modelica.emit,
    }
    for target, emit in emitters.items():
        first = emit(job)
        assert emit(again) == first, f"{target} is not stable"
        if target == "matlab":
            for name, text in first.items():
                assert matlab_violations(name, text) == []


@pytest.mark.parametrize("dialect", sorted(EMITTERS))
def test_inputs_bonds_and_quiet_outputs(dialect, tmp_path):
    """Issue 13: _simulate takes input functions and records bonds; [t, x, y] = _simulate()
    prints nothing (the trajectory went to the screen before)."""
    from test_emit_python import load_module, parallel_rc

    model = parallel_rc(external=True)
    out = run_m(
        EMITTERS[dialect].emit(EmitJob.of(model)),
        tmp_path / dialect,
        call=(
            "[tt, xs, ys] = parallel_rc_simulate('', [], struct('SRC', @(t) 2 * sin(t)), true); "
            "disp('---'); fprintf('%.12g ', ys(end, :)); fprintf('\\n'); "
            "[tt, xs, ys] = parallel_rc_simulate(); fprintf('%.12g\\n', ys(end))"
        ),
    )
    before, after = out.split("---")
    assert before.strip() == ""  # nothing printed by the first call
    last = [float(v) for v in after.split()]
    mod = load_module(model, tmp_path / "py")
    _, _, y_ = mod.simulate(inputs={"SRC": lambda t: 2.0 * np.sin(t)}, bonds=True)
    np.testing.assert_allclose(last[:7], y_[-1], rtol=1e-4, atol=1e-6)
    _, _, y0 = mod.simulate()
    assert last[7] == pytest.approx(y0[-1, 0], rel=1e-4)


def test_parameter_only_factors_and_shared_subtrees_are_constants():
    """lower() hoists what reads parameters only: the constant factors of a product that also
    moves, and a parameter-only subtree also read inside a larger constant."""
    from sympy import Symbol, tanh

    from converters.printing.statements import lower

    q, a, b, c = (Symbol(n) for n in "qabc")
    inner = a + b
    exprs = [q * a * c / b, tanh(q * inner) + inner / c]
    low = lower(exprs, {q})
    gathered = {e: rest for e, (constant, rest) in low.regroups.items()}
    assert q * a * c / b in gathered and gathered[q * a * c / b] == [q]
    assert a * c / b in low.constants
    # a + b is read by the moving q*(a + b) and inside the constant (a + b)/c: both hoisted.
    assert inner in low.constants and inner / c in low.constants
    # Only q is read at run time: every parameter is inside a constant.
    assert low.symbols == {q}


def test_a_large_algebraic_loop_is_solved_sparse(tmp_path):
    """A ladder of 60 R is one loop of 238 unknowns: its Gz is built with sparse(), and both
    .m targets run in Octave and match the verifier's reference."""
    from conftest import benchmark_shape

    from converters.pipeline import load_checked
    from converters.verify.verifier import verify

    path = tmp_path / "ladder60.xml"
    path.write_text(benchmark_shape("ladder", 60), encoding="utf-8")
    checked = load_checked(str(path))
    job = checked.emit_job(path.name)
    for emit in (matlab.emit, octave.emit):
        residual = next(t for n, t in emit(job).items() if n.endswith("_residual.m"))
        assert "Gz = sparse([" in residual and "zeros(238, 238)" not in residual
    report = verify(checked, ["matlab", "octave"], workdir=tmp_path / "verify")
    assert [t.status for t in report.targets] == ["pass", "pass"], report.targets
