"""Position error of markers absent from depth, located from colour alone.

Run::

    python -m hammr.benchmarks.absent_depth --seeds 50 [--first 0] [--randomize]
        [--mode behind|invalid] [--cameras front,overhead,wrist] [--json PATH]

Another MuJoCo-based simulator leaves translucent geoms out of its depth image; hammr's own
renderer keeps them. For each seed this script loads ``pick_and_lift`` (the lift-target sphere)
and ``reach_target`` (the target sphere), renders every camera twice, with the marker and with
it hidden (alpha 0), and hands perception the colour of the first with the depth, points and
robot mask of the second (``--mode behind``: the depth shows what lies behind the marker) or
with the marker's depth zeroed (``--mode invalid``). Perception is asked, as the pipeline
would, for ``"lift target"`` and ``"<colour> sphere"`` with the task's nominal descriptions
(``TaskInfo.objects``); only afterwards is the answer compared with the simulator's evaluation
interface (``MujocoBackend.ground_truth()``). Reported per task and per ``source``
(``rgb-triangulated``, ``rgb-size``): how many were located, median / p95 / max error (mm),
and how many answers lay over 20 mm from the truth (wrong).

Development seeds only: never run this on held-out seeds (>= 9200).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hammr.backend import ObjectDescription, Observation
from hammr.errors import PerceptionError
from hammr.sim import MujocoBackend
from hammr.sim.hide import hidden_geom

__all__ = ["MARKERS", "Blanked", "blanked", "main"]

MARKERS: dict[str, tuple[str, str]] = {
    "pick_and_lift": ("zone", "lift_zone_geom"),
    "reach_target": ("target", "target_sphere_geom"),
}
"""Task -> (the marker's ground-truth role, its geom name)."""

_WRONG = 0.02  # m: an answer this far from the truth is a wrong object


@dataclass(frozen=True)
class Blanked:
    """Observations with a marker absent from depth, and what to score them against.

    Attributes:
        observations: one per camera.
        truth: the marker's centre, base frame, m (evaluation only).
        objects: the task's nominal descriptions (``TaskInfo.objects``).
        color: the variation's colour.
    """

    observations: list[Observation]
    truth: NDArray[np.float64]
    objects: tuple[ObjectDescription, ...]
    color: str


def blanked(
    backend: MujocoBackend,
    task: str,
    seed: int,
    *,
    variation: int | None = None,
    cameras: tuple[str, ...] = ("front", "overhead", "wrist"),
    mode: str = "behind",
    randomize: bool = False,
) -> Blanked:
    """Load ``task`` and render ``cameras`` with its marker absent from depth (module docs)."""
    if task not in MARKERS or mode not in ("behind", "invalid"):
        raise ValueError(f"task one of {sorted(MARKERS)}, mode 'behind' or 'invalid'")
    if variation is None:
        variation = int(np.random.default_rng(seed).integers(len(backend.task_variations(task))))
    info = backend.load_task(task, seed=seed, variation=variation, randomize=randomize)
    role, geom = MARKERS[task]
    shown = [backend.get_camera_observation(c) for c in cameras]
    with hidden_geom(backend.model, geom):
        hidden = [backend.get_camera_observation(c) for c in cameras]
    out = []
    for s, h in zip(shown, hidden, strict=True):
        if mode == "behind":
            out.append(replace(s, depth=h.depth, points=h.points, robot_mask=h.robot_mask))
            continue
        marker = np.abs(s.depth - h.depth) > 1e-5
        depth = s.depth.copy()
        depth[marker] = 0.0
        points = s.points.copy()
        points[marker] = np.nan
        out.append(replace(s, depth=depth, points=points, robot_mask=h.robot_mask))
    truth = np.asarray(backend.ground_truth().objects[role].position, dtype=np.float64)
    color = str(backend.task_variations(task)[variation].get("color", ""))
    return Blanked(out, truth, tuple(info.objects), color)


def _phrase(task: str, color: str) -> str:
    return "lift target" if task == "pick_and_lift" else f"{color} sphere"


def _stats(errors: list[float]) -> dict[str, float | int]:
    if not errors:
        return {"n": 0}
    e = np.asarray(errors) * 1000.0
    return {
        "n": int(e.size),
        "median_mm": round(float(np.median(e)), 2),
        "p95_mm": round(float(np.percentile(e, 95)), 2),
        "max_mm": round(float(e.max()), 2),
        "wrong": int(np.sum(e > _WRONG * 1000.0)),
    }


def run(
    seeds: Sequence[int],
    *,
    mode: str = "behind",
    cameras: tuple[str, ...] = ("front", "overhead", "wrist"),
    randomize: bool = False,
) -> dict[str, object]:
    """Score the colour fallback on ``seeds`` for both tasks; plain data (see module docs)."""
    from hammr.perception import detect_objects_3d

    backend = MujocoBackend()
    report: dict[str, object] = {}
    try:
        for task in MARKERS:
            by_source: dict[str, list[float]] = {}
            missed: list[int] = []
            depth_found = 0
            for seed in seeds:
                scene = blanked(
                    backend, task, seed, cameras=cameras, mode=mode, randomize=randomize
                )
                try:
                    best = detect_objects_3d(
                        scene.observations, _phrase(task, scene.color), objects=scene.objects
                    )[0]
                except PerceptionError:
                    missed.append(seed)
                    continue
                if best.source == "depth":
                    depth_found += 1
                err = float(np.linalg.norm(best.position - scene.truth))
                by_source.setdefault(best.source, []).append(err)
            every = [e for v in by_source.values() for e in v]
            report[task] = {
                "episodes": len(seeds),
                "located": len(every),
                "missed_seeds": missed,
                "found_in_depth": depth_found,
                "all": _stats(every),
                **{src: _stats(v) for src, v in sorted(by_source.items())},
            }
    finally:
        backend.close()
    return report


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; prints the report as JSON."""
    ap = argparse.ArgumentParser(
        prog="python -m hammr.benchmarks.absent_depth", description=__doc__
    )
    ap.add_argument("--seeds", type=int, default=50, help="how many seeds")
    ap.add_argument("--first", type=int, default=0, help="first seed")
    ap.add_argument("--mode", choices=("behind", "invalid"), default="behind")
    ap.add_argument("--cameras", default="front,overhead,wrist")
    ap.add_argument("--randomize", action="store_true")
    ap.add_argument("--json", type=Path, default=None, help="also write the report here")
    args = ap.parse_args(argv)
    seeds = list(range(args.first, args.first + args.seeds))
    if any(s >= 9200 for s in seeds):
        print("seeds >= 9200 are held out; use development seeds", file=sys.stderr)
        return 2
    cams = tuple(c for c in args.cameras.split(",") if c)
    report = run(seeds, mode=args.mode, cameras=cams, randomize=args.randomize)
    report["settings"] = {
        "seeds": f"{seeds[0]}-{seeds[-1]}",
        "mode": args.mode,
        "cameras": list(cams),
        "randomize": args.randomize,
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
