"""The evaluation runner: episodes planned from the seed, run anywhere, results the same."""

from __future__ import annotations

from pathlib import Path

import pytest

from hammr.errors import InvalidInputError
from hammr.evaluation import (
    EvaluationInterrupted,
    evaluate,
    format_table,
    plan_episodes,
    summarize,
)
from hammr.evaluation.journal import read_journal


def test_reach_episodes_are_scored_and_summarised() -> None:
    records = evaluate(["ReachTarget"], episodes=2, seed=0)
    assert [(r.task, r.episode, r.variation) for r in records] == [
        ("reach_target", 0, 0),
        ("reach_target", 1, 1),
    ]
    assert all(r.success and r.error is None and r.sim_time > 0 for r in records)
    assert {r.risk for r in records} == {"LOW"}
    summary = summarize(records)
    assert summary["reach_target"]["successes"] == 2 == summary["overall"]["episodes"]
    assert summary["reach_target"]["complexity"] == "LOW"
    assert "reach_target" in format_table(summary)


def test_episodes_are_planned_from_the_seed() -> None:
    specs = plan_episodes(["push_button", "reach_target"], episodes=3, seed=2)
    assert [(s.task, s.episode) for s in specs][:3] == [("push_button", i) for i in range(3)]
    assert [s.seed for s in specs[:3]] == [2 * 100_003 + i for i in range(3)]
    assert plan_episodes(["push_button"], episodes=3, seed=2) == specs[:3]


def test_two_workers_give_the_same_records_as_one() -> None:
    one = evaluate(["reach_target"], episodes=2, seed=3, workers=1)
    two = evaluate(["reach_target"], episodes=2, seed=3, workers=2)
    assert [r.outcome() for r in two] == [r.outcome() for r in one]


def test_interruption_keeps_what_finished_and_resume_runs_the_rest(tmp_path: Path) -> None:
    journal = tmp_path / "eval.jsonl"
    seen = []

    def interrupt_after_first(record: object) -> None:
        seen.append(record)
        raise KeyboardInterrupt

    with pytest.raises(EvaluationInterrupted) as stop:
        evaluate(["reach_target"], episodes=2, jsonl=journal, on_record=interrupt_after_first)
    assert [r.episode for r in stop.value.records] == [0] and stop.value.total == 2
    config = {
        "tasks": ["reach_target"],
        "episodes": 2,
        "seed": 0,
        "variation": None,
        "depth_noise": 0.0,
        "detector": None,
        "randomize": False,
    }
    kept = read_journal(journal, config)
    assert [r.episode for r in kept] == [0]

    ran = []
    records = evaluate(
        ["reach_target"], episodes=2, jsonl=journal, resume=True, on_record=ran.append
    )
    assert [r.episode for r in ran] == [1]  # the finished episode was not run again
    assert [r.episode for r in records] == [0, 1]
    assert records[0].wall_time == kept[0].wall_time
    assert [r.episode for r in read_journal(journal, config)] == [0, 1]


def test_resume_refuses_a_journal_of_another_evaluation(tmp_path: Path) -> None:
    journal = tmp_path / "eval.jsonl"
    evaluate(["reach_target"], episodes=1, jsonl=journal)
    with pytest.raises(InvalidInputError, match="different evaluation"):
        evaluate(["reach_target"], episodes=1, seed=5, jsonl=journal, resume=True)


def test_a_line_cut_short_is_run_again(tmp_path: Path) -> None:
    journal = tmp_path / "eval.jsonl"
    evaluate(["reach_target"], episodes=1, jsonl=journal)
    text = journal.read_text()
    journal.write_text(text[: len(text) - 20])  # the episode's line cut short
    ran = []
    evaluate(["reach_target"], episodes=1, jsonl=journal, resume=True, on_record=ran.append)
    assert [r.episode for r in ran] == [0]


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(InvalidInputError):
        evaluate(["reach_target"], episodes=0)
    with pytest.raises(InvalidInputError):
        evaluate(["fly_to_the_moon"], episodes=1)
    with pytest.raises(InvalidInputError):
        evaluate(["reach_target"], episodes=1, workers=0)
    with pytest.raises(InvalidInputError, match="jsonl"):
        evaluate(["reach_target"], episodes=1, resume=True)


def test_videos_of_each_episode(tmp_path: Path) -> None:
    import imageio_ffmpeg

    (record,) = evaluate(["reach_target"], episodes=1, video_dir=tmp_path, fps=5)
    assert record.video == str(tmp_path / "reach_target-000.mp4")
    reader = imageio_ffmpeg.read_frames(record.video)
    assert next(reader)["codec"].startswith("h264")
    assert sum(1 for _ in reader) >= record.sim_time * 5 - 2


@pytest.mark.parametrize("randomize", [False, True])
def test_depth_noise_is_a_fraction_of_the_range_in_every_camera(randomize: bool) -> None:
    import numpy as np

    from hammr.evaluation.episode import EpisodeOptions, _backend

    backend = _backend(EpisodeOptions(depth_noise=0.003, randomize=randomize))
    assert backend.depth_noise == 0.003 and backend.randomize is randomize
    backend.load_task("pick_and_lift", seed=5)
    own = backend.ground_truth().look.depth_noise  # a randomised world's own noise, else 0
    assert (own > 0.0) is randomize
    episode = backend._episode
    assert episode is not None and episode.rig is not None
    for camera in ("front", "wrist"):
        seen = backend.get_camera_observation(camera)
        exact = episode.rig.depth(camera, episode.data)  # the renderer's depth, no noise
        valid = (exact > 0) & (seen.depth > 0)
        relative = seen.depth[valid] / exact[valid] - 1.0
        assert float(np.std(relative)) == pytest.approx(float(np.hypot(0.003, own)), rel=0.1)
        assert abs(float(np.mean(relative))) < 2e-4  # unbiased


def test_depth_noise_reaches_the_episodes_and_the_journal(tmp_path: Path) -> None:
    journal = tmp_path / "eval.jsonl"
    records = evaluate(["reach_target"], episodes=1, seed=0, depth_noise=0.003, jsonl=journal)
    assert len(records) == 1
    import json

    config = json.loads(journal.read_text().splitlines()[0])["config"]
    assert config["depth_noise"] == 0.003
    for bad in (-0.001, 0.5, float("nan"), "0.003", True):
        with pytest.raises(InvalidInputError, match="depth_noise"):
            evaluate(["reach_target"], episodes=1, depth_noise=bad)  # type: ignore[arg-type]


def test_ctrl_c_during_motion_stops_the_evaluation_not_only_the_episode(
    tmp_path: Path, monkeypatch
) -> None:
    from hammr.sim import MujocoBackend

    def interrupted(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt  # Ctrl-C while the arm moves: run() stops it and says so

    monkeypatch.setattr(MujocoBackend, "move_to_position", interrupted)
    journal = tmp_path / "eval.jsonl"
    with pytest.raises(EvaluationInterrupted) as stop:
        evaluate(["reach_target"], episodes=2, jsonl=journal)
    assert stop.value.records == [] and stop.value.total == 2
    assert len(journal.read_text().splitlines()) == 1  # the config only: nothing finished
