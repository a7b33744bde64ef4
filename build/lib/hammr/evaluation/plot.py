"""The evaluation's chart (matplotlib): success rate and time per task, the reference beside.

Left: success rate per task, hammr's bars beside the reference paper's. Right: median wall time
per episode (hammr, the whole pipeline) and median robot time, with the reference code's range of
execution time per trial drawn as a band.
"""

from __future__ import annotations

import os
from typing import Any

from hammr.errors import InvalidInputError
from hammr.evaluation.reference import REFERENCE, REFERENCE_EXECUTION_S

__all__ = ["PLOT_FORMATS", "plot_summary"]

PLOT_FORMATS = (".png", ".pdf", ".svg")
"""File types ``--plot`` writes."""


def plot_summary(summary: dict[str, dict[str, Any]], path: str | os.PathLike[str]) -> None:
    """Draw ``summary`` (from :func:`hammr.evaluation.summarize`) to ``path``.

    Raises:
        InvalidInputError: matplotlib is missing.
        OSError: the file could not be written.
    """
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError:
        raise InvalidInputError("--plot needs matplotlib: pip install 'hammr[plot]'.") from None
    tasks = [name for name in summary if name != "overall"]
    x = list(range(len(tasks)))
    width = 0.38
    fig, (rate_ax, time_ax) = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    try:
        ours = [100 * summary[t]["success_rate"] for t in tasks]
        theirs = [100 * REFERENCE[t].rate if t in REFERENCE else 0.0 for t in tasks]
        rate_ax.bar([i - width / 2 for i in x], ours, width, label="hammr")
        rate_ax.bar([i + width / 2 for i in x], theirs, width, label="reference (paper)")
        for i, t in enumerate(tasks):
            s = summary[t]
            rate_ax.annotate(
                f"{s['successes']}/{s['episodes']}",
                (i - width / 2, ours[i]),
                ha="center",
                va="bottom",
                fontsize=8,
            )
        rate_ax.set_ylabel("success rate, %")
        rate_ax.set_ylim(0, 110)
        rate_ax.set_title("Success per task")
        _task_axis(rate_ax, x, tasks)
        rate_ax.legend(loc="lower left")

        wall = [summary[t]["median_wall_s"] for t in tasks]
        robot = [summary[t]["median_sim_s"] for t in tasks]
        time_ax.bar([i - width / 2 for i in x], wall, width, label="hammr wall (median)")
        time_ax.bar([i + width / 2 for i in x], robot, width, label="hammr robot time (median)")
        low, high = REFERENCE_EXECUTION_S
        time_ax.axhspan(low, high, color="grey", alpha=0.2, label="reference execution, range")
        time_ax.set_yscale("log")
        time_ax.set_ylabel("seconds per episode (log)")
        time_ax.set_title("Time per task (medians)")
        _task_axis(time_ax, x, tasks)
        time_ax.legend(loc="lower left", fontsize=8)
        fig.savefig(os.fspath(path), dpi=100)
    finally:
        plt.close(fig)


def _task_axis(ax: Any, x: list[int], tasks: list[str]) -> None:
    ax.set_xticks(x)
    ax.set_xticklabels([t.replace("_", "\n") for t in tasks], fontsize=8)
