"""PNG figures of a verification: each output over the reference, and the errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from converters.verify.compare import resample


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)[:80] or "output"


def plot_report(directory: Path, model, ref, results, report) -> list[Path]:
    """Write one figure per output (trajectories, then errors); return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for out in model.outputs:
        fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        top.plot(ref.time, ref.outputs[out.name], "k-", lw=2.5, alpha=0.35, label="reference")
        for target, result in results.items():
            if result.time is None or out.name not in result.outputs:
                continue
            y = resample(result.time, result.outputs[out.name], ref.time)
            top.plot(ref.time, y, lw=1, label=target)
            bottom.semilogy(ref.time, np.abs(y - ref.outputs[out.name]) + 1e-300, lw=1,
                            label=target)
        top.set_ylabel(f"{out.name}" + (f" [{out.unit}]" if out.unit else ""))
        top.set_title(f"{model.name}: {out.name}")
        top.legend(fontsize=7)
        bottom.set_ylabel("|target - reference|")
        bottom.set_xlabel("time")
        fig.tight_layout()
        path = directory / f"{_safe(model.name)}_{_safe(out.name)}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
