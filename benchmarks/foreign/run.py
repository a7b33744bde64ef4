"""Run hammr, unchanged, through the protocol on robosuite: the conformance kit, then episodes.

    MUJOCO_GL=egl .venv-robosuite/bin/python benchmarks/foreign/run.py --episodes 5 --seed 0

Each episode loads a seeded robosuite scene through :class:`RobosuiteBackend`, gives hammr's
pipeline (``hammr.pipeline.run``, auto-approved) the task's command, and judges it with
robosuite's own ``_check_success`` (held here, never shown to hammr's agents). One JSON line per
episode goes to ``--out``: success, the failure stage and reason, the objects hammr located
beside robosuite's ground truth (recorded after the episode, for the record only), timings.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robosuite_backend import CAMERAS, TASKS, RobosuiteBackend

from hammr.approval import always_approve
from hammr.pipeline import run
from hammr.testing import check_backend

COMMANDS: dict[str, str] = {
    "pick_and_lift": "pick up the red block and lift it to the target",
    "place_on": "stack the red cube on the green cube",
}
"""What a user would say for each robosuite task (robosuite's own wording for Stack)."""


def _located(result: Any) -> dict[str, list[dict[str, Any]]]:
    scene = result.scene
    if scene is None:
        return {}
    return {
        phrase: [
            {
                "position": np.round(o.position, 4).tolist(),
                "size": np.round(o.size, 4).tolist(),
                "color": o.color,
                "cameras": list(o.cameras),
            }
            for o in found
        ]
        for phrase, found in scene.objects.items()
    }


def _failure(result: Any) -> tuple[str | None, str | None]:
    """(stage, reason) of a failed episode; (None, None) when it succeeded."""
    if result.success:
        return None, None
    if result.scene is None:
        return "perception", result.error
    if result.execution is None:
        return "grounding", result.error
    for outcome in result.execution.outcomes:
        if not outcome.success:
            return f"motion:{outcome.primitive.value}", outcome.detail
    if not result.executed:
        return "motion", result.error
    return "not_solved", "every step ran but robosuite's _check_success never held"


def episode(robot: RobosuiteBackend, task: str, seed: int, detector: Any = None) -> dict[str, Any]:
    started = time.perf_counter()
    record: dict[str, Any] = {"task": task, "seed": seed, "command": COMMANDS[task]}
    truth_before: dict[str, Any] = {}

    def loaded(_info: Any) -> None:
        truth_before.update(robot.ground_truth())

    try:
        result = run(
            COMMANDS[task],
            approve=always_approve,
            backend=robot,
            scorer=robot.scorer,
            seed=seed,
            on_task_loaded=loaded,
            detector=detector,
        )
    except Exception as exc:  # a crash is a failure to record, not to hide
        record.update(
            success=False,
            stage="exception",
            reason=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(limit=6),
        )
    else:
        stage, reason = _failure(result)
        record.update(
            success=bool(result.success),
            executed=result.executed,
            solved=result.solved,
            stage=stage,
            reason=reason,
            located=_located(result),
            timings={k: round(v, 3) for k, v in result.timings.items()},
            robot_seconds=round(result.sim_time, 2),
        )
    record["truth_before"] = truth_before
    try:
        record["truth_after"] = robot.ground_truth()
    except Exception as exc:
        record["truth_after"] = f"{type(exc).__name__}: {exc}"
    record["wall_s"] = round(time.perf_counter() - started, 2)
    return record


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=[*TASKS, "all"], default="all")
    parser.add_argument("--episodes", type=int, default=5, help="episodes per task")
    parser.add_argument("--seed", type=int, default=0, help="first seed (seeds seed..seed+N-1)")
    parser.add_argument("--cameras", nargs="+", choices=CAMERAS, default=None)
    parser.add_argument("--size", type=int, nargs=2, default=(256, 256), metavar=("W", "H"))
    parser.add_argument("--no-mask", action="store_true", help="no robot_mask in observations")
    parser.add_argument("--zone-alpha", type=float, default=1.0, help="lift target opacity")
    parser.add_argument("--kit", action="store_true", help="run hammr's conformance kit first")
    parser.add_argument(
        "--diagnostic-hue",
        action="store_true",
        help="NOT a figure: judge colours by hue (hue_detector.py) to find later failures",
    )
    parser.add_argument("--out", type=Path, default=None, help="JSON lines, one per episode")
    args = parser.parse_args(argv)

    robot = RobosuiteBackend(
        args.cameras,
        size=tuple(args.size),
        robot_mask=not args.no_mask,
        zone_alpha=args.zone_alpha,
    )
    detector = None
    if args.diagnostic_hue:
        from hue_detector import HueDetector

        detector = HueDetector()
    tasks = list(TASKS) if args.task == "all" else [args.task]
    if args.kit:
        for task in tasks:
            report = check_backend(robot, task=task)
            print(report)
            if not report.ok:
                return 1
    out = args.out.open("a") if args.out else None
    totals: dict[str, Counter[str]] = {}
    for task in tasks:
        counts: Counter[str] = Counter()
        for seed in range(args.seed, args.seed + args.episodes):
            record = episode(robot, task, seed, detector)
            record["detector"] = "hue (diagnostic)" if args.diagnostic_hue else "hammr default"
            counts["ok" if record["success"] else str(record["stage"])] += 1
            print(
                f"{task} seed {seed}: {'ok' if record['success'] else 'FAIL'}"
                + ("" if record["success"] else f" [{record['stage']}] {record['reason']}")
                + f" ({record['wall_s']} s)",
                flush=True,
            )
            if out:
                out.write(json.dumps(record) + "\n")
                out.flush()
        totals[task] = counts
    for task, counts in totals.items():
        n = sum(counts.values())
        if n == 0:
            continue
        failures = ", ".join(f"{k} {v}" for k, v in counts.items() if k != "ok") or "none"
        print(f"{task}: {counts['ok']}/{n} ({100 * counts['ok'] / n:.0f} %); failures: {failures}")
    if out:
        out.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
