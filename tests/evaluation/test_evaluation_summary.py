"""Tables in the form of the reference paper's Table 1, and the chart."""

from __future__ import annotations

from pathlib import Path

from hammr.evaluation import EpisodeRecord, format_table, layouts_kept, summarize
from hammr.evaluation.plot import plot_summary
from hammr.evaluation.reference import REFERENCE


def _record(task: str, episode: int, success: bool, cause: str | None, **kw) -> EpisodeRecord:
    values = dict(
        task=task,
        episode=episode,
        variation=0,
        seed=episode,
        command="c",
        success=success,
        error=None if success else "it failed",
        wall_time=1.0 + episode,
        planning_time=0.001,
        perception_time=0.2,
        sim_time=5.0,
        risk="MEDIUM",
        cause=cause,
    )
    values.update(kw)
    return EpisodeRecord(**values)  # type: ignore[arg-type]


RECORDS = [
    _record("pick_and_lift", 0, True, None),
    _record("pick_and_lift", 1, False, "close_gripper failed"),
    _record("pick_and_lift", 2, False, "close_gripper failed"),
    _record("pick_and_lift", 3, False, "perception"),
]


def test_the_table_shows_complexity_successes_cause_and_the_reference() -> None:
    summary = summarize(RECORDS)
    row = summary["pick_and_lift"]
    assert row["successes"] == 1 and row["episodes"] == 4
    assert row["complexity"] == "MEDIUM"
    assert row["main_failure_cause"] == "close_gripper failed (2)"
    assert row["median_wall_s"] == 2.5
    table = format_table(summary)
    line = next(x for x in table.splitlines() if x.startswith("pick_and_lift"))
    ref = REFERENCE["pick_and_lift"]
    assert "1/4" in line and f"{ref.successes}/{ref.trials}" in line
    assert "close_gripper failed (2)" in line and str(ref.cause) in line
    assert "medians" in table


def test_layouts_kept_only_where_the_simulator_reports_draws() -> None:
    assert layouts_kept(RECORDS) is None
    drawn = [_record("reach_target", i, True, None, layout_draws=d) for i, d in enumerate((1, 3))]
    assert layouts_kept(drawn) == {"kept": 2, "drawn": 4, "fraction": 0.5}


def test_the_plot_is_a_png(tmp_path: Path) -> None:
    out = tmp_path / "eval.png"
    plot_summary(summarize(RECORDS), out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_plan_refused_before_the_arm_moved_is_named_so() -> None:
    from hammr.agents import SceneEstimate
    from hammr.evaluation.episode import failure_cause
    from hammr.pipeline import EpisodeResult
    from hammr.planner import Planner

    plan = Planner().plan("push the maroon button")
    refused = EpisodeResult(
        command="push the maroon button",
        plan=plan,
        approved=None,
        task=None,
        scene=SceneEstimate({}),
        execution=None,
        executed=False,
        solved=None,
        error="Step 2: no way in to the 'maroon button' that the arm reaches.",
    )
    assert failure_cause(refused) == "refused before motion"
    unseen = EpisodeResult(
        command="push the maroon button",
        plan=plan,
        approved=None,
        task=None,
        scene=None,
        execution=None,
        executed=False,
        solved=None,
        error="Could not find the 'maroon button'.",
    )
    assert failure_cause(unseen) == "perception"
