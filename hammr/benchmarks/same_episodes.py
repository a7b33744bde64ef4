"""Whether two evaluation runs recorded the same episodes, apart from timings.

Run::

    python -m hammr.benchmarks.same_episodes BEFORE.json AFTER.json

Both files are written by ``python -m hammr.evaluation ... --json PATH`` with the same
arguments. Each episode record is compared field by field, and each task's summary too, leaving
out what measures wall-clock time (``wall_time``, ``planning_time``, ``perception_time`` and the
summary's wall and planning medians). Simulated time (``sim_time``) is part of the behaviour and
is compared. Prints one line per difference and exits 1 if there is any, else prints how many
episodes agree and exits 0. A refactoring that claims to leave behaviour unchanged shows it so.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

__all__ = ["TIMINGS", "differences", "main"]

TIMINGS = frozenset(
    {"wall_time", "planning_time", "perception_time", "median_wall_s", "median_planning_ms"}
)
"""Fields that measure wall-clock time and so differ between any two runs."""


def _without_timings(value: object) -> object:
    if isinstance(value, Mapping):
        return {k: _without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def differences(before: Mapping[str, object], after: Mapping[str, object]) -> list[str]:
    """One sentence per difference between two evaluation payloads, timings left out.

    ``before`` and ``after`` are the JSON objects ``hammr.evaluation --json`` writes (keys
    ``summary``, ``layouts_kept``, ``episodes``). An empty list: the same episodes.
    """
    found: list[str] = []
    episodes_a = before.get("episodes")
    episodes_b = after.get("episodes")
    if not isinstance(episodes_a, list) or not isinstance(episodes_b, list):
        return ["a file has no list of episodes: write both with hammr.evaluation --json"]
    if len(episodes_a) != len(episodes_b):
        found.append(f"{len(episodes_a)} episodes before, {len(episodes_b)} after")
    for a, b in zip(episodes_a, episodes_b, strict=False):
        ra, rb = _without_timings(a), _without_timings(b)
        if not isinstance(ra, dict) or not isinstance(rb, dict):
            found.append(f"an episode record is not an object: {a!r} before, {b!r} after")
            continue
        label = f"{ra.get('task')} episode {ra.get('episode')}"
        for key in sorted(set(ra) | set(rb)):
            if ra.get(key) != rb.get(key):
                found.append(f"{label}: {key} {ra.get(key)!r} before, {rb.get(key)!r} after")
    for key in ("summary", "layouts_kept"):
        if _without_timings(before.get(key)) != _without_timings(after.get(key)):
            found.append(f"{key} differs (timings left out)")
    return found


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: compare two evaluation JSON files; exit 1 on any difference."""
    parser = argparse.ArgumentParser(
        prog="python -m hammr.benchmarks.same_episodes",
        description="Compare two evaluation runs' episode records, timings left out.",
    )
    parser.add_argument("before", type=Path, help="evaluation JSON of the first run")
    parser.add_argument("after", type=Path, help="evaluation JSON of the second run")
    args = parser.parse_args(argv)
    payloads = []
    for path in (args.before, args.after):
        try:
            payloads.append(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, ValueError) as exc:
            parser.error(f"cannot read {path} as evaluation JSON: {exc}")
    found = differences(payloads[0], payloads[1])
    for line in found:
        print(line)
    if found:
        return 1
    print(f"same episodes: {len(payloads[0].get('episodes', []))} records agree, timings aside")
    return 0


if __name__ == "__main__":
    sys.exit(main())
