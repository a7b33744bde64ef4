"""The accuracy benchmark runs end to end and writes the figures it promises."""

from __future__ import annotations

import json
from pathlib import Path

from hammr.perception.bench import main


def test_bench_writes_its_figures(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "bench.json"
    assert main(["--scenes", "5", "--seed", "3", "--json", str(out), "--time-dino"]) == 0
    res = json.loads(out.read_text())
    for key in (
        "detection_rate",
        "median_error_mm",
        "p95_error_mm",
        "median_yaw_error_deg",
        "median_latency_ms",
        "dino_median_latency_ms",
    ):
        assert isinstance(res[key], float), key
    assert res["scenes"] == 5 and res["frames"] == 15
    # one scene of each task; every task asks for at least one object
    assert all(res["per_task"][t]["objects"] >= 1 for t in res["per_task"])
    assert res["objects"] == sum(t["objects"] for t in res["per_task"].values())
    assert 0.0 <= res["detection_rate"] <= 1.0
    assert res["detected"] >= res["objects"] - len(res["missing"])
    assert "detection_rate" in capsys.readouterr().out
