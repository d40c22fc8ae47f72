"""The ``bgconvert`` command line.

``bgconvert IN --to FORMAT`` converts; the other jobs are sub-commands in
:data:`COMMANDS`, so a new one (``analyze``, ``tf``, ``verify``, ``check``)
is one function and one table line.  Exit status: 0 success, 1 converted
but verification failed, 2 bad input or usage.  Bad input never shows a
traceback: it is reported as ``file:line:col: message`` lines.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from converters import __version__
from converters.errors import BgError, Problem, ToolMissing
from converters.io import MAX_BYTES
from converters.ir import BondGraph, Loc

EXIT_OK = 0
EXIT_VERIFY_FAILED = 1
EXIT_BAD_INPUT = 2
#: A bug in bgconvert or a tool it needs that is missing (sysexits' EX_SOFTWARE).
EXIT_INTERNAL = 70


def read_input(path: str, forced: str | None = None, limit: int = MAX_BYTES) -> BondGraph:
    """Read ``path`` (``-`` for standard input) into the IR, refusing oversized files.

    Parameters
    ----------
    path : str
        A file name or ``-``.
    forced : str, optional
        The ``--from`` format.
    limit : int
        The size limit in bytes, checked before anything is parsed.

    Returns
    -------
    BondGraph
        The model, not yet validated.
    """
    from converters.formats import detect_reader

    name = "<stdin>" if path == "-" else path
    try:
        if path == "-":
            data = sys.stdin.buffer.read(limit + 1)
        else:
            size = os.stat(path).st_size
            if size > limit:
                raise BgError(f"file is {size // (1024 * 1024)} MB, larger than the limit of "
                              f"{limit // (1024 * 1024)} MB; refused", Loc(name))
            with open(path, "rb") as fh:
                data = fh.read(limit + 1)
    except OSError as exc:
        raise BgError(f"cannot read: {exc.strerror or exc}", Loc(name)) from None
    reader = detect_reader(name, data, forced)
    try:
        return reader(data, name)
    except RecursionError:
        raise BgError("the file is nested too deeply", Loc(name)) from None
    except UnicodeError as exc:
        raise BgError(f"the file is not valid text: {exc}", Loc(name)) from None


def load(path: str, forced: str | None = None) -> BondGraph:
    """Read and validate ``path``; raise :class:`BgError` with every problem found."""
    from converters.validate import validate

    graph = read_input(path, forced)
    problems = validate(graph)
    if problems:
        raise BgError(problems)
    return graph


def _report(problems: list[Problem], stream) -> None:
    for problem in problems:
        # One line per problem, whatever newlines a hostile file smuggled in.
        print(str(problem).replace("\n", " ").replace("\r", " "), file=stream)


# ---------------------------------------------------------------- commands


def convert_parser() -> argparse.ArgumentParser:
    """Return the parser of the main job, ``bgconvert IN --to FORMAT``."""
    parser = argparse.ArgumentParser(
        prog="bgconvert",
        description="Convert a bond-graph interchange file (XML or JSON) to another format.",
        epilog="sub-commands: " + ", ".join(f"bgconvert {name} ..." for name in COMMANDS)
        + "  (run 'bgconvert COMMAND --help')",
    )
    parser.add_argument("input", help="input file, or '-' for standard input")
    parser.add_argument("--to", required=True, metavar="FORMAT",
                        help="target format (see 'bgconvert formats')")
    parser.add_argument("-o", "--output", metavar="PATH",
                        help="output file (one-file targets) or directory (multi-file targets)")
    parser.add_argument("--from", dest="from_format", metavar="FORMAT",
                        help="force the input format instead of detecting it")
    parser.add_argument("--version", action="version", version=f"bgconvert {__version__}")
    return parser


def cmd_convert(argv: list[str]) -> int:
    """Run the main job: read, validate, convert, write atomically."""
    from converters.formats import WriteOptions, writer
    from converters.output import emit

    args = convert_parser().parse_args(argv)
    target = writer(args.to)
    graph = load(args.input, args.from_format)
    files = target(graph, WriteOptions(target=target.name, output=args.output))
    emit(files, args.output, target.multi_file, f"{graph.name}_{target.name}")
    return EXIT_OK


def cmd_validate(argv: list[str]) -> int:
    """Check any number of files; print one line per problem."""
    parser = argparse.ArgumentParser(prog="bgconvert validate",
                                     description="Check bond-graph files against FORMAT.md.")
    parser.add_argument("files", nargs="+", metavar="FILE")
    parser.add_argument("--from", dest="from_format", metavar="FORMAT")
    args = parser.parse_args(argv)
    status = EXIT_OK
    for path in args.files:
        try:
            load(path, args.from_format)
        except BgError as exc:
            _report(exc.problems, sys.stdout)
            status = EXIT_BAD_INPUT
        else:
            print(f"{path}: ok")
    return status


def cmd_formats(argv: list[str]) -> int:
    """List the readers and writers with their descriptions."""
    from converters.formats import READERS, WRITERS

    argparse.ArgumentParser(prog="bgconvert formats",
                            description="List the input and output formats.").parse_args(argv)
    print("input formats (--from):")
    for r in READERS.values():
        print(f"  {r.name:<20} {r.description} ({', '.join(r.suffixes)})")
    print("output formats (--to):")
    for w in WRITERS.values():
        kind = "directory" if w.multi_file else "file"
        print(f"  {w.name:<20} {w.description} [{kind}]")
    return EXIT_OK


#: Sub-commands: ``bgconvert NAME ARGS...`` calls ``COMMANDS[NAME](ARGS)``.
COMMANDS: dict[str, Callable[[list[str]], int]] = {
    "validate": cmd_validate,
    "formats": cmd_formats,
    "analyze": lambda argv: _lazy("converters.cli_analysis:cmd_analyze", argv),
    "tf": lambda argv: _lazy("converters.cli_analysis:cmd_tf", argv),
    "verify": lambda argv: _lazy("converters.cli_verify:cmd_verify", argv),
    "check": lambda argv: _lazy("converters.check:cmd_check", argv),
    "hook-validate": lambda argv: _lazy("converters.check:cmd_hook_validate", argv),
    "hook-verify": lambda argv: _lazy("converters.check:cmd_hook_verify", argv),
}


def _lazy(path: str, argv: list[str]) -> int:
    """Import a sub-command only when it runs, so ``bgconvert validate`` stays fast."""
    import importlib

    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)(argv)


def main(argv: list[str] | None = None) -> int:
    """Run ``bgconvert`` and return its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv and argv[0] in COMMANDS:
            return COMMANDS[argv[0]](argv[1:])
        return cmd_convert(argv)
    except BgError as exc:
        _report(exc.problems, sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except ToolMissing as exc:
        print(f"bgconvert: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except Exception as exc:  # a bug in bgconvert, not in the input: say so, briefly
        if os.environ.get("BGCONVERT_DEBUG"):
            raise
        print(f"bgconvert: internal error: {type(exc).__name__}: {exc}\n"
              "this is a bug in bgconvert, not in your file; rerun with BGCONVERT_DEBUG=1 "
              "for the traceback and report it", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
