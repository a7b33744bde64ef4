"""The absent-depth benchmark script: its report's form and the held-out seeds refused."""

from __future__ import annotations

import json
from pathlib import Path

from hammr.benchmarks.absent_depth import main


def test_report_on_one_seed(tmp_path: Path) -> None:
    out = tmp_path / "report.json"
    assert main(["--seeds", "1", "--first", "2", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    for task in ("pick_and_lift", "reach_target"):
        r = report[task]
        assert r["episodes"] == 1 and r["found_in_depth"] == 0
        assert r["located"] + len(r["missed_seeds"]) == 1
    assert report["settings"]["seeds"] == "2-2"


def test_held_out_seeds_are_refused() -> None:
    assert main(["--seeds", "2", "--first", "9199"]) == 2
