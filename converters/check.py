"""``bgconvert check DIR`` and the pre-commit hooks ``hook-validate`` and ``hook-verify``.

``check`` runs validate -> analyze -> sidecar -> verify on every model under
DIR (:mod:`converters.corpus`).  Exit status: 0 when every model passes every
stage, 1 when any model fails a stage (a broken model file included: the
check ran and found it), 2 when DIR cannot be read or holds no model at all
(a CI job pointed at the wrong folder must not pass).

The hooks exit 1 when a file has problems: pre-commit treats any non-zero
status as a failure, and 1 is what linters use for findings, so 2 stays
free for usage errors (argparse) that mean the hook itself is misconfigured.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from converters.corpus import (
    DEFAULT_STAGES,
    CheckOptions,
    ModelResult,
    ModelSpec,
    discover,
    is_bondgraph,
    run_model,
)
from converters.errors import BgError
from converters.sidecar import SIDECAR_NAME

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _targets(text: str | None) -> tuple[str, ...] | None:
    if text is None or text == "all":
        return None
    return tuple(t.strip() for t in text.split(",") if t.strip())


def check_parser() -> argparse.ArgumentParser:
    """Return the parser of ``bgconvert check``."""
    parser = argparse.ArgumentParser(
        prog="bgconvert check",
        description="Validate, analyse, compare with expected.json and verify every model "
                    "under DIR.")
    parser.add_argument("dir", metavar="DIR")
    parser.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                        help="models checked in parallel (default 1)")
    parser.add_argument("--junit", metavar="PATH", help="write JUnit XML to PATH")
    parser.add_argument("--targets", metavar="LIST",
                        help="comma-separated verifier targets (default: all)")
    parser.add_argument("--no-verify", action="store_true",
                        help="stop after the sidecar comparison")
    return parser


def cmd_check(argv: list[str]) -> int:
    """Check every model under a directory; print progress, a summary and maybe JUnit."""
    from converters.junit import write_junit

    args = check_parser().parse_args(argv)
    if args.jobs < 1:
        check_parser().error("-j must be at least 1")
    try:
        specs = discover(args.dir)
    except OSError as exc:
        print(f"bgconvert check: {args.dir}: cannot read: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not specs:
        print(f"bgconvert check: {args.dir}: no bond-graph model found", file=sys.stderr)
        return EXIT_BAD_INPUT
    stages = tuple(s for s in DEFAULT_STAGES if not (args.no_verify and s == "verify"))
    options = CheckOptions(stages=stages, targets=_targets(args.targets))
    start = time.perf_counter()
    results = run_all(specs, options, args.jobs, _progress(len(specs)))
    elapsed = time.perf_counter() - start
    sys.stdout.write(summary(results, elapsed))
    if args.junit:
        write_junit(results, args.junit)
    return EXIT_OK if all(r.ok for r in results) else EXIT_FAILED


def run_all(specs: Sequence[ModelSpec], options: CheckOptions, jobs: int = 1,
            done: Callable[[ModelResult], None] | None = None) -> list[ModelResult]:
    """Check ``specs`` (in ``jobs`` processes when above 1); return results in their order.

    ``done`` is called with each result as it completes, for progress output.
    """
    done = done or (lambda result: None)
    if jobs == 1:
        results = []
        for spec in specs:
            results.append(run_model(spec, options))
            done(results[-1])
        return results
    by_index: dict[int, ModelResult] = {}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_model, spec, options): i for i, spec in enumerate(specs)}
        for future in as_completed(futures):
            by_index[futures[future]] = future.result()
            done(by_index[futures[future]])
    return [by_index[i] for i in range(len(specs))]


# ---------------------------------------------------------------- output


def model_line(result: ModelResult) -> str:
    """Return the one-line verdict of a model."""
    if result.ok:
        return f"PASS {result.name} ({result.seconds:.1f} s)"
    return f"FAIL {result.name}: {result.first_fault}"


def _progress(total: int) -> Callable[[ModelResult], None]:
    if not sys.stdout.isatty():
        return lambda result: print(model_line(result), flush=True)
    try:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
    except ImportError:
        return _carriage_return_progress(total)
    console = Console()
    bar = Progress("[progress.description]{task.description}", BarColumn(),
                   MofNCompleteColumn(), TimeElapsedColumn(), console=console, transient=True)
    task = bar.add_task("checking", total=total)
    bar.start()

    def done(result: ModelResult) -> None:
        if not result.ok:
            console.print(model_line(result), markup=False, highlight=False)
        bar.update(task, advance=1, description=result.name)
        if bar.finished:
            bar.stop()
    return done


def _carriage_return_progress(total: int) -> Callable[[ModelResult], None]:
    count = 0

    def done(result: ModelResult) -> None:
        nonlocal count
        count += 1
        sys.stdout.write("\r\x1b[K")
        if not result.ok:
            sys.stdout.write(model_line(result) + "\n")
        width = 30
        filled = width * count // total
        sys.stdout.write(f"[{'#' * filled}{'.' * (width - filled)}] {count}/{total} "
                         f"{result.name}")
        if count == total:
            sys.stdout.write("\r\x1b[K")
        sys.stdout.flush()
    return done


def summary(results: Sequence[ModelResult], elapsed: float) -> str:
    """Return the summary table, the failures and a closing count."""
    rows = [("model", "states", "stages ok", "targets pass/fail", "seconds")]
    for r in results:
        run = [s for s in r.stages if s.status != "skipped"]
        passed = sum(s.status == "pass" for s in run)
        ok_targets = sum(v == "pass" for v in r.targets.values())
        rows.append((r.name, "-" if r.states is None else str(r.states),
                     f"{passed}/{len(r.stages)}",
                     f"{ok_targets}/{len(r.targets) - ok_targets}" if r.targets else "-",
                     f"{r.seconds:.1f}"))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [""]
    for k, row in enumerate(rows):
        cells = [row[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(row[1:], widths[1:], strict=True)]
        lines.append("  ".join(cells).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    failed = [r for r in results if not r.ok]
    if failed:
        lines.append("")
        lines.append("failures:")
        lines += [f"  {r.name}: {r.first_fault}" for r in failed]
    notes = [(r.name, n) for r in results for n in r.notes]
    if notes:
        lines.append("")
        lines += [f"note: {name}: {n}" for name, n in notes]
    lines.append("")
    lines.append(f"{len(results)} models, {len(results) - len(failed)} passed, {len(failed)} "
                 f"failed in {elapsed:.1f} s")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- hooks


def _one_line(text: str) -> str:
    return text.replace("\n", " ").replace("\r", " ")


def cmd_hook_validate(argv: list[str]) -> int:
    """Pre-commit hook: schema, semantics and causality of the bond-graph files given.

    Files that are not bond graphs (see :func:`converters.corpus.is_bondgraph`)
    are skipped silently, so the hook can match every ``.xml``/``.json``.
    """
    from converters.analysis import flatten
    from converters.analysis.causality import assign_causality
    from converters.cli import load

    parser = argparse.ArgumentParser(
        prog="bgconvert hook-validate",
        description="Check bond-graph files: schema, semantics and causality (for pre-commit).")
    parser.add_argument("files", nargs="*", metavar="FILE")
    args = parser.parse_args(argv)
    status = EXIT_OK
    for path in args.files:
        if not is_bondgraph(path):
            continue
        try:
            # Causality only, not the equations: the hook runs on every commit, and
            # deriving a large model's equations takes tens of seconds.
            assign_causality(flatten(load(path)))
        except BgError as exc:
            for problem in exc.problems:
                print(_one_line(str(problem)))
            status = EXIT_FAILED
    return status


def cmd_hook_verify(argv: list[str]) -> int:
    """Pre-commit hook: verify the bond-graph files given against every target.

    The tolerance comes from an ``expected.json`` beside the file, when there is one.
    """
    parser = argparse.ArgumentParser(
        prog="bgconvert hook-verify",
        description="Emit and run every target for bond-graph files (for pre-commit).")
    parser.add_argument("files", nargs="*", metavar="FILE")
    parser.add_argument("--targets", metavar="LIST",
                        help="comma-separated verifier targets (default: all)")
    args = parser.parse_args(argv)
    options = CheckOptions(stages=("validate", "analyze", "verify"),
                           targets=_targets(args.targets))
    status = EXIT_OK
    for path in args.files:
        if not is_bondgraph(path):
            continue
        sidecar = Path(path).with_name(SIDECAR_NAME)
        result = run_model(ModelSpec(path, path, str(sidecar) if sidecar.is_file() else None),
                           options)
        if result.ok:
            continue
        stage = result.failed_stage
        for fault in stage.faults:
            located = fault if fault.startswith(path) else f"{path}: {stage.name}: {fault}"
            print(_one_line(located))
        status = EXIT_FAILED
    return status
