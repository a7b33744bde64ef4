"""Whether a journal's episode line could have been written by an episode of this evaluation.

A line read back is data from outside: :func:`record_from_entry` believes nothing of it that it
can check. Every field must have exactly its type (``"false"`` is not a bool, ``1`` is not
``true``, no field missing or unknown), the fields must agree with each other as
:func:`~hammr.evaluation.episode.run_episode` makes them, and the episode's variation, seed and
instruction must be those :func:`~hammr.evaluation.specs.plan_episodes` gives it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields
from pathlib import PurePath
from typing import Any

from hammr.evaluation.records import EpisodeRecord, EpisodeSpec
from hammr.plan import RiskLevel

__all__ = ["BadRecord", "claimed_key", "record_from_entry"]

_TIME_SLACK = 1e-6
"""Seconds by which stage times may exceed the episode's wall time (float rounding)."""

_RISKS = frozenset(level.name for level in RiskLevel)
_TIMES = ("wall_time", "planning_time", "perception_time", "sim_time")


class BadRecord(ValueError):
    """A line that is not an episode of this evaluation; the message says why."""


def claimed_key(entry: object) -> tuple[str, int] | None:
    """The ``(task, episode)`` a line says it holds, or ``None`` when it says none."""
    if not isinstance(entry, dict):
        return None
    task, episode = entry.get("task"), entry.get("episode")
    if type(task) is str and type(episode) is int:
        return (task, episode)
    return None


def _is_int(value: object) -> bool:
    return type(value) is int


def _is_text(value: object) -> bool:
    return type(value) is str


def _is_time(value: object) -> bool:
    return isinstance(value, (int, float)) and type(value) is not bool and _finite(value)


def _finite(value: float) -> bool:
    return math.isfinite(value) and value >= 0


_TYPES: dict[str, tuple[str, Any]] = {
    "task": ("text", _is_text),
    "episode": ("a non-negative integer", lambda v: _is_int(v) and v >= 0),
    "variation": ("a non-negative integer", lambda v: _is_int(v) and v >= 0),
    "seed": ("a non-negative integer", lambda v: _is_int(v) and v >= 0),
    "command": ("text", _is_text),
    "success": ("true or false", lambda v: type(v) is bool),
    "error": ("text or null", lambda v: v is None or _is_text(v)),
    "wall_time": ("finite seconds >= 0", _is_time),
    "planning_time": ("finite seconds >= 0", _is_time),
    "perception_time": ("finite seconds >= 0", _is_time),
    "sim_time": ("finite seconds >= 0", _is_time),
    "risk": (f"one of {sorted(_RISKS)} or null", lambda v: v is None or v in _RISKS),
    "cause": ("text or null", lambda v: v is None or (_is_text(v) and v != "")),
    "video": ("a file name or null", lambda v: v is None or (_is_text(v) and v != "")),
    "layout_draws": ("an integer >= 1 or null", lambda v: v is None or (_is_int(v) and v >= 1)),
    "executed": ("true or false", lambda v: type(v) is bool),
    "solved": ("true, false or null", lambda v: v is None or type(v) is bool),
}
assert set(_TYPES) == {f.name for f in fields(EpisodeRecord)}, "a record field is not checked"


def _fields(entry: Mapping[str, Any]) -> None:
    missing = sorted(set(_TYPES) - set(entry))
    if missing:
        raise BadRecord(f"lacks {', '.join(missing)}")
    unknown = sorted(set(entry) - set(_TYPES))
    if unknown:
        raise BadRecord(f"has fields no episode has ({', '.join(unknown)})")
    for name, (kind, ok) in _TYPES.items():
        if not ok(entry[name]):
            raise BadRecord(f"says {name} is {_show(entry[name])}, which is not {kind}")


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _agrees(r: EpisodeRecord) -> None:
    """The fields agree with each other as run_episode makes them."""
    if r.success != (r.executed and r.solved is not False):
        raise BadRecord(
            f"says success {r.success} with executed {r.executed} and solved {r.solved}: an "
            "episode succeeds exactly when its plan executed in full and it was not judged "
            "unsolved"
        )
    if r.executed and r.error is not None:
        raise BadRecord(f"says the plan executed in full, yet has the error {_show(r.error)}")
    if not r.executed and r.error is None:
        raise BadRecord("says the plan did not execute in full, yet gives no error")
    if (r.cause is None) != r.success:
        raise BadRecord(
            f"says success {r.success} with the failure cause {_show(r.cause)}: a cause is "
            "given exactly when the episode failed"
        )
    if r.risk is None and (r.executed or r.solved is not None or r.sim_time != 0):
        raise BadRecord("has no plan (risk null), yet says something was executed, scored or moved")
    stages = r.planning_time + r.perception_time
    if stages > r.wall_time + _TIME_SLACK:
        raise BadRecord(
            f"says planning and perception took {stages:g} s of an episode of {r.wall_time:g} s"
        )
    if r.video is not None and PurePath(r.video).name != f"{r.task}-{r.episode:03d}.mp4":
        raise BadRecord(f"names the video {_show(r.video)}, which is not this episode's")


def record_from_entry(
    entry: Mapping[str, Any], specs: Mapping[tuple[str, int], EpisodeSpec]
) -> EpisodeRecord:
    """The record an episode line holds, checked against this evaluation's ``specs``.

    Args:
        entry: the line's record fields (the journal's own fields, such as ``type`` and the
            chain's, removed).
        specs: this evaluation's episodes by ``(task, episode)``.

    Raises:
        BadRecord: a field is missing, unknown or of another type; fields contradict each
            other; or the episode is not one of ``specs``, or not as ``specs`` make it.
    """
    _fields(entry)
    record = EpisodeRecord(**entry)
    spec = specs.get(record.key)
    if spec is None:
        raise BadRecord(
            f"holds {record.task} episode {record.episode}, which this evaluation lacks"
        )
    if record.spec != spec:
        raise BadRecord(
            f"says {record.task} episode {record.episode} is variation {record.variation}, seed "
            f"{record.seed}, {_show(record.command)}; this evaluation makes it variation "
            f"{spec.variation}, seed {spec.seed}, {_show(spec.command)}"
        )
    _agrees(record)
    return record
