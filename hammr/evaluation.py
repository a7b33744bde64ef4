"""Many episodes through the whole pipeline on the simulated tasks: success rates and times.

Each episode takes one of the task's own instructions (rotating through its phrasings), plans it
with the rule-based Planner, approves it with the explicit benchmark approver (which names itself
in the audit log), and runs Sensing, Perception and Motion. No agent sees ground truth; the
simulator's success check only scores the episode afterwards.

``python -m hammr.evaluation --episodes 15 --seed 0 [--tasks ...] [--json PATH] [--csv PATH]``
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from hammr.approval import always_approve
from hammr.errors import HammrError, InvalidInputError
from hammr.perception.detector import Detector
from hammr.pipeline import run
from hammr.planner import Planner

__all__ = ["EpisodeRecord", "evaluate", "main"]


@dataclass(frozen=True)
class EpisodeRecord:
    """One scored episode (times in seconds; ``sim_time`` is robot time).

    ``success`` is ``EpisodeResult.success``: the plan executed in full and the simulator's
    scorer judged the task solved; ``executed`` and ``solved`` say the two apart.
    """

    task: str
    episode: int
    variation: int
    seed: int
    command: str
    success: bool
    error: str | None
    wall_time: float
    planning_time: float
    perception_time: float
    sim_time: float
    executed: bool = False
    solved: bool | None = None


def evaluate(
    tasks: Sequence[str] | None = None,
    *,
    episodes: int = 15,
    seed: int = 0,
    variation: int | None = None,
    detector: Detector | None = None,
    depth_noise: float = 0.0,
    progress: bool = False,
) -> list[EpisodeRecord]:
    """Run ``episodes`` episodes of each task.

    Episode ``i`` uses variation ``i`` modulo the task's variations, or ``variation`` for every
    episode when given (the paper's protocol: variation 0, 15 trials per task).
    ``depth_noise`` is the cameras' relative depth noise (see ``MujocoBackend``).
    """
    from hammr.sim import MujocoBackend
    from hammr.sim.tasks import get_task, task_names

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InvalidInputError("episodes must be a positive integer.")
    names = [get_task(t).name for t in (tasks or task_names())]
    backend = MujocoBackend(depth_noise=depth_noise)
    planner = Planner()
    records = []
    for name in names:
        task = get_task(name)
        for episode in range(episodes):
            v = episode % task.num_variations if variation is None else variation
            phrasings = task.descriptions(v)
            command = phrasings[episode % len(phrasings)]
            episode_seed = seed * 100_003 + episode
            started = time.perf_counter()
            try:
                result = run(
                    command,
                    approve=always_approve,
                    backend=backend,
                    scorer=backend.scorer,
                    planner=planner,
                    detector=detector,
                    seed=episode_seed,
                    variation=v,
                )
                success, error = result.success, result.error
                executed, solved = result.executed, result.solved
                timings, sim_time = dict(result.timings), result.sim_time
            except HammrError as exc:  # a command the planner refused counts as a failure
                success, error, timings, sim_time = False, str(exc), {}, 0.0
                executed, solved = False, None
            record = EpisodeRecord(
                task=name,
                episode=episode,
                variation=v,
                seed=episode_seed,
                command=command,
                success=success,
                error=error,
                wall_time=time.perf_counter() - started,
                planning_time=timings.get("planning", 0.0),
                perception_time=timings.get("perception", 0.0),
                sim_time=sim_time,
                executed=executed,
                solved=solved,
            )
            records.append(record)
            if progress:
                mark = "ok " if success else "FAIL"
                print(
                    f"  {mark} {name} #{episode} v{v}: {command!r}"
                    + ("" if success else f" - {error}"),
                    file=sys.stderr,
                )
    return records


def summarize(records: Sequence[EpisodeRecord]) -> dict[str, dict[str, float | int]]:
    """Per task and overall: episodes, successes, rate, median wall / robot seconds."""
    groups: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        groups.setdefault(r.task, []).append(r)
    groups["overall"] = list(records)
    return {
        name: {
            "episodes": len(rs),
            "successes": sum(r.success for r in rs),
            "success_rate": sum(r.success for r in rs) / len(rs),
            "median_wall_s": statistics.median(r.wall_time for r in rs),
            "median_sim_s": statistics.median(r.sim_time for r in rs),
            "median_planning_ms": 1000 * statistics.median(r.planning_time for r in rs),
        }
        for name, rs in groups.items()
        if rs
    }


def format_table(summary: dict[str, dict[str, float | int]]) -> str:
    """The summary as a fixed-width table."""
    lines = [f"{'task':<20} {'success':>9} {'rate':>7} {'wall s':>8} {'robot s':>8} {'plan ms':>8}"]
    for name, s in summary.items():
        lines.append(
            f"{name:<20} {s['successes']:>4}/{s['episodes']:<4} {100 * s['success_rate']:>6.1f}%"
            f" {s['median_wall_s']:>8.2f} {s['median_sim_s']:>8.1f} "
            f"{s['median_planning_ms']:>8.2f}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hammr.evaluation", description=__doc__)
    parser.add_argument("--episodes", type=int, default=15, help="episodes per task")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", nargs="+", help="task names (default: all five)")
    parser.add_argument(
        "--variation",
        type=int,
        default=None,
        help="use this variation in every episode (default: rotate through them)",
    )
    parser.add_argument(
        "--depth-noise",
        type=float,
        default=0.0,
        help="relative depth noise of the cameras, e.g. 0.001 = 1 mm at 1 m (default: exact)",
    )
    parser.add_argument("--json", help="write the summary and every episode as JSON")
    parser.add_argument("--csv", help="write one row per episode as CSV")
    parser.add_argument("--quiet", action="store_true", help="no per-episode lines")
    args = parser.parse_args(argv)
    try:
        records = evaluate(
            args.tasks,
            episodes=args.episodes,
            seed=args.seed,
            variation=args.variation,
            depth_noise=args.depth_noise,
            progress=not args.quiet,
        )
    except HammrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(records)
    print(format_table(summary))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": summary, "episodes": [asdict(r) for r in records]}, f, indent=2)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(asdict(records[0])))
            writer.writeheader()
            writer.writerows(asdict(r) for r in records)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
