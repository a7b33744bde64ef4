"""Summaries of an evaluation: per-task figures and the table in the form of the paper's Table 1.

Times in summaries are medians over a task's episodes; success figures are counts.
"""

from __future__ import annotations

import re
import statistics
from collections import Counter
from collections.abc import Sequence
from typing import Any

from hammr.evaluation.records import EpisodeRecord
from hammr.evaluation.reference import REFERENCE

__all__ = ["format_table", "layouts_kept", "main_cause", "summarize"]


def main_cause(records: Sequence[EpisodeRecord]) -> str | None:
    """The most common failure cause among ``records`` (``"cause (n)"``), or ``None``."""
    causes = Counter(_normalise(r.cause or r.error or "failed") for r in records if not r.success)
    if not causes:
        return None
    cause, count = max(causes.items(), key=lambda item: (item[1], item[0]))
    return f"{cause} ({count})"


def _normalise(cause: str) -> str:
    """Group causes that differ only in numbers."""
    return re.sub(r"-?\d+(\.\d+)?", "#", cause).strip()


def layouts_kept(records: Sequence[EpisodeRecord]) -> dict[str, float | int] | None:
    """Layouts kept against layouts drawn, where the simulator reported its draws.

    ``None`` when no record carries ``layout_draws`` (a simulator that does not report them).
    """
    draws = [r.layout_draws for r in records if r.layout_draws is not None]
    if not draws:
        return None
    drawn = sum(draws)
    return {"kept": len(draws), "drawn": drawn, "fraction": len(draws) / drawn if drawn else 0.0}


def summarize(records: Sequence[EpisodeRecord]) -> dict[str, dict[str, Any]]:
    """Per task and overall: episodes, successes, rate, median wall / robot seconds, median
    planning milliseconds, complexity (the plans' risk), the main failure cause and the share
    of layouts kept (see :func:`layouts_kept`)."""
    groups: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        groups.setdefault(r.task, []).append(r)
    groups["overall"] = list(records)
    summary: dict[str, dict[str, Any]] = {}
    for name, rs in groups.items():
        if not rs:
            continue
        risks = Counter(r.risk for r in rs if r.risk is not None)
        summary[name] = {
            "episodes": len(rs),
            "successes": sum(r.success for r in rs),
            "success_rate": sum(r.success for r in rs) / len(rs),
            "median_wall_s": statistics.median(r.wall_time for r in rs),
            "median_sim_s": statistics.median(r.sim_time for r in rs),
            "median_planning_ms": 1000 * statistics.median(r.planning_time for r in rs),
            "complexity": risks.most_common(1)[0][0] if name != "overall" and risks else None,
            "main_failure_cause": main_cause(rs),
            "layouts_kept": layouts_kept(rs),
        }
    return summary


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """The summary in the form of the reference paper's Table 1, with its figures beside."""
    head = (
        f"{'task':<19} {'complexity':<10} {'hammr':>12} {'reference':>12}  "
        f"{'main failure cause (hammr)':<34} {'reference cause':<22} "
        f"{'wall s':>7} {'robot s':>7} {'plan ms':>7}"
    )
    lines = [head, "-" * len(head)]
    ref_successes = sum(t.successes for t in REFERENCE.values())
    ref_trials = sum(t.trials for t in REFERENCE.values())
    for name, s in summary.items():
        ref = REFERENCE.get(name)
        if name == "overall":
            lines.append("-" * len(head))
            ref_text = f"{ref_successes}/{ref_trials} {100 * ref_successes / ref_trials:3.0f}%"
            ref_cause = ""
        else:
            ref_text = "" if ref is None else f"{ref.successes}/{ref.trials} {100 * ref.rate:3.0f}%"
            ref_cause = "" if ref is None else ref.cause or "-"
        ours = f"{s['successes']}/{s['episodes']} {100 * s['success_rate']:3.0f}%"
        lines.append(
            f"{name:<19} {s.get('complexity') or '':<10} {ours:>12} {ref_text:>12}  "
            f"{(s.get('main_failure_cause') or '-')[:34]:<34} {ref_cause:<22} "
            f"{s['median_wall_s']:>7.2f} {s['median_sim_s']:>7.1f} "
            f"{s['median_planning_ms']:>7.2f}"
        )
    lines.append(
        "Successes are counts; wall s, robot s and plan ms are medians over each task's "
        "episodes. Reference: the HAMMR paper's Table 1 (15 trials per task, GPT-5-mini)."
    )
    return "\n".join(lines)
