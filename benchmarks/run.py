"""Benchmark the pipeline on chains of N mass-spring-damper cells.

Each size runs in a fresh process (``stages.py``) so that times and peak
memory are those of a whole run; a second measurement times the real
command line, ``bgconvert chainN.xml --to python``, end to end.

    python benchmarks/run.py                 # N = 10, 100, 1000, 2000, 10000
    python benchmarks/run.py 10 100 --no-cli
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from chain import chain_xml  # noqa: E402


def run_stages(n: int) -> dict:
    """Return the per-stage figures of one size, measured in a fresh process."""
    proc = subprocess.run([sys.executable, str(HERE / "stages.py"), str(n), "emit"],
                          capture_output=True, text=True, check=True, cwd=HERE.parent)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_cli(n: int) -> tuple[float, float]:
    """Return (seconds, peak MB) of ``bgconvert chainN.xml --to python -o out.py``."""
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"chain{n}.xml"
        src.write_text(chain_xml(n), encoding="utf-8")
        out = Path(tmp) / "out.py"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "converters.cli", str(src), "--to", "python",
                        "-o", str(out)], capture_output=True, text=True, cwd=HERE.parent,
                       check=True)
        seconds = time.perf_counter() - t0
        # The largest child so far: sizes run in ascending order, so it is this one.
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        return seconds, peak_kb / 1024


def main() -> None:
    """Print one row per size: per-stage seconds, peak memory, and the CLI's wall time."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sizes", nargs="*", type=int, default=[10, 100, 1000, 2000, 10000])
    parser.add_argument("--no-cli", action="store_true", help="skip the end-to-end CLI run")
    args = parser.parse_args()
    stages = ["parse", "validate", "flatten", "causality", "equations", "package",
              "state_space", "emit_python"]
    print("cells  states  bonds   " + "  ".join(f"{s:>11}" for s in stages)
          + "   peak MB   CLI s  CLI MB")
    previous = None
    for n in args.sizes:
        row = run_stages(n)
        cli = (float("nan"), float("nan")) if args.no_cli else run_cli(n)
        secs = row["seconds"]
        print(f"{n:>5}  {row['states']:>6}  {row['bonds']:>5}   "
              + "  ".join(f"{secs.get(s, float('nan')):>11.3f}" for s in stages)
              + f"   {max(row['max_rss_mb'].values()):>7.0f}  {cli[0]:>6.2f}  {cli[1]:>6.0f}")
        if previous is not None and not args.no_cli:
            growth = cli[0] / previous[1]
            print(f"       x{n / previous[0]:g} cells -> x{growth:.2f} CLI time")
        previous = (n, cli[0])


if __name__ == "__main__":
    main()
