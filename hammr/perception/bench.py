"""Accuracy and speed of 3D grounding on the simulated tasks' scenes.

Run::

    python -m hammr.perception.bench --scenes 200 --seed 0 [--detector color|dino]
        [--cameras front,overhead,wrist] [--json PATH] [--time-dino] [--dino-model PATH]
        [--depth-noise SIGMA]

Scenes cycle through the five tasks, each with a variation drawn from the seed. For every scene
the phrases a pipeline would ask are formed from the task and its parameters (the instruction's
colour, never ground truth): ``"<colour> sphere"``, ``"<colour> button"``, ``"<colour> cube"``
and ``"lift target"``, ``"rubbish"`` and ``"bin"``, every ``"<colour> cube"`` and the
``"target plane"`` for stacking. Only after detecting are the results compared with the
simulator's evaluation interface (``MujocoBackend.ground_truth()``). An object counts as
detected when the returned position lies within ``--match-mm`` of the true one. Objects the
layout put inside the robot's base cylinder (within 75 mm of the base axis) are out of every
camera's sight; they are counted apart and reported, not scored.

Latency is the detector's time per camera frame (``detect`` only; rendering excluded); run with
one core (``taskset -c 0`` and ``OMP_NUM_THREADS=1``) to reproduce the one-core figure.
``--time-dino`` also times the GroundingDINO path on the same frames, with a tiny random-weight
model built offline unless ``--dino-model`` names a real one (its accuracy is then meaningless
and not reported). The "cluttered" section repeats the measures on StackBlocks scenes, asking for
all eight blocks (targets and distractors by colour).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hammr.backend import Observation
from hammr.errors import PerceptionError
from hammr.perception.detector import Detection2D, Detector

__all__ = ["main", "run_bench"]

TASK_ORDER = ("reach_target", "push_button", "pick_and_lift", "put_rubbish_in_bin", "stack_blocks")


class _TimedDetector:
    """Wraps a detector and records the seconds of every ``detect`` call."""

    def __init__(self, inner: Detector) -> None:
        self.inner = inner
        self.times: list[float] = []

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        t0 = time.perf_counter()
        out = self.inner.detect(observation, prompt)
        self.times.append(time.perf_counter() - t0)
        return out


_BASE_RADIUS = 0.075  # m: the robot base cylinder; a block centred inside it is never in view


@dataclass
class _Tally:
    hidden: int = 0
    asked: int = 0
    found: int = 0
    errors_m: list[float] = field(default_factory=list)
    yaw_errors_rad: list[float] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    worst: list[tuple[float, str]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        e = np.asarray(self.errors_m) * 1000.0
        y = np.degrees(np.asarray(self.yaw_errors_rad))
        total = self.asked + self.hidden
        return {
            "objects": self.asked,
            "detected": self.found,
            "detection_rate": self.found / self.asked if self.asked else math.nan,
            "inside_robot_base": self.hidden,
            "detection_rate_including_inside_robot_base": self.found / total if total else math.nan,
            "median_error_mm": float(np.median(e)) if e.size else math.nan,
            "p95_error_mm": float(np.percentile(e, 95)) if e.size else math.nan,
            "max_error_mm": float(e.max()) if e.size else math.nan,
            "median_yaw_error_deg": float(np.median(y)) if y.size else math.nan,
            "p95_yaw_error_deg": float(np.percentile(y, 95)) if y.size else math.nan,
            "worst_mm": [[round(d * 1000.0, 2), what] for d, what in self.worst],
        }


def _yaw_error(estimate: float, truth: float, period: float) -> float:
    d = (estimate - truth + period / 2) % period - period / 2
    return abs(float(d))


def _asks(task: str, params: dict[str, object]) -> list[tuple[str, str]]:
    """``(phrase, role prefix)`` pairs a pipeline would ask for in ``task``."""
    color = str(params.get("color", ""))
    if task == "reach_target":
        return [(f"{color} sphere", "target")]
    if task == "push_button":
        return [(f"{color} button", "button")]
    if task == "pick_and_lift":
        return [(f"{color} cube", "target"), ("lift target", "zone")]
    if task == "put_rubbish_in_bin":
        return [("rubbish", "rubbish"), ("bin", "bin")]
    if task == "stack_blocks":
        return [(f"{color} cube", "target"), ("target plane", "plane")]
    raise ValueError(f"unknown task {task!r}")


def _score(
    tally: _Tally,
    found: list[Any],
    truths: list[Any],
    match_m: float,
    label: str,
) -> None:
    """Match detections to true objects (nearest first) and record errors.

    Objects laid out with their centre inside the robot's base cylinder cannot be seen by any
    camera; they are counted apart (``inside_robot_base``), not as misses.
    """
    free = list(found)
    for gt in truths:
        if float(np.hypot(gt.position[0], gt.position[1])) < _BASE_RADIUS:
            tally.hidden += 1
            continue
        tally.asked += 1
        if not free:
            tally.missing.append(label)
            continue
        dists = [float(np.linalg.norm(o.position - gt.position)) for o in free]
        k = int(np.argmin(dists))
        if dists[k] > match_m:
            tally.missing.append(f"{label} (nearest {dists[k] * 1000:.0f} mm)")
            continue
        obj = free.pop(k)
        tally.found += 1
        tally.errors_m.append(dists[k])
        tally.worst = sorted([*tally.worst, (dists[k], f"{label} {gt.body}")], reverse=True)[:5]
        if gt.kind == "cube" and obj.yaw is not None:
            tally.yaw_errors_rad.append(_yaw_error(obj.yaw, gt.yaw, math.pi / 2))


def _noisy(obs: Observation, sigma: float, rng: np.random.Generator) -> Observation:
    """``obs`` with relative Gaussian depth noise, its points recomputed (no-hit stays 0)."""
    from hammr.perception.geometry import points_base_from_depth

    depth = obs.depth.astype(np.float64)
    hit = depth > 0.0
    noisy = np.where(hit, depth * (1.0 + sigma * rng.standard_normal(depth.shape)), 0.0)
    points = points_base_from_depth(noisy, obs.intrinsics, obs.T_base_camera)
    return Observation(
        camera=obs.camera,
        rgb=obs.rgb,
        depth=noisy.astype(np.float32),
        points=points.astype(np.float32),
        intrinsics=obs.intrinsics,
        T_base_camera=obs.T_base_camera,
    )


def _make_detector(kind: str, dino_model: str | None, tmp: Path) -> Detector:
    if kind == "color":
        from hammr.perception.color_detector import ColorDetector

        return ColorDetector()
    from hammr.perception.grounding_dino import GroundingDinoDetector, build_tiny_grounding_dino

    model = dino_model or str(build_tiny_grounding_dino(tmp / "tiny-grounding-dino"))
    det = GroundingDinoDetector(model, threshold=0.05, text_threshold=0.05)
    det.load()
    return det


def run_bench(
    scenes: int,
    seed: int,
    *,
    detector: str = "color",
    cameras: Sequence[str] = ("front", "overhead", "wrist"),
    match_mm: float = 25.0,
    time_dino: bool = False,
    dino_model: str | None = None,
    depth_noise: float = 0.0,
    progress: bool = False,
) -> dict[str, Any]:
    """Run the benchmark; returns the figures written to ``--json``.

    ``depth_noise`` adds Gaussian noise to every depth pixel with a standard deviation of
    ``depth_noise * depth`` (relative, like a stereo or time-of-flight sensor: 0.001 is 1 mm
    at 1 m) and recomputes the point cloud from it; 0 keeps the simulator's exact depth.
    """
    import cv2

    from hammr.perception.ground import detect_objects_3d
    from hammr.sim import MujocoBackend
    from hammr.sim.tasks import TASKS

    cv2.setNumThreads(1)
    rng = np.random.default_rng(seed)
    noise_rng = np.random.default_rng(seed + 1)
    backend = MujocoBackend()
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        timed = _TimedDetector(_make_detector(detector, dino_model, tmp))
        dino: _TimedDetector | None = None
        if time_dino and detector != "dino":
            dino = _TimedDetector(_make_detector("dino", dino_model, tmp))
            try:
                import torch

                torch.set_num_threads(1)
            except ImportError:  # pragma: no cover
                pass
        overall, cluttered = _Tally(), _Tally()
        per_task: dict[str, _Tally] = {t: _Tally() for t in TASK_ORDER}
        frames = 0
        for i in range(scenes):
            task = TASK_ORDER[i % len(TASK_ORDER)]
            variation = int(rng.integers(TASKS[task].num_variations))
            info = backend.load_task(task, seed=seed * 100_003 + i, variation=variation)
            obs = [backend.get_camera_observation(c) for c in cameras]
            if depth_noise > 0.0:
                obs = [_noisy(o, depth_noise, noise_rng) for o in obs]
            frames += len(obs)
            gt = backend.ground_truth()  # read only to score what was detected below
            for phrase, prefix in _asks(task, dict(info.parameters)):
                try:
                    found = detect_objects_3d(obs, phrase, detector=timed)
                except PerceptionError:
                    found = []
                truths = [o for r, o in gt.objects.items() if r.startswith(prefix)]
                if prefix in ("target",) and task != "stack_blocks":
                    found = found[:1]
                label = f"scene {i} {task} v{variation}: {phrase!r}"
                _score(overall, found, truths, match_mm / 1000.0, label)
                _score(per_task[task], found, truths, match_mm / 1000.0, label)
            if task == "stack_blocks":
                colours = sorted({str(o.color) for o in gt.objects.values() if o.kind == "cube"})
                for colour in colours:
                    phrase = f"{colour} cube"
                    try:
                        found = detect_objects_3d(obs, phrase, detector=timed)
                    except PerceptionError:
                        found = []
                    truths = [o for o in gt.objects.values() if o.color == colour]
                    _score(cluttered, found, truths, match_mm / 1000.0, f"scene {i} {phrase!r}")
            if dino is not None:
                prompt = " . ".join(p for p, _ in _asks(task, dict(info.parameters)))
                for o in obs:
                    dino.detect(o, prompt)
            if progress:
                print(f"scene {i + 1}/{scenes} {task} v{variation}", file=sys.stderr)
    backend.close()
    result = overall.summary()
    # detect_objects_3d calls the detector once per frame and phrase: per-frame latency
    result["median_latency_ms"] = float(np.median(timed.times) * 1000.0)
    result["p95_latency_ms"] = float(np.percentile(timed.times, 95) * 1000.0)
    result.update(
        {
            "detector": detector,
            "scenes": scenes,
            "seed": seed,
            "cameras": list(cameras),
            "frames": frames,
            "match_mm": match_mm,
            "depth_noise": depth_noise,
            "per_task": {t: per_task[t].summary() for t in TASK_ORDER},
            "cluttered_stack_blocks": cluttered.summary(),
            "missing": overall.missing + cluttered.missing,
        }
    )
    if dino is not None:
        result["dino_median_latency_ms"] = float(np.median(dino.times) * 1000.0)
        result["dino_model"] = dino_model or "tiny random-weight GroundingDINO (timing only)"
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; prints a table and optionally writes JSON."""
    ap = argparse.ArgumentParser(prog="python -m hammr.perception.bench", description=__doc__)
    ap.add_argument("--scenes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--detector", choices=("color", "dino"), default="color")
    ap.add_argument("--cameras", default="front,overhead,wrist")
    ap.add_argument("--match-mm", type=float, default=25.0)
    ap.add_argument("--time-dino", action="store_true")
    ap.add_argument("--dino-model", default=None)
    ap.add_argument("--depth-noise", type=float, default=0.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--progress", action="store_true")
    args = ap.parse_args(argv)
    if args.scenes < 1:
        ap.error("--scenes must be at least 1")
    if not 0.0 <= args.depth_noise < 0.1:
        ap.error("--depth-noise must be a relative standard deviation in [0, 0.1)")
    res = run_bench(
        args.scenes,
        args.seed,
        detector=args.detector,
        cameras=tuple(c for c in args.cameras.split(",") if c),
        match_mm=args.match_mm,
        time_dino=args.time_dino,
        dino_model=args.dino_model,
        depth_noise=args.depth_noise,
        progress=args.progress,
    )
    keys = (
        "objects",
        "detection_rate",
        "median_error_mm",
        "p95_error_mm",
        "max_error_mm",
        "median_yaw_error_deg",
    )
    print(f"{'':22s}" + "".join(f"{k:>22s}" for k in keys))
    rows = [("all", res), *res["per_task"].items(), ("cluttered", res["cluttered_stack_blocks"])]
    for name, row in rows:
        print(f"{name:22s}" + "".join(f"{row[k]:22.3f}" for k in keys))
    print(f"median latency per frame: {res['median_latency_ms']:.1f} ms ({res['detector']})")
    if "dino_median_latency_ms" in res:
        print(f"GroundingDINO latency per frame: {res['dino_median_latency_ms']:.1f} ms")
    for m in res["missing"][:20]:
        print("missed:", m)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
