"""What the approval safeguards cost: deriving, sealing, the audit log, and the grounded order.

Run::

    python -m hammr.benchmarks.approval [--repeats 200] [--records 1000] [--episodes 2]

* **derive**: wall milliseconds of :func:`hammr.approval.derive` per plan, for one plan of
  each category (and an edited plan), the median of ``--repeats`` runs.
* **gate**: :func:`hammr.approval.request_approval` with ``always_approve`` (derive, copy, seal).
* **snapshot check**: :meth:`hammr.approval.SealedPlan.check` plus the digest recomputation the
  Motion agent does before every step.
* **audit**: appending ``--records`` records (each one locked, its head rewritten), then
  :func:`hammr.audit.verify` over them, without and with an HMAC key.
* **episode**: ``--episodes`` simulated reach episodes (seed 1, 320 x 240) through ``run()`` in
  the grounded order (look first, look again after approval) and in the ungrounded order: the
  median wall seconds of each.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from hammr.approval import always_approve, derive, request_approval
from hammr.audit import AuditLog, verify
from hammr.planner import Planner

__all__ = ["main"]

_COMMANDS = (
    "reach the red target",
    "push the maroon button",
    "pick up the red block and lift it up to the target",
    "put rubbish in bin",
    "stack 4 red blocks",
    "put the red block on the green block",
)


def _median_ms(call: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        call()
        times.append(time.perf_counter() - t)
    return 1000.0 * statistics.median(times)


def _episode_s(grounded: bool, episodes: int) -> float:
    from hammr.pipeline import run
    from hammr.sim import MujocoBackend

    times = []
    for _ in range(episodes):
        backend = MujocoBackend(width=320, height=240)
        t = time.perf_counter()
        result = run(
            "reach the red target",
            approve=always_approve,
            backend=backend,
            seed=1,
            grounded=grounded,
        )
        times.append(time.perf_counter() - t)
        backend.close()
        if not result.executed:
            raise SystemExit(f"the benchmark episode failed: {result.error}")
    return statistics.median(times)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the figures; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m hammr.benchmarks.approval")
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--records", type=int, default=1000)
    parser.add_argument("--episodes", type=int, default=2)
    args = parser.parse_args(argv)
    planner = Planner()
    print("derive (median ms per plan):")
    for command in _COMMANDS:
        plan = planner.plan(command)
        ms = _median_ms(functools.partial(derive, plan), args.repeats)
        print(f"  {plan.task:<20} {len(plan.steps):>2} steps  {ms:6.2f} ms")
    lift = planner.plan(_COMMANDS[2])
    edited = planner.edit(
        planner.edit(lift, "set the grasp offset to 2 cm"), "raise the lift by 2 cm"
    )
    ms = _median_ms(lambda: derive(edited), args.repeats)
    print(f"  {'pick_and_lift, 2 edits':<20} {len(edited.steps):>2} steps  {ms:6.2f} ms")
    stack = planner.plan("stack 4 red blocks")
    ms = _median_ms(lambda: request_approval(stack, always_approve), args.repeats)
    print(f"gate, stack of 4 (derive, copies, seal): {ms:.2f} ms")
    sealed = request_approval(stack, always_approve).snapshot()
    own = sealed.plan()

    def check() -> None:
        sealed.check()
        own.compute_digest()

    print(f"snapshot check before a step (stack of 4): {_median_ms(check, args.repeats):.3f} ms")
    for key in (None, "a benchmark key of 32 bytes......"):
        with tempfile.TemporaryDirectory() as folder:
            log = AuditLog(Path(folder) / "audit.jsonl", key=key)
            t = time.perf_counter()
            for i in range(args.records):
                log.record("note", i=i, text="benchmark record")
            write = time.perf_counter() - t
            t = time.perf_counter()
            report = verify(log.path, key=key)
            check_s = time.perf_counter() - t
            assert report.ok and report.records == args.records
        label = "keyed" if key else "unkeyed"
        print(
            f"audit ({label}): {args.records / write:,.0f} records/s written, "
            f"verify {args.records} records in {check_s * 1000:.0f} ms"
        )
    if args.episodes > 0:
        grounded = _episode_s(True, args.episodes)
        plain = _episode_s(False, args.episodes)
        print(
            f"reach episode, median of {args.episodes}: grounded order {grounded:.2f} s, "
            f"ungrounded {plain:.2f} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
