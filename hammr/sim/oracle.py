"""Scripted oracle episodes and their benchmark: each task solved by its own script.

An oracle is not an agent: each task's script (:meth:`hammr.sim.tasks.base.Task.solve`, in the
task's own module, over the shared machinery of :mod:`hammr.sim.scripted`) reads object poses
from the simulator's evaluation interface, which no agent receives, and moves only through the
backend's public motion calls. This module loads episodes, runs the loaded task's script, and
reports; it knows no task by name.

Run ``python -m hammr.sim.oracle --episodes N --seed S [--tasks ...] [--randomize]
[--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hammr.errors import HammrError, InvalidInputError
from hammr.sim.backend import MujocoBackend
from hammr.sim.scripted import ScriptedRun
from hammr.sim.tasks import TASKS, get_task

__all__ = [
    "EpisodeOutcome",
    "episode_seed",
    "main",
    "run_episode",
    "run_oracle",
    "solve",
]


@dataclass(frozen=True)
class EpisodeOutcome:
    """One scripted episode.

    Attributes:
        task, variation, seed: what was run.
        success: the task reported success during or at the end of the script.
        sim_time: simulated seconds of the script (after loading), s.
        wall_time: wall-clock seconds of load plus script, s.
        notes: moves that did not arrive and steps that failed, in order.
    """

    task: str
    variation: int
    seed: int
    success: bool
    sim_time: float
    wall_time: float
    notes: tuple[str, ...] = ()


def solve(backend: MujocoBackend) -> tuple[bool, float, tuple[str, ...]]:
    """Run the scripted solver of the task loaded in ``backend``.

    Returns ``(success, simulated seconds, notes)``; success is the task's own check, true as
    soon as any step reported it (as RLBench ends an episode on success) or at the end.
    """
    run = ScriptedRun(backend)
    try:
        backend.loaded_task.solve(run)
    except HammrError as exc:  # e.g. a target outside the workspace: the script fails
        run.notes.append(f"{type(exc).__name__}: {exc}")
    success = run.completed or backend.scorer.task_success()
    return success, run.sim_time, tuple(run.notes)


def episode_seed(seed: int, episode: int) -> int:
    """The layout seed of episode ``episode`` of a benchmark run with seed ``seed``."""
    return seed * 100_000 + episode


def run_episode(backend: MujocoBackend, task: str, *, variation: int, seed: int) -> EpisodeOutcome:
    """Load ``task`` (variation, seed) into ``backend`` and run its solver."""
    start = time.perf_counter()
    info = backend.load_task(task, seed=seed, variation=variation)
    success, sim_time, notes = solve(backend)
    return EpisodeOutcome(
        info.name, info.variation, seed, success, sim_time, time.perf_counter() - start, notes
    )


def run_oracle(
    tasks: Sequence[str],
    episodes: int,
    seed: int,
    *,
    backend: MujocoBackend | None = None,
    on_episode: Callable[[EpisodeOutcome], None] | None = None,
) -> dict[str, list[EpisodeOutcome]]:
    """Run ``episodes`` episodes of each task; episode ``i`` uses variation
    ``i % num_variations`` and seed :func:`episode_seed` ``(seed, i)``."""
    if episodes < 1:
        raise InvalidInputError(f"episodes must be at least 1, got {episodes}.")
    if seed < 0:
        raise InvalidInputError(f"seed must be a non-negative integer, got {seed}.")
    names = [get_task(t).name for t in tasks]
    sim = backend if backend is not None else MujocoBackend(render=False)
    results: dict[str, list[EpisodeOutcome]] = {}
    for name in names:
        n = TASKS[name].num_variations
        outcomes = []
        for i in range(episodes):
            outcome = run_episode(sim, name, variation=i % n, seed=episode_seed(seed, i))
            outcomes.append(outcome)
            if on_episode is not None:
                on_episode(outcome)
        results[name] = outcomes
    return results


def _table(results: dict[str, list[EpisodeOutcome]]) -> str:
    lines = [f"{'task':<20} {'success':>9} {'sim s':>7} {'wall s':>7}"]
    for name, outcomes in results.items():
        k = sum(o.success for o in outcomes)
        sim = float(np.mean([o.sim_time for o in outcomes]))
        wall = float(np.mean([o.wall_time for o in outcomes]))
        lines.append(f"{name:<20} {f'{k}/{len(outcomes)}':>9} {sim:>7.2f} {wall:>7.2f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: run the oracle, print a per-task table, optionally write JSON."""
    parser = argparse.ArgumentParser(
        prog="python -m hammr.sim.oracle",
        description="Solve the simulated tasks with scripted, ground-truth oracles.",
    )
    parser.add_argument("--episodes", type=int, default=10, help="episodes per task")
    parser.add_argument("--seed", type=int, default=0, help="benchmark seed")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="task names (default: all)")
    parser.add_argument("--json", type=str, default=None, help="write results to this file")
    parser.add_argument("--verbose", action="store_true", help="print every failed episode")
    parser.add_argument(
        "--randomize", action="store_true", help="lay every episode out in the randomised world"
    )
    args = parser.parse_args(argv)

    def report(outcome: EpisodeOutcome) -> None:
        if args.verbose and not outcome.success:
            print(
                f"FAIL {outcome.task} variation {outcome.variation} seed {outcome.seed}: "
                f"{'; '.join(outcome.notes) or 'task not solved'}",
                file=sys.stderr,
            )

    try:
        backend = MujocoBackend(render=False, randomize=args.randomize)
        results = run_oracle(
            args.tasks, args.episodes, args.seed, backend=backend, on_episode=report
        )
    except InvalidInputError as exc:
        parser.error(str(exc))
    print(_table(results))
    if args.json:
        payload = {
            "seed": args.seed,
            "tasks": {
                name: {
                    "episodes": len(outcomes),
                    "successes": sum(o.success for o in outcomes),
                    "mean_sim_seconds": float(np.mean([o.sim_time for o in outcomes])),
                    "mean_wall_seconds": float(np.mean([o.wall_time for o in outcomes])),
                    "failures": [
                        {"variation": o.variation, "seed": o.seed, "notes": list(o.notes)}
                        for o in outcomes
                        if not o.success
                    ],
                }
                for name, outcomes in results.items()
            },
        }
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
