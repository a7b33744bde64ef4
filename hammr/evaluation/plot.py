"""The evaluation's chart (matplotlib): success rate and time per task, the reference beside.

Left: success rate per task in percent, hammr's bars beside the reference paper's (a task the
paper did not run has no reference bar), each hammr bar labelled successes/episodes. Right:
median wall time per episode (hammr, the whole pipeline) and median robot time, in seconds on a
logarithmic axis whose limits hold every bar and the reference code's range of execution time per
trial (drawn as a band). Each bar is labelled with its value. Legends sit outside the panels, so
they cover nothing; tick labels are plain numbers.
"""

from __future__ import annotations

import math
import os
import textwrap
from typing import TYPE_CHECKING, Any

from hammr.errors import InvalidInputError
from hammr.evaluation.reference import REFERENCE, REFERENCE_EXECUTION_S

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["PLOT_FORMATS", "plot_summary", "summary_figure"]

PLOT_FORMATS = (".png", ".pdf", ".svg")
"""File types ``--plot`` writes."""

_WIDTH = 0.38
"""Width of one bar, in task slots (two bars per task)."""
_HAMMR, _SECOND, _REFERENCE = "#1f77b4", "#ff7f0e", "#8c8c8c"


def plot_summary(summary: dict[str, dict[str, Any]], path: str | os.PathLike[str]) -> None:
    """Draw ``summary`` (from :func:`hammr.evaluation.summarize`) to ``path``.

    Raises:
        InvalidInputError: matplotlib is missing.
        OSError: the file could not be written.
    """
    summary_figure(summary).savefig(os.fspath(path), dpi=150)


def summary_figure(summary: dict[str, dict[str, Any]]) -> Figure:
    """The chart of ``summary`` as a matplotlib Figure (not attached to pyplot, so nothing global
    changes and nothing needs closing).

    Raises:
        InvalidInputError: matplotlib is missing.
    """
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise InvalidInputError("--plot needs matplotlib: pip install 'hammr[plot]'.") from None
    tasks = [name for name in summary if name != "overall"]
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    rate_ax, time_ax = fig.subplots(1, 2)
    _success_panel(rate_ax, summary, tasks)
    _time_panel(time_ax, summary, tasks)
    return fig


def _success_panel(ax: Axes, summary: dict[str, dict[str, Any]], tasks: list[str]) -> None:
    x = range(len(tasks))
    ours = [100 * summary[t]["success_rate"] for t in tasks]
    ax.bar([i - _WIDTH / 2 for i in x], ours, _WIDTH, color=_HAMMR, label="hammr")
    ref = [(i, 100 * REFERENCE[t].rate) for i, t in enumerate(tasks) if t in REFERENCE]
    if ref:
        ax.bar(
            [i + _WIDTH / 2 for i, _ in ref],
            [rate for _, rate in ref],
            _WIDTH,
            color=_REFERENCE,
            label="reference (paper)",
        )
    for i, t in enumerate(tasks):
        s = summary[t]
        ax.annotate(
            f"{s['successes']}/{s['episodes']}",
            (i - _WIDTH / 2, ours[i]),
            xytext=(0, 2),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=7,
        )
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 110)
    ax.set_yticks(range(0, 101, 20))
    _task_axis(ax, tasks)
    _heading(ax, "Success per task")


def _time_panel(ax: Axes, summary: dict[str, dict[str, Any]], tasks: list[str]) -> None:
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    wall = [float(summary[t]["median_wall_s"]) for t in tasks]
    robot = [float(summary[t]["median_sim_s"]) for t in tasks]
    low_ref, high_ref = REFERENCE_EXECUTION_S
    shown = [v for v in (*wall, *robot) if v > 0] + [low_ref, high_ref]
    bottom = _nice_below(min(shown) / 2)
    top = _nice_above(max(shown) * 1.3)
    ax.set_yscale("log")
    ax.set_ylim(bottom, top)
    ax.axhspan(
        low_ref, high_ref, color=_REFERENCE, alpha=0.25, lw=0, label="reference, execution (range)"
    )
    series = (
        (-_WIDTH / 2, wall, _HAMMR, "hammr, wall"),
        (_WIDTH / 2, robot, _SECOND, "hammr, robot time"),
    )
    for offset, values, colour, label in series:
        # Bars start at the axis' bottom: on a log axis a bar from 0 has no finite base.
        ax.bar(
            [i + offset for i in range(len(tasks))],
            [max(v - bottom, 0.0) for v in values],
            _WIDTH,
            bottom=bottom,
            color=colour,
            label=label,
        )
        for i, v in enumerate(values):
            ax.annotate(
                _seconds(v),
                (i + offset, max(v, bottom)),
                xytext=(0, 2),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=7,
            )
    ax.yaxis.set_major_locator(FixedLocator(_ticks(bottom, top)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_ylabel("time per episode (s, log scale)")
    _task_axis(ax, tasks)
    _heading(ax, "Time per task (medians)")


def _task_axis(ax: Axes, tasks: list[str]) -> None:
    ax.set_xticks(range(len(tasks)))
    ax.set_xticklabels([textwrap.fill(t.replace("_", " "), 8) for t in tasks], fontsize=8)
    ax.set_xlim(-0.6, len(tasks) - 0.4)
    ax.spines[["top", "right"]].set_visible(False)


def _heading(ax: Axes, title: str) -> None:
    """The panel's title and its legend in one row beneath it, both above the axes (the
    constrained layout makes room), so the legend covers nothing."""
    ax.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, 1.02),
        borderaxespad=0.0,
        ncol=3,
        title=title,
        alignment="left",
        fontsize=8,
        title_fontsize=11,
        frameon=False,
    )


def _seconds(value: float) -> str:
    """Seconds to three significant figures, without an exponent below 1000 s."""
    return f"{value:.3g}" if value < 1000 else f"{value:.0f}"


_STEPS = (1.0, 2.0, 5.0)
"""Mantissas of the 1-2-5 sequence the time axis' limits and ticks use."""


def _nice_below(value: float) -> float:
    """The largest number of the 1-2-5 sequence at or below ``value`` (> 0)."""
    exponent = math.floor(math.log10(value))
    candidates = [m * 10.0**e for e in (exponent - 1, exponent) for m in _STEPS]
    return max(c for c in candidates if c <= value * (1 + 1e-9))


def _nice_above(value: float) -> float:
    """The smallest number of the 1-2-5 sequence at or above ``value`` (> 0)."""
    exponent = math.floor(math.log10(value))
    candidates = [m * 10.0**e for e in (exponent, exponent + 1) for m in _STEPS]
    return min(c for c in candidates if c >= value * (1 - 1e-9))


def _ticks(bottom: float, top: float) -> list[float]:
    """Ticks of the 1-2-5 sequence from ``bottom`` to ``top``; only the 1-steps where that
    would give more than nine."""
    ticks = []
    for e in range(math.floor(math.log10(bottom)), math.ceil(math.log10(top)) + 1):
        ticks += [m * 10.0**e for m in _STEPS]
    inside = [t for t in ticks if bottom * (1 - 1e-9) <= t <= top * (1 + 1e-9)]
    if len(inside) > 9:
        inside = [t for t in inside if math.isclose(t, 10.0 ** round(math.log10(t)))]
    return [float(f"{t:.6g}") for t in inside]
