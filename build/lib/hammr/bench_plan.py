"""Benchmark: how long planning takes (rules only, no language model).

Run::

    python -m hammr.bench_plan [--repeats 500]

It times, per call, (1) ``Planner.plan(command)`` plus ``plan.to_text()`` over one command of
each category in turn (and two longer phrasings), (2) one ``Planner.edit`` of a 3-block stack
plan, and (3) reading a command the rules refuse (a rotation beyond a pick-up), and prints the
median and 95th percentile in milliseconds.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable, Sequence

from hammr.errors import PlanningError
from hammr.planner import Planner

__all__ = ["COMMANDS", "EDIT", "REFUSED", "main", "measure"]

COMMANDS = (
    "reach the red target",
    "push the maroon button",
    "pick up the red block and lift it up to the target",
    "put rubbish in bin",
    "stack 3 green blocks",
    "put the red block on the green block",
    "turn on the light by tapping the button",
    "could you please pick up the red cube, then place it onto the blue cube",
)
EDIT = "increase grasp offset to 0.02m and lower the approach height by 2 cm"
REFUSED = "take the red block and rotate it to the left"


def measure(action: Callable[[int], object], repeats: int) -> list[float]:
    """Wall-clock seconds of ``action(i)`` for ``i`` in ``range(repeats)``, after a warm-up."""
    for i in range(min(20, repeats)):
        action(i)
    times: list[float] = []
    for i in range(repeats):
        start = time.perf_counter()
        action(i)
        times.append(time.perf_counter() - start)
    return times


def _summary(name: str, times: Sequence[float]) -> str:
    ordered = sorted(times)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return (
        f"{name:<22} median {statistics.median(ordered) * 1e3:6.2f} ms   "
        f"p95 {p95 * 1e3:6.2f} ms   (n={len(ordered)})"
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Parse arguments, run both measurements, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=500, help="calls per measurement")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    planner = Planner()
    stack = planner.plan("stack 3 green blocks")

    def plan_and_render(i: int) -> str:
        return planner.plan(COMMANDS[i % len(COMMANDS)]).to_text()

    def one_edit(i: int) -> object:
        return planner.edit(stack, EDIT)

    def one_refusal(i: int) -> object:
        try:
            return planner.plan(REFUSED)
        except PlanningError as exc:
            return exc

    print(f"hammr planning benchmark: Python {platform.python_version()}, {platform.machine()}")
    print(_summary("plan + render", measure(plan_and_render, args.repeats)))
    print(_summary("edit (stack, 2 ops)", measure(one_edit, args.repeats)))
    print(_summary("refusal (rotation)", measure(one_refusal, args.repeats)))


if __name__ == "__main__":
    main()
