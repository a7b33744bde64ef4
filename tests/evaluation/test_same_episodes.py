"""Two evaluation runs compared apart from timings: the check that a refactoring changed nothing."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from hammr.benchmarks.same_episodes import differences, main

RUN = {
    "summary": {"reach_target": {"episodes": 1, "successes": 1, "median_wall_s": 0.5}},
    "layouts_kept": {"kept": 1, "drawn": 1, "fraction": 1.0},
    "episodes": [
        {
            "task": "reach_target",
            "episode": 0,
            "seed": 7,
            "solved": True,
            "sim_time": 3.63,
            "wall_time": 1.2,
            "planning_time": 0.002,
            "perception_time": 0.3,
        }
    ],
}


def test_timings_alone_do_not_count() -> None:
    other = copy.deepcopy(RUN)
    other["episodes"][0].update(wall_time=9.0, planning_time=1.0, perception_time=2.0)
    other["summary"]["reach_target"]["median_wall_s"] = 9.0
    assert differences(RUN, other) == []


@pytest.mark.parametrize(("key", "value"), [("solved", False), ("sim_time", 3.64), ("seed", 8)])
def test_a_changed_record_is_named(key: str, value: object) -> None:
    other = copy.deepcopy(RUN)
    other["episodes"][0][key] = value
    (line,) = differences(RUN, other)
    assert line.startswith(f"reach_target episode 0: {key} ")


def test_a_missing_episode_and_a_summary_change_are_found() -> None:
    other = copy.deepcopy(RUN)
    other["episodes"] = []
    other["summary"]["reach_target"]["successes"] = 0
    assert differences(RUN, other) == [
        "1 episodes before, 0 after",
        "summary differs (timings left out)",
    ]


def test_the_command_exits_one_on_a_difference(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(RUN))
    b.write_text(json.dumps(RUN))
    assert main([str(a), str(b)]) == 0
    assert "1 records agree" in capsys.readouterr().out
    other = copy.deepcopy(RUN)
    other["episodes"][0]["solved"] = False
    b.write_text(json.dumps(other))
    assert main([str(a), str(b)]) == 1
    (tmp_path / "c.json").write_text("{}")
    assert main([str(a), str(tmp_path / "c.json")]) == 1
