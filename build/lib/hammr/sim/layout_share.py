"""How many RLBench-style layouts the simulated tasks keep (a benchmark script, ground truth).

Each episode's layout is drawn as RLBench draws it and kept unless the arm could not work it
(``hammr.sim.tasks.reach``); the kept layout records how many draws it took. The share kept is
``episodes / total draws``. Episode ``i`` of task ``t`` is laid out exactly as the evaluation
lays it out (``MujocoBackend.load_task(t, seed=seed * 100_003 + i, variation=i % n)``, nominal
world), without compiling a scene::

    python -m hammr.sim.layout_share --episodes 300 --seed 0 [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from hammr.sim.tasks import get_task, task_names
from hammr.sim.tasks.reach import LAYOUT_DRAWS

__all__ = ["layout_share", "main"]


def layout_share(name: str, episodes: int, seed: int = 0) -> dict[str, float | int]:
    """Share of draws kept for ``episodes`` seeded layouts of task ``name`` (seeds ``seed *
    100_003 + i``, as ``hammr.evaluation`` numbers its episodes)."""
    task = get_task(name)
    draws = []
    for i in range(episodes):
        rng = np.random.default_rng(seed * 100_003 + i)
        rng.integers(task.num_variations)  # load_task draws a variation even when given one
        layout = task.sample(rng, i % task.num_variations)
        draws.append(int(layout.info[LAYOUT_DRAWS]))  # type: ignore[call-overload]
    total = int(sum(draws))
    return {
        "episodes": episodes,
        "draws": total,
        "layouts_kept": episodes / total,
        "max_draws": max(draws),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Print (and optionally write as JSON) the share of layouts kept per task."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        print("--episodes must be at least 1", file=sys.stderr)
        return 2
    out = {name: layout_share(name, args.episodes, args.seed) for name in task_names()}
    print(f"{'task':22s} {'kept':>8s} {'draws':>7s} {'max':>5s}")
    for name, row in out.items():
        share = float(row["layouts_kept"]) * 100
        print(f"{name:22s} {share:7.1f}% {row['draws']:7d} {row['max_draws']:5d}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
