"""Run each emitted target with its own tool and read its trajectories back.

Every runner has the signature the registry's target rows name:
``run(jobs, workdir, model, *, limit=None, atol=None) -> {target: RunResult}``,
where ``jobs`` maps a target to its emitted files, ``limit`` is the seconds
each target's tool may take (:func:`converters.verify.limits.time_limit`) and
``atol`` the states' absolute tolerances (``EmitPlan.atol``), for a tool that
takes its tolerance at run time rather than from the emitted code (rumoca).  It
writes the files into ``workdir/<target>`` and runs the real tool: CPython
for ``python`` (in a fork of a process that has imported numpy and scipy),
one ``octave-cli`` process for both ``.m`` targets, rumoca for both Modelica
forms and fmpy for FMUs.  A target that reaches its limit
gets the error ``timed out after N s`` (:func:`converters.verify.limits.timed_out`);
the runner still returns a result for every target it was given.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from converters.analysis.model import EquationModel
from converters.core.errors import ToolMissing
from converters.core.orphans import dies_with_parent
from converters.plan.job import EmitJob
from converters.verify import python_server
from converters.verify.limits import timed_out

OCTAVE_HINT = (
    "GNU Octave is not installed: apt-get install octave (the .m targets are run with octave-cli)"
)


@dataclass
class RunResult:
    """What a tool produced: a grid and the outputs by their names in the file."""

    time: np.ndarray | None
    outputs: dict[str, np.ndarray]
    tool: str
    version: str | None
    seconds: float
    error: str | None = None
    timed_out: bool = False
    #: Trajectories of variables recorded besides the outputs, by their names in the file.
    variables: dict[str, np.ndarray] = field(default_factory=dict)


def write_files(files: dict[str, str | bytes], directory: Path) -> None:
    """Write emitted files into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    for rel, content in files.items():
        path = directory / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def read_csv(text: str, model: EquationModel) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Parse a target's CSV: a ``time,<outputs>`` header, one row per grid point."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError("the CSV is empty")
    header = rows[0]
    wanted = [o.name for o in model.outputs]
    if header[0] != "time" or header[1:] != wanted:
        raise ValueError(f"CSV header {header[:6]} does not match time,{','.join(wanted[:5])}")
    data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    if data.size == 0:
        raise ValueError("the CSV has no rows")
    return data[:, 0], {name: data[:, k + 1] for k, name in enumerate(wanted)}


def _tail(text: str, lines: int = 12) -> str:
    parts = [p for p in text.strip().splitlines() if p.strip()]
    return "\n".join(parts[-lines:])


def python_version() -> str:
    """Return the version of the Python that runs emitted modules."""
    return sys.version.split()[0]


def each_target(run_one: Callable[..., RunResult]):
    """Make a runner of one target's files into a runner of the registry's batch form."""

    def run(
        jobs: dict[str, dict],
        workdir: Path,
        model: EquationModel,
        *,
        limit: float | None = None,
        atol: Sequence[float] | None = None,
    ) -> dict[str, RunResult]:
        # These targets carry their per-state tolerances in the emitted code: atol is unused.
        return {
            target: run_one(files, workdir / target, model, limit) for target, files in jobs.items()
        }

    run.__doc__ = run_one.__doc__
    run.__name__ = run_one.__name__
    return run


def _run_python(
    files: dict[str, str],
    workdir: Path,
    model: EquationModel,
    limit: float | None = None,
    extra: tuple[str, ...] = (),
    tool: str = "python",
) -> RunResult:
    """Run the emitted Python module as ``python model.py --csv out.csv``.

    It runs in a fork of a process that has imported numpy and scipy once
    (:mod:`converters.verify.python_server`; ``extra`` modules too), unless a
    new interpreter could see the script differently.
    """
    write_files(files, workdir)
    (script,) = [name for name in files if name.endswith(".py")]
    out = workdir / "result.csv"
    env = _clean_env()
    server = (
        python_server.shared(env, extra)
        if python_server.forkable(workdir / script, extra)
        else None
    )
    t0 = time.perf_counter()
    try:
        if server is not None:
            proc = server.run(script, ["--csv", str(out)], workdir, env, limit)
        else:
            proc = subprocess.run(
                [sys.executable, script, "--csv", str(out)],
                cwd=workdir,
                capture_output=True,
                text=True,
                timeout=limit,
                env=env,
                check=False,
            )
    except subprocess.TimeoutExpired:
        return RunResult(
            None,
            {},
            tool,
            _version(tool),
            time.perf_counter() - t0,
            timed_out(limit),
            timed_out=True,
        )
    version = _version(tool)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0 or not out.exists():
        return RunResult(
            None,
            {},
            tool,
            version,
            seconds,
            _tail(proc.stderr or proc.stdout) or f"exit status {proc.returncode}",
        )
    t, ys = read_csv(out.read_text(encoding="utf-8"), model)
    return RunResult(t, ys, tool, version, seconds)


def _run_control(
    files: dict[str, str], workdir: Path, model: EquationModel, limit: float | None = None
) -> RunResult:
    """Run the emitted plant module of python-control as ``python model_control.py --csv
    out.csv``: it builds the plant and simulates the experiment with
    ``control.input_output_response``, in a fork of a server that imported python-control."""
    return _run_python(
        files, workdir, model, limit, python_server.CONTROL_PRELOAD, "python-control"
    )


def control_version() -> str:
    """Return the version of python-control (the control runner's tool)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("control")
    except PackageNotFoundError:
        raise ToolMissing("python-control is not installed: pip install control") from None


def _version(tool: str) -> str:
    return python_version() if tool == "python" else control_version()


def _clean_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return env


def octave_binary() -> str:
    """Return the path of octave-cli, or raise ToolMissing with the install hint."""
    found = shutil.which("octave-cli") or shutil.which("octave")
    if found is None:
        raise ToolMissing(OCTAVE_HINT)
    return found


_OCTAVE_VERSION: list[str] = []


def octave_version() -> str:
    """Return GNU Octave's version string."""
    if not _OCTAVE_VERSION:
        proc = subprocess.run(
            [octave_binary(), "--version"], capture_output=True, text=True, timeout=60, check=False
        )
        first = (proc.stdout or "").splitlines()[:1]
        _OCTAVE_VERSION.append(
            first[0].replace("GNU Octave, version ", "").strip() if first else "unknown"
        )
    return _OCTAVE_VERSION[0]


def _octave_quote(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


def run_octave(
    jobs: dict[str, dict[str, str]],
    workdir: Path,
    model: EquationModel,
    *,
    limit: float | None = None,
    atol: Sequence[float] | None = None,
) -> dict[str, RunResult]:
    """Run several ``.m`` targets in one octave-cli process, each within ``limit`` seconds.

    ``jobs`` maps a target name to its emitted files; each target's
    ``*_simulate.m`` is called with a CSV path, inside ``workdir/<target>``.
    The driver marks when each target starts; a target that runs past the
    limit is stopped with the process, and the targets after it run in a
    fresh one.
    """
    binary = octave_binary()
    version = octave_version()
    results: dict[str, RunResult] = {}
    pending: dict[str, _OctaveJob] = {}
    for target, files in jobs.items():
        directory = workdir / target
        write_files(files, directory)
        sims = sorted(n for n in files if n.endswith("_simulate.m"))
        if len(sims) != 1:
            results[target] = RunResult(
                None,
                {},
                "octave-cli",
                version,
                0.0,
                "no single *_simulate.m among the emitted files",
            )
            continue
        pending[target] = _OctaveJob(target, directory, sims[0][:-2])
    batch = 0
    while pending:
        batch += 1
        done = _octave_batch(binary, list(pending.values()), workdir / f"octave-{batch}", limit)
        for target, (seconds, error, late) in done.items():
            job = pending.pop(target)
            results[target] = _octave_result(job, model, version, seconds, error, late)
    return {target: results[target] for target in jobs}


@dataclass
class _OctaveJob:
    target: str
    directory: Path
    function: str

    @property
    def csv(self) -> Path:
        return self.directory / "result.csv"

    @property
    def started(self) -> Path:
        return self.directory / "started.txt"

    @property
    def done(self) -> Path:
        return self.directory / "seconds.txt"


def _octave_driver(jobs: list[_OctaveJob]) -> str:
    script = ["more off;"]
    for job in jobs:
        script += [
            f"cd({_octave_quote(str(job.directory))});",
            f"fid__ = fopen({_octave_quote(str(job.started))}, 'w'); fclose(fid__);",
            "t0__ = tic;",
            "try",
            f"  {job.function}({_octave_quote(str(job.csv))});",
            "catch err__",
            f"  fprintf(2, '%s: %s\\n', {_octave_quote(job.target)}, err__.message);",
            "end",
            f"fid__ = fopen({_octave_quote(str(job.done))}, 'w'); "
            "fprintf(fid__, '%.6f', toc(t0__)); fclose(fid__);",
            "clear functions;",
        ]
    return "\n".join(script) + "\n"


def _octave_batch(
    binary: str, jobs: list[_OctaveJob], logdir: Path, limit: float | None
) -> dict[str, tuple[float, str | None, bool]]:
    """Run ``jobs`` in one process; return target -> (seconds, stderr, timed out).

    Targets after one that timed out are left out of the answer: they have not run.
    """
    logdir.mkdir(parents=True, exist_ok=True)
    driver = logdir / "bgconvert_driver.m"
    driver.write_text(_octave_driver(jobs), encoding="utf-8")
    for job in jobs:
        for marker in (job.started, job.done, job.csv):
            marker.unlink(missing_ok=True)
    t0 = time.perf_counter()
    late: _OctaveJob | None = None
    with open(logdir / "stdout.txt", "wb") as out, open(logdir / "stderr.txt", "wb") as err:
        proc = subprocess.Popen(
            dies_with_parent([binary, "--no-gui", "--quiet", "--norc", str(driver)]),
            cwd=logdir,
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            late = _watch(proc, jobs, limit)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    total = time.perf_counter() - t0
    stderr = (logdir / "stderr.txt").read_text(encoding="utf-8", errors="replace")
    answer = {}
    for job in jobs:
        if job is late:
            answer[job.target] = (limit, None, True)
            break
        if late is not None and not job.done.exists():
            break
        seconds = float(job.done.read_text() or total) if job.done.exists() else total
        lines = [ln for ln in stderr.splitlines() if job.target in ln] or [
            stderr or f"exit status {proc.returncode}"
        ]
        answer[job.target] = (seconds, _tail("\n".join(lines)), False)
    return answer


def _watch(
    proc: subprocess.Popen, jobs: list[_OctaveJob], limit: float | None
) -> _OctaveJob | None:
    """Wait for ``proc``; return the job that ran past ``limit`` (the process is then killed).

    A target's time runs from its start marker; Octave's start-up counts
    against the first target, and the moment between two targets against the next.
    """
    start = time.time()
    poll = 0.05
    while True:
        try:
            proc.wait(timeout=poll)
            return None
        except subprocess.TimeoutExpired:
            poll = min(2 * poll, 1.0)
        if limit is None:
            continue
        began, running = start, None
        for job in jobs:
            if not job.done.exists():
                running = job
                if job is not jobs[0] and job.started.exists():
                    began = job.started.stat().st_mtime
                break
            began = job.done.stat().st_mtime
        if running is not None and time.time() - began > limit:
            os.killpg(proc.pid, signal.SIGKILL)
            return running


def _octave_result(
    job: _OctaveJob,
    model: EquationModel,
    version: str,
    seconds: float,
    error: str | None,
    late: bool,
) -> RunResult:
    if late:
        return RunResult(
            None, {}, "octave-cli", version, seconds, timed_out(seconds), timed_out=True
        )
    if not job.csv.exists():
        return RunResult(None, {}, "octave-cli", version, seconds, error)
    try:
        t, ys = read_csv(job.csv.read_text(encoding="utf-8"), model)
    except ValueError as exc:
        return RunResult(None, {}, "octave-cli", version, seconds, str(exc))
    return RunResult(t, ys, "octave-cli", version, seconds)


def _positional(model: EquationModel, names: list[str], values: dict[str, np.ndarray]):
    """Map a tool's output variables back to the file's names, in declaration order."""
    wanted = [o.name for o in model.outputs]
    if len(names) != len(wanted):
        raise ValueError(
            f"the tool reports {len(names)} outputs ({', '.join(names[:6])}), "
            f"the model declares {len(wanted)}"
        )
    return {w: values[n] for w, n in zip(wanted, names)}


def _run_modelica(
    files: dict[str, str],
    workdir: Path,
    model: EquationModel,
    variables: dict[str, str] | None = None,
    limit: float | None = None,
    atol: Sequence[float] | None = None,
) -> RunResult:
    """Load and simulate an emitted Modelica file with rumoca (its wall-clock limit ``limit``).

    Free inputs are driven by their test signals through a harness model
    beside the emitted one (see :mod:`converters.verify.rumoca_runner`).
    ``variables`` maps names of the file (``e4``, ``c1.f5``) to the emitted
    model's names; their trajectories come back in ``RunResult.variables``.
    rumoca takes one absolute tolerance, for every unknown of the model, the
    algebraic ones (efforts, flows) too: the smallest of the experiment's atol
    and the states' (the experiment's atol times each state's nominal).  The
    states' alone were too loose where the states are large: the 3.6e7 J of a
    house's air gave atol 0.036, which rumoca applied to its temperature of
    30 degC, off by 1 % of its range.  It is rounded down to a power of ten:
    never looser, and the value tools are tried at (rumoca 0.10.2's interval
    sampler failed its own consistency check at 2.07e-10 on bgt/modular, and
    ran at every power of ten around it).
    """
    from converters.emitters.modelica_common import class_name, explain_tool_error
    from converters.verify import rumoca_runner

    version = rumoca_runner.version()
    write_files(files, workdir)
    (mo,) = [n for n in files if n.endswith(".mo")]
    exp = model.experiment
    free = [u for u in model.inputs if u.external]
    t0 = time.perf_counter()
    try:
        run = rumoca_runner.simulate(
            workdir / mo,
            class_name(model.name),
            start=exp.start,
            stop=exp.stop,
            points=exp.points,
            rtol=exp.rtol,
            atol=_power_of_ten_below(min([exp.atol, *(atol or ())])),
            names=list((variables or {}).values()),
            drive=_modelica_drive(free, model) if free else None,
            max_seconds=limit,
        )
        outputs = _positional(model, run.outputs, run.values)
    except ToolMissing:
        raise
    except Exception as exc:  # rumoca reports compile and solver faults as exceptions
        seconds = time.perf_counter() - t0
        if limit is not None and seconds >= limit:
            return RunResult(None, {}, "rumoca", version, seconds, timed_out(limit), timed_out=True)
        text = explain_tool_error(
            f"{type(exc).__name__}: {exc}", files[mo], str(workdir / mo), model.source
        )
        return RunResult(None, {}, "rumoca", version, seconds, _tail(text))
    recorded = {name: run.values[ref] for name, ref in (variables or {}).items()}
    return RunResult(
        run.time, outputs, "rumoca", version, time.perf_counter() - t0, variables=recorded
    )


def _power_of_ten_below(value: float) -> float:
    """Return the largest power of ten not above ``value`` (> 0)."""
    import math

    return 10.0 ** math.floor(math.log10(value) + 1e-12)


def _modelica_drive(free, model: EquationModel) -> list[str]:
    """Return the Modelica text of each free input's test signal (numbers and time only)."""
    from converters.analysis.api import parameter_substitution
    from converters.analysis.model import TIME
    from converters.printing.modelica import ModelicaPrinter

    subs = parameter_substitution(model)
    code = ModelicaPrinter({TIME: "time"}).print_expr
    return [code(u.value.xreplace(subs)) for u in free]


def run_modelica(
    jobs: dict[str, dict],
    workdir: Path,
    model: EquationModel,
    *,
    variables: dict[str, dict[str, str]] | None = None,
    limit: float | None = None,
    atol: Sequence[float] | None = None,
) -> dict[str, RunResult]:
    """Run each Modelica target's file in rumoca.

    Parameters
    ----------
    jobs, workdir, model
        As every runner (see the module docstring).
    variables : dict, optional
        Per target, the variables to record besides the outputs, as
        ``{name in the file: Modelica name}``; :func:`modelica_variables`
        gives every bond variable, state and signal.
    limit : float, optional
        Each simulation's wall-clock limit in seconds.
    atol : sequence of float, optional
        The states' absolute tolerances (``EmitPlan.atol``).
    """
    return {
        target: _run_modelica(
            files, workdir / target, model, (variables or {}).get(target), limit, atol
        )
        for target, files in jobs.items()
    }


def modelica_variables(job: EmitJob, targets) -> dict[str, dict[str, str]]:
    """Return, for each Modelica target among ``targets``, every variable it can record.

    The acausal target has every bond's effort and flow, every state and
    signal (``e4``, ``f4``, ``q4``, ``c1.e5``, ``c1.p_cyl``); the flat target
    has the states, inputs, algebraic unknowns and outputs.
    """
    from converters.emitters import modelica, modelica_equations

    found = {}
    if "modelica" in targets:
        found["modelica"] = modelica.variable_names(job.acausal)
    if "modelica-equations" in targets:
        found["modelica-equations"] = modelica_equations.variable_names(job.model)
    return found


def _run_fmu(
    files: dict[str, bytes], workdir: Path, model: EquationModel, limit: float | None = None
) -> RunResult:
    """Validate and simulate an emitted FMU with fmpy (CVode), stopping at ``limit`` seconds."""
    import fmpy

    from converters.verify import fmu_runner

    version = fmpy.__version__
    write_files(files, workdir)
    (name,) = [n for n in files if n.endswith(".fmu")]
    path = workdir / name
    exp = model.experiment
    t0 = time.perf_counter()
    try:
        problems = fmu_runner.validate(path)
        if problems:
            return RunResult(
                None,
                {},
                "fmpy",
                version,
                time.perf_counter() - t0,
                "fmpy validate: " + "; ".join(problems[:5]),
            )
        md = fmpy.read_model_description(str(path))
        names = [v.name for v in md.modelVariables if v.causality == "output"]
        signals = _test_signals(model, md)
        if signals is None:
            t, values = fmu_runner.simulate(
                path,
                start=exp.start,
                stop=exp.stop,
                points=exp.points,
                rtol=exp.rtol,
                outputs=names,
                timeout=limit,
            )
        else:  # free inputs, driven by their test signals with their slopes
            t, values = fmu_runner.co_simulate(
                path,
                signals,
                start=exp.start,
                stop=exp.stop,
                points=exp.points,
                rtol=exp.rtol,
                outputs=names,
                timeout=limit,
            )
        # fmpy stops quietly at its timeout and returns the grid up to there.
        step = (exp.stop - exp.start) / max(exp.points - 1, 1)
        if len(t) == 0 or t[-1] < exp.stop - 0.5 * step:
            seconds = time.perf_counter() - t0
            if limit is not None and seconds >= limit:
                return RunResult(
                    None, {}, "fmpy", version, seconds, timed_out(limit), timed_out=True
                )
        outputs = _positional(model, names, values)
    except Exception as exc:
        return RunResult(
            None,
            {},
            "fmpy",
            version,
            time.perf_counter() - t0,
            _tail(f"{type(exc).__name__}: {exc}"),
        )
    return RunResult(t, outputs, "fmpy", version, time.perf_counter() - t0)


def _test_signals(model: EquationModel, md) -> dict | None:
    """The free inputs' documented test signals as functions of time (None without any)."""
    free = [u for u in model.inputs if u.external]
    if not free:
        return None
    from converters.analysis.api import parameter_substitution
    from converters.analysis.model import TIME
    from converters.analysis.subs import replace
    from converters.plan.numeric import lambdify

    subs = parameter_substitution(model)
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    return {
        name: lambdify([TIME], replace(u.value, subs), scalar=True) for u, name in zip(free, names)
    }


run_python = each_target(_run_python)
run_control = each_target(_run_control)
run_fmu = each_target(_run_fmu)
