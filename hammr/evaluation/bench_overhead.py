"""Benchmark: the whole pipeline's wall time against the scripted oracle's, on the same seeds.

``python -m hammr.evaluation.bench_overhead --task pick_and_lift --episodes 10 --seed 0``

For each episode of the evaluation (its seed and variation), runs the ground-truth oracle
(``hammr.sim.oracle``: no language, sensing or perception, no rendering) and then the whole
pipeline as ``hammr eval`` runs it (plan, approve, sense, perceive, move), one after the other in
this process, so both see the same machine load. Prints each pair (with the pipeline's
perception time and both robot times: simulated seconds of motion), the medians and the
machine's load average. The medians of the process's CPU seconds for each (every thread,
the software renderer's included) follow: on a machine others share, wall times stretch with
their load, CPU seconds much less.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Sequence

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; prints a line per episode and the medians."""
    from hammr.evaluation.episode import EpisodeOptions, run_episode
    from hammr.evaluation.runner import plan_episodes
    from hammr.sim import MujocoBackend
    from hammr.sim.oracle import solve

    parser = argparse.ArgumentParser(
        prog="python -m hammr.evaluation.bench_overhead", description=__doc__
    )
    parser.add_argument("--task", default="pick_and_lift", help="task (default pick_and_lift)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="evaluation seed (default 0)")
    args = parser.parse_args(argv)

    oracle_backend = MujocoBackend(render=False)
    options = EpisodeOptions()
    specs = plan_episodes([args.task], episodes=args.episodes, seed=args.seed)
    run_episode(specs[0], options)  # build this process's backend and renderer first
    oracle_s, pipeline_s, perception_s = [], [], []
    oracle_cpu, pipeline_cpu = [], []
    print(
        f"{'episode':>7} {'oracle s':>9} {'pipeline s':>10} {'extra s':>8} "
        f"{'perception s':>12} {'robot s (o/p)':>14}  solved (o/p)"
    )
    for spec in specs:
        t, cpu = time.perf_counter(), time.process_time()
        oracle_backend.load_task(spec.task, seed=spec.seed, variation=spec.variation)
        solved, oracle_robot, _ = solve(oracle_backend)
        oracle_s.append(time.perf_counter() - t)
        oracle_cpu.append(time.process_time() - cpu)
        cpu = time.process_time()
        record = run_episode(spec, options)
        pipeline_cpu.append(time.process_time() - cpu)
        pipeline_s.append(record.wall_time)
        perception_s.append(record.perception_time)
        robot = f"{oracle_robot:.2f}/{record.sim_time:.2f}"
        print(
            f"{spec.episode:>7} {oracle_s[-1]:>9.3f} {pipeline_s[-1]:>10.3f} "
            f"{pipeline_s[-1] - oracle_s[-1]:>8.3f} {perception_s[-1]:>12.3f} {robot:>14}  "
            f"{solved}/{record.success}"
        )
    extra = [p - o for p, o in zip(pipeline_s, oracle_s, strict=True)]
    print(
        f"median: oracle {statistics.median(oracle_s):.3f} s, pipeline "
        f"{statistics.median(pipeline_s):.3f} s, extra {statistics.median(extra):.3f} s "
        f"(of which perception {statistics.median(perception_s):.3f} s)"
    )
    cpu_extra = [p - o for p, o in zip(pipeline_cpu, oracle_cpu, strict=True)]
    print(
        f"median CPU: oracle {statistics.median(oracle_cpu):.3f} s, pipeline "
        f"{statistics.median(pipeline_cpu):.3f} s, extra {statistics.median(cpu_extra):.3f} s"
    )
    if hasattr(os, "getloadavg"):
        print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
