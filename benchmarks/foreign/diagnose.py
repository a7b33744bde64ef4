"""What hammr's colour detector sees in each robosuite camera: plane, regions, colours, kinds.

    MUJOCO_GL=egl .venv-robosuite/bin/python benchmarks/foreign/diagnose.py pick_and_lift 0

Prints robosuite's ground truth (base frame), then per camera the fitted support plane and, for
each region hammr's detector finds, its centre (base frame, m), footprint sides, height above
the plane, CIELAB, the colour name under the frame's estimated light and its form scores for
the task's phrases. A diagnostic for the findings, not a benchmark.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robosuite_backend import CAMERAS, TASKS, RobosuiteBackend

from hammr.perception.color_detector import (
    describe_regions,
    frame_lighting,
    hint_for,
    kind_score,
    plane_lab,
)
from hammr.perception.colors import match_color, name_color
from hammr.perception.phrases import parse_phrase
from hammr.perception.plane import fit_support_plane

PHRASES = {"pick_and_lift": ("red cube", "lift target"), "place_on": ("red cube", "green cube")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", choices=list(TASKS))
    parser.add_argument("seed", type=int)
    parser.add_argument("--cameras", nargs="+", choices=CAMERAS, default=None)
    args = parser.parse_args(argv)
    robot = RobosuiteBackend(args.cameras)
    info = robot.load_task(args.task, seed=args.seed)
    print("truth:", robot.ground_truth())
    queries = [parse_phrase(p) for p in PHRASES[args.task]]
    prefer = tuple(d.color for d in info.objects if d.color)
    for camera in robot.cameras():
        obs = robot.get_camera_observation(camera)
        plane = fit_support_plane(obs, exclude=obs.robot_mask)
        print(f"== {camera}: plane offset {plane.offset:.3f} m, noise {plane.noise:.4f} m")
        regions = describe_regions(obs, plane=plane, robot=obs.robot_mask)
        light = frame_lighting(regions, plane_lab(obs, plane), prefer)
        print(f"   light gain {np.round(light.gain, 2).tolist()} offset {light.offset}")
        for r in regions:
            centre = np.nanmedian(r.points, axis=0)
            name, dist = name_color(r.lab, lighting=light, prefer=prefer)[:2]
            scores = {
                q.phrase: round(kind_score(r, str(q.kind), hint_for(q, info.objects)), 2)
                for q in queries
            }
            print(
                f"   {r.mask.sum():5d} px at {np.round(centre, 3).tolist()} sides "
                f"{np.round(r.sides, 3).tolist()} h {r.height:.3f} "
                f"LAB {np.round(r.lab, 1).tolist()}"
                f" -> {name} ({dist:.1f}); forms {scores}"
            )
        for q in queries:
            if q.color:
                found = match_color(q.color, [r.lab for r in regions], lighting=light)
                print(f"   match_color({q.color!r}) -> {found}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
