"""The perception benchmark runs end to end and writes the figures it promises."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hammr.benchmarks.perception import LIGHTS, main, relight


def test_bench_writes_its_figures(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "bench.json"
    assert main(["--scenes", "5", "--seed", "3", "--json", str(out), "--time-dino"]) == 0
    res = json.loads(out.read_text())
    for key in (
        "detection_rate",
        "precision",
        "false_per_frame",
        "false_per_object_asked",
        "median_error_mm",
        "p95_error_mm",
        "median_yaw_error_deg",
        "median_latency_ms",
        "dino_median_latency_ms",
    ):
        assert isinstance(res[key], float), key
    assert res["scenes"] == 5 and res["frames"] == 15
    # one scene of each task; every task asks for at least one object, and one absent colour
    assert all(res["per_task"][t]["objects"] >= 1 for t in res["per_task"])
    assert res["objects"] == sum(t["objects"] for t in res["per_task"].values())
    assert res["absent_colour_asks"] == 5
    assert 0.0 <= res["detection_rate"] <= 1.0 and 0.0 <= res["precision"] <= 1.0
    assert res["detected"] >= res["objects"] - len(res["missing"])
    assert res["false_detections"] == len(res["false"])
    # times in CPU seconds beside wall seconds, first calls on a frame apart, and how measured
    for key in ("median_latency_cpu_ms", "median_first_latency_ms", "median_first_latency_cpu_ms"):
        assert isinstance(res[key], float) and res[key] >= 0.0, key
    assert res["median_scene_cpu_ms"] > 0.0
    timing = res["timing"]
    assert timing["cpus_allowed"] and set(timing["thread_env"]) >= {"OMP_NUM_THREADS"}
    assert isinstance(timing["one_core"], bool) and timing["load_average_1min"] >= 0.0
    out = capsys.readouterr().out
    assert "precision" in out and "ms CPU" in out and "load average" in out


def test_relight_changes_colour_only(observe) -> None:  # type: ignore[no-untyped-def]
    (obs,) = observe("pick_and_lift", 1, 0, ("front",))
    for light in LIGHTS:
        other = relight(obs, light)
        assert other.rgb.shape == obs.rgb.shape and other.rgb.dtype == np.uint8
        assert other.depth is obs.depth and other.points is obs.points
    warm = relight(obs, "warm").rgb.astype(float)
    assert warm[..., 2].mean() < 0.7 * obs.rgb[..., 2].astype(float).mean()


def test_each_miss_and_false_detection_gets_a_cause() -> None:
    from types import SimpleNamespace

    from synthetic import FLOOR, FRONT, TABLE, Box, Scene, render

    from hammr.benchmarks.perception import _causes
    from hammr.colors import COLORS

    scene = Scene([TABLE, FLOOR, Box((0.45, 0.0, 0.025), (0.05, 0.05, 0.05), COLORS["blue"])])
    obs = [render(scene, FRONT)]
    cube = SimpleNamespace(
        body="cube", kind="cube", color="blue", position=np.array([0.45, 0.0, 0.025])
    )
    nowhere = SimpleNamespace(
        body="gone", kind="cube", color="red", position=np.array([0.3, 0.3, 0.025])
    )
    gt = SimpleNamespace(objects={"cube": cube})
    missed = _causes("red?", "red cube", [cube, nowhere], [], obs, (), gt)
    assert [c["cause"] for c in missed] == ["colour", "segmentation"]  # a blue block, nothing
    assert _causes("sphere?", "blue sphere", [cube], [], obs, (), gt)[0]["cause"] == "shape"
    dets = [SimpleNamespace(position=np.array([0.45, 0.0, 0.025])), nowhere]
    false = _causes("x", "blue cube", [], dets, obs, (), gt)
    assert [c["cause"] for c in false] == ["mistaken", "phantom"]
    assert "cube (blue cube)" in false[0]["detail"]
