"""Benchmark: a whole episode over MCP (stdio, server already started) against in-process.

    python -m hammr.mcp.bench --episodes 5 --seed 0

Runs ``--episodes`` PickAndLift episodes (seeds ``seed .. seed + n - 1``) with the simulator in
this process, then the same seeds through :class:`~hammr.mcp.McpBackend` against ``python -m
hammr.mcp`` started once beforehand (a manual session over the whole workspace, so hammr's gate
runs on the client's side, and ``--scoring``). The two sides take turns seed by seed, so that a
change in the machine's load falls on both; one warm-up episode on each side is not timed. Wall
time is that of ``run()`` (planning, approval, sensing, perception, motion). Prints the median
per episode on each side and their ratio.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from hammr.approval import always_approve
from hammr.backend import RobotBackend, Scorer
from hammr.pipeline import run

COMMAND = "pick up the red block and lift it up to the target"
WORKSPACE = "--manual=-0.1:0.8,-0.8:0.8,0.0:0.7"


def _episode(backend: RobotBackend, scorer: Scorer, seed: int) -> tuple[float, bool]:
    """Wall seconds of one episode, and whether it was solved."""
    started = time.perf_counter()
    result = run(COMMAND, approve=always_approve, backend=backend, scorer=scorer, seed=seed)
    return time.perf_counter() - started, bool(result.solved)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print its figures."""
    p = argparse.ArgumentParser(prog="python -m hammr.mcp.bench", description=__doc__)
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    seeds = list(range(args.seed, args.seed + args.episodes))

    from hammr.mcp import McpBackend
    from hammr.sim import MujocoBackend

    local = MujocoBackend()
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path.cwd()), env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory() as folder:
        audit = str(Path(folder) / "audit.jsonl")
        server = ["-m", "hammr.mcp", "--audit", audit, WORKSPACE, "--speed-cap", "1.0"]
        with McpBackend.stdio(sys.executable, [*server, "--scoring"], env=env) as remote:
            scorer = remote.scorer()
            _episode(local, local, args.seed + 1000)  # warm-ups
            _episode(remote, scorer, args.seed + 1000)
            in_process, over_mcp, solved_local, solved_mcp = [], [], 0, 0
            for seed in seeds:
                wall, solved = _episode(local, local, seed)
                in_process.append(wall)
                solved_local += solved
                wall, solved = _episode(remote, scorer, seed)
                over_mcp.append(wall)
                solved_mcp += solved
    local.close()

    a, b = statistics.median(in_process), statistics.median(over_mcp)
    print(f"episodes: {len(seeds)} PickAndLift, seeds {seeds[0]}-{seeds[-1]}")
    print(
        f"in-process: median {a:.2f} s (min {min(in_process):.2f}, max {max(in_process):.2f}),"
        f" solved {solved_local}/{len(seeds)}"
    )
    print(
        f"over MCP:   median {b:.2f} s (min {min(over_mcp):.2f}, max {max(over_mcp):.2f}),"
        f" solved {solved_mcp}/{len(seeds)}"
    )
    print(f"ratio (MCP / in-process, medians): {b / a:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
