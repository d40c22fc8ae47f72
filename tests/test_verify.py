"""The verifier: planted faults are caught, missing tools are reported, the report has its shape."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from converters.pipeline import load, load_checked
from converters.verify.verifier import verify
from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]
DC_MOTOR = ROOT / "corpus" / "dc_motor" / "dc_motor.xml"


def test_planted_fault_in_emitted_python_is_caught_and_named():
    def plant(target, files):
        (name,) = files
        text = files[name]
        # Double the armature resistance inside the emitted right-hand side only.
        assert "1.2" in text
        return {name: text.replace("1.2", "2.4", 1)}

    report = verify(load_checked(str(DC_MOTOR)), ["python"], patch=plant)
    (result,) = report.targets
    assert result.status == "fail"
    failed = [o.name for o in result.outputs if not o.passed]
    assert "current" in failed and "current" in result.error
    assert not report.ok


def test_planted_fault_in_octave_target_is_caught():
    def plant(target, files):
        name = next(n for n in files if n.endswith("_params.m"))
        patched = dict(files)
        assert "'Ra', 1.2)" in files[name]
        patched[name] = files[name].replace("'Ra', 1.2)", "'Ra', 1.5)")
        return patched

    report = verify(load_checked(str(DC_MOTOR)), ["octave", "matlab"], patch=plant)
    for result in report.targets:
        assert result.status == "fail", (result.target, result.error)
        assert "current" in result.error


def _env_without_octave(tmp_path: Path) -> dict[str, str]:
    """A PATH that keeps this Python and git but has no octave on it."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for tool in ("git", "gcc", "cc"):
        found = shutil.which(tool)
        if found:
            (bindir / tool).symlink_to(found)
    env = dict(os.environ)
    env["PATH"] = str(bindir)
    return env


def test_missing_tool_is_an_error_with_its_install_hint(tmp_path):
    report_path = tmp_path / "report.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "converters.cli",
            "verify",
            str(DC_MOTOR),
            "--targets",
            "python,octave",
            "--report",
            str(report_path),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=_env_without_octave(tmp_path),
        timeout=600,
        check=False,
    )
    assert proc.returncode == 1, proc.stderr
    report = json.loads(report_path.read_text())
    by_target = {t["target"]: t for t in report["targets"]}
    assert by_target["python"]["status"] == "pass"
    assert by_target["octave"]["status"] == "error"
    assert "apt-get install octave" in by_target["octave"]["error"]
    assert "apt-get install octave" in proc.stdout


def test_report_json_shape_and_exit_status(tmp_path):
    # Issue 16: --report and --plot into folders that do not exist yet are created.
    report_path = tmp_path / "reports" / "new" / "r.json"
    plots = tmp_path / "plots" / "dc_motor"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "converters.cli",
            "verify",
            str(DC_MOTOR),
            "--targets",
            "python,modelica-equations",
            "--report",
            str(report_path),
            "--plot",
            str(plots),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads(report_path.read_text())
    assert report["model"] == "dc_motor"
    assert {"rtol", "atol", "method", "points", "breakpoints"} <= set(report["reference"])
    assert report["reference"]["breakpoints"] == [0.01]
    assert {"rtol", "atol", "measure"} <= set(report["tolerances"])
    assert [t["target"] for t in report["targets"]] == ["python", "modelica-equations"]
    for t in report["targets"]:
        assert set(t) >= {
            "target",
            "status",
            "max_error",
            "outputs",
            "tool",
            "tool_version",
            "seconds",
            "error",
        }
        assert t["status"] == "pass"
        assert set(t["outputs"]) == {"omega_load", "current"}
        assert t["max_error"] < 1e-4
        assert t["tool_version"]
    checks = {c["name"]: c for c in report["checks"]}
    assert checks["state_space"]["status"] == "pass"
    assert checks["energy_balance"]["status"] == "pass"
    pngs = sorted(p.name for p in plots.glob("*.png"))
    assert pngs == ["dc_motor_current.png", "dc_motor_omega_load.png"]
    assert "python" in proc.stdout and "omega_load" in proc.stdout
    # Issue 16: progress on stderr as it goes: each tool's start, each target's result as
    # soon as it has one; stdout holds the table only.
    prefix = "verify dc_motor.xml: "
    progress = [line[len(prefix) :] for line in proc.stderr.splitlines() if line.startswith(prefix)]
    assert progress[0].startswith("plan: 4 states"), progress
    assert progress[1].startswith("reference: "), progress

    def first(start):
        return next(i for i, line in enumerate(progress) if line.startswith(start))

    assert first("running python in python (limit ") < first("python: pass, max error ")
    assert first("running modelica-equations in rumoca (limit ") < first(
        "modelica-equations: pass, max error "
    ), progress
    assert not any(line.startswith(prefix) for line in proc.stdout.splitlines())
    for t in report["targets"]:
        assert t["time_limit"] >= 120 and t["timed_out"] is False


def test_bad_input_exits_2(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text(DC_MOTOR.read_text().replace('to="C9"', 'to="C99"'))
    proc = subprocess.run(
        [sys.executable, "-m", "converters.cli", "verify", str(bad)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert "C99" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("target", ["nonsense"])
def test_unknown_target_is_refused(target):
    from converters.core.errors import BgError

    with pytest.raises(BgError):
        verify(load_checked(str(DC_MOTOR)), [target])


def test_misspelt_target_is_a_usage_error():
    # Issue 16: a misspelt target is exit 2 with the list of targets, before anything runs.
    proc = run_cli("verify", DC_MOTOR, "--targets", "pyhton,fmu")
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert "usage: bgconvert verify" in err and "'pyhton'" in err
    assert "python, matlab, octave, modelica, modelica-equations, fmu" in err
    assert "analysis:" not in err and "Traceback" not in err


@pytest.mark.parametrize("where", ["file", "folder"])
def test_report_that_cannot_be_written_is_refused_before_the_run(tmp_path, where):
    # Issue 16: today the run went on for 21 s and died with exit 70 (FileNotFoundError).
    blocker = tmp_path / "taken"
    blocker.write_text("a file, not a folder")
    report = blocker / "x.json" if where == "file" else tmp_path
    proc = run_cli("verify", DC_MOTOR, "--targets", "python", "--report", report)
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert str(report) in err and "Traceback" not in err and "internal error" not in err
    assert "analysis:" not in err  # refused before anything ran
    assert not list(tmp_path.glob("**/.*.tmp"))


def test_tools_past_their_limit_are_timed_out_targets_and_the_report_is_written(tmp_path):
    # Issue 14/16: a tool running past its limit is that target's "error: timed out after
    # N s", never an internal error, and the report is still written.  A limit scaled
    # down to microseconds stops every real tool: CPython, octave-cli, rumoca, fmpy.
    report_path = tmp_path / "r.json"
    targets = "python,octave,matlab,modelica-equations,fmu"
    proc = run_cli(
        "verify",
        DC_MOTOR,
        "--targets",
        targets,
        "--time-scale",
        "1e-7",
        "--report",
        report_path,
        timeout=600,
    )
    out, err = proc.stdout.decode(), proc.stderr.decode()
    assert proc.returncode == 1, out + err
    assert "internal error" not in out + err and "Traceback" not in err
    report = json.loads(report_path.read_text())
    assert [t["target"] for t in report["targets"]] == targets.split(",")
    for t in report["targets"]:
        assert t["status"] == "error" and t["timed_out"] is True, t
        assert t["error"].startswith("timed out after ") and t["error"].endswith(" s"), t
        assert f"{t['target']}: error: timed out after " in out
    assert not report["ok"]


def test_octave_target_past_its_limit_is_stopped_and_the_next_one_runs(tmp_path):
    # Both .m targets share one octave-cli process: the one that hangs is killed at its
    # limit, and the other runs in a fresh process and passes.
    from converters.verify.limits import seconds_text, time_limit

    checked = load_checked(str(DC_MOTOR))
    limit = 15.0

    def hang(target, files):
        if target != "matlab":
            return files
        name = next(n for n in files if n.endswith("_simulate.m"))
        text = files[name]
        body = text.index("\n", text.index("\nfunction ") + 1) + 1
        return {**files, name: text[:body] + "pause(3600);\n" + text[body:]}

    scale = limit / time_limit(checked.model, breakpoints=1)
    report = verify(checked, ["matlab", "octave"], patch=hang, time_scale=scale, workdir=tmp_path)
    matlab, octave = report.targets
    assert matlab.status == "error" and matlab.timed_out, matlab
    # 15 s, or more when a loaded machine slowed the reference simulation down.
    assert 15 <= matlab.time_limit < 120 and matlab.seconds < matlab.time_limit + 10
    assert matlab.error == f"timed out after {seconds_text(matlab.time_limit)} s"
    assert octave.status == "pass" and not octave.timed_out, octave.error


def test_time_limit_follows_the_experiment_and_the_size():
    import dataclasses

    from converters.analysis import analyze
    from converters.verify.limits import BASE_SECONDS, REFERENCE_FACTOR, time_limit

    small = analyze(load(str(ROOT / "corpus" / "rlc_series" / "rlc_series.xml")))
    big = analyze(load(str(DC_MOTOR)))

    def exp(model, **change):
        return dataclasses.replace(
            model, experiment=dataclasses.replace(model.experiment, **change)
        )

    base = time_limit(small)
    assert base > BASE_SECONDS
    assert time_limit(big) > base  # more states and nodes
    assert time_limit(exp(small, points=10 * small.experiment.points)) > base
    assert time_limit(small, breakpoints=20) > base
    assert time_limit(exp(small, rtol=1e-12)) > time_limit(exp(small, rtol=1e-6))
    assert time_limit(exp(small, rtol=1e-3)) == time_limit(exp(small, rtol=1e-6))
    assert time_limit(small, scale=3) == pytest.approx(3 * base)
    # A machine that took long over the reference stretches the limit.
    assert time_limit(small, reference_seconds=60) == pytest.approx(REFERENCE_FACTOR * 60)
