"""The evaluation's chart as a figure for a paper: legends that cover no bar, every bar inside
the axis limits, plain tick labels and units on the axes."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hammr.evaluation.plot import plot_summary
from hammr.evaluation.reference import REFERENCE_EXECUTION_S

PLAIN_NUMBER = re.compile(r"^\d+(\.\d+)?$")


def _row(successes: int, episodes: int, wall_s: float, robot_s: float) -> dict[str, Any]:
    return {
        "episodes": episodes,
        "successes": successes,
        "success_rate": successes / episodes,
        "median_wall_s": wall_s,
        "median_sim_s": robot_s,
    }


# Times as a real run gives them: one task's wall time of 1.43 s (it fell below the old log axis),
# the reference band at 16-70 s, rates from 80 to 100 %.
SUMMARY = {
    "reach_target": _row(15, 15, 1.43, 3.1),
    "push_button": _row(15, 15, 2.2, 4.0),
    "pick_and_lift": _row(14, 15, 3.5, 6.2),
    "put_rubbish_in_bin": _row(13, 15, 4.8, 8.9),
    "stack_blocks": _row(12, 15, 9.7, 16.4),
    "overall": _row(69, 75, 3.5, 6.2),
}


def _figure(summary: dict[str, dict[str, Any]], tmp_path: Path, monkeypatch) -> Figure:
    """The figure ``plot_summary`` writes, caught as it is saved, and drawn."""
    saved: list[Figure] = []
    original = Figure.savefig

    def keep(self: Figure, *args: Any, **kwargs: Any) -> None:
        saved.append(self)
        original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    plot_summary(summary, tmp_path / "eval.png")
    assert len(saved) == 1
    FigureCanvasAgg(saved[0]).draw()
    return saved[0]


def _bars(ax: Any) -> list[Any]:
    return [patch for container in ax.containers for patch in container]


def test_no_legend_covers_a_bar_or_leaves_the_figure(tmp_path: Path, monkeypatch) -> None:
    fig = _figure(SUMMARY, tmp_path, monkeypatch)
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]  # Agg
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    legends = [legend for legend in legends if legend is not None]
    assert len(legends) == 2
    whole = fig.bbox
    for legend in legends:
        box = legend.get_window_extent(renderer)
        assert (
            whole.x0 <= box.x0 and box.x1 <= whole.x1 and whole.y0 <= box.y0 and box.y1 <= whole.y1
        )
        for ax in fig.axes:
            for bar in _bars(ax):
                assert not box.overlaps(bar.get_window_extent(renderer)), (
                    f"the legend {[t.get_text() for t in legend.get_texts()]} covers a bar"
                )


def test_every_bar_and_the_reference_band_lie_inside_the_axis_limits(
    tmp_path: Path, monkeypatch
) -> None:
    fig = _figure(SUMMARY, tmp_path, monkeypatch)
    rate_ax, time_ax = fig.axes
    for ax in (rate_ax, time_ax):
        low, high = ax.get_ylim()
        for bar in _bars(ax):
            top = bar.get_y() + bar.get_height()
            assert bar.get_y() >= low and top <= high
    low, high = time_ax.get_ylim()
    tops = sorted(bar.get_y() + bar.get_height() for bar in _bars(time_ax))
    expected = sorted(
        v
        for row in SUMMARY.values()
        if row is not SUMMARY["overall"]
        for v in (row["median_wall_s"], row["median_sim_s"])
    )
    assert tops == pytest.approx(expected)
    assert low < 1.43, "the shortest bar must rise above the bottom of the log axis"
    assert low < REFERENCE_EXECUTION_S[0] and REFERENCE_EXECUTION_S[1] <= high


def test_tick_labels_are_plain_numbers_and_the_axes_name_their_units(
    tmp_path: Path, monkeypatch
) -> None:
    fig = _figure(SUMMARY, tmp_path, monkeypatch)
    rate_ax, time_ax = fig.axes
    for ax in (rate_ax, time_ax):
        texts = [t.get_text() for t in ax.get_yticklabels() + ax.get_yticklabels(minor=True)]
        texts = [t for t in texts if t]
        assert texts and all(PLAIN_NUMBER.match(t) for t in texts), texts
    assert "(%)" in rate_ax.get_ylabel()
    assert "(s" in time_ax.get_ylabel()


def test_a_task_the_reference_did_not_run_gets_no_empty_reference_bar(
    tmp_path: Path, monkeypatch
) -> None:
    summary = {"push_to_target": _row(2, 3, 5.0, 7.5), "overall": _row(2, 3, 5.0, 7.5)}
    fig = _figure(summary, tmp_path, monkeypatch)
    rate_ax = fig.axes[0]
    assert [bar.get_height() for bar in _bars(rate_ax)] == pytest.approx([100 * 2 / 3])
