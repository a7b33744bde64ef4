"""Evaluation: episodes through the whole pipeline, scored afterwards, summarised and saved."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from hammr.errors import InvalidInputError
from hammr.evaluation import evaluate, format_table, main, summarize


def test_reach_episodes_are_scored_and_summarised() -> None:
    records = evaluate(["ReachTarget"], episodes=2, seed=0)
    assert [(r.task, r.episode, r.variation) for r in records] == [
        ("reach_target", 0, 0),
        ("reach_target", 1, 1),
    ]
    assert all(r.success and r.error is None and r.sim_time > 0 for r in records)
    summary = summarize(records)
    assert summary["reach_target"]["successes"] == 2 == summary["overall"]["episodes"]
    assert "reach_target" in format_table(summary)


def test_fixed_variation_and_files(tmp_path: Path, capsys) -> None:
    out_json, out_csv = tmp_path / "eval.json", tmp_path / "eval.csv"
    argv = ["--episodes", "1", "--tasks", "push_button", "--variation", "3", "--quiet"]
    assert main([*argv, "--json", str(out_json), "--csv", str(out_csv)]) == 0
    data = json.loads(out_json.read_text())
    assert data["summary"]["push_button"]["episodes"] == 1
    assert data["episodes"][0]["variation"] == 3
    rows = list(csv.DictReader(out_csv.open()))
    assert rows[0]["task"] == "push_button"
    assert "push_button" in capsys.readouterr().out


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(InvalidInputError):
        evaluate(["reach_target"], episodes=0)
    with pytest.raises(InvalidInputError):
        evaluate(["fly_to_the_moon"], episodes=1)
