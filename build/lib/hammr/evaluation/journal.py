"""The per-episode JSONL journal: one line per finished episode, flushed as it finishes.

The first line describes the evaluation (``{"type": "config", ...}``); every further line is one
finished episode (``{"type": "episode", ...}``). ``--resume`` reads the journal back, checks it
describes the same evaluation, and runs only the episodes it lacks. A line cut short by an
interruption is ignored (that episode runs again).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from hammr.errors import InvalidInputError
from hammr.evaluation.records import EpisodeRecord

__all__ = ["Journal", "read_journal"]


def read_journal(path: str | os.PathLike[str], config: Mapping[str, Any]) -> list[EpisodeRecord]:
    """The finished episodes in the journal at ``path``, which must describe ``config``.

    A missing or empty file has none. Raises InvalidInputError when the journal was written by
    a different evaluation (other tasks, seed, episodes, options) or is not a journal.
    """
    file = Path(path)
    if not file.exists() or file.stat().st_size == 0:
        return []
    records: dict[tuple[str, int], EpisodeRecord] = {}
    with file.open("rb") as f:
        lines = f.read().split(b"\n")
    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            entry = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            if number == len(lines) or (number == len(lines) - 1 and not lines[-1]):
                continue  # the last line was cut short by an interruption
            raise InvalidInputError(f"{file}: line {number} is not JSON; not a journal.") from None
        if number == 1:
            if not isinstance(entry, dict) or entry.get("type") != "config":
                raise InvalidInputError(f"{file} is not an evaluation journal (no config line).")
            if entry.get("config") != dict(config):
                raise InvalidInputError(
                    f"{file} was written by a different evaluation ({entry.get('config')}); "
                    "resume with the same options or choose another --jsonl file."
                )
            continue
        if not isinstance(entry, dict) or entry.get("type") != "episode":
            raise InvalidInputError(f"{file}: line {number} is not an episode record.")
        try:
            record = EpisodeRecord.from_dict(entry)
        except TypeError as exc:
            raise InvalidInputError(f"{file}: line {number} is not an episode: {exc}") from None
        records[record.key] = record
    return list(records.values())


class Journal:
    """Appends episode lines to a JSONL file, each flushed to the OS as it is written.

    Args:
        path: the file.
        config: the evaluation's description (written as the first line of a new file).
        resume: keep what the file holds (its config must match; see :func:`read_journal`);
            ``False`` starts the file afresh.
    """

    def __init__(
        self, path: str | os.PathLike[str], config: Mapping[str, Any], *, resume: bool
    ) -> None:
        self.path = Path(path)
        self.config = dict(config)
        self.finished = read_journal(self.path, self.config) if resume else []
        if resume and self.finished:
            # Rewrite what finished (dropping a line cut short), then append to it.
            tmp = self.path.with_name(self.path.name + ".tmp")
            with tmp.open("w", encoding="utf-8") as f:
                for entry in self._entries(self.finished):
                    f.write(json.dumps(entry, sort_keys=True) + "\n")
            os.replace(tmp, self.path)
            self._file: IO[str] = self.path.open("a", encoding="utf-8")
        else:
            self._file = self.path.open("w", encoding="utf-8")
            self._write({"type": "config", "config": self.config})

    def _entries(self, records: list[EpisodeRecord]) -> list[dict[str, Any]]:
        return [
            {"type": "config", "config": self.config},
            *({"type": "episode", **r.to_dict()} for r in records),
        ]

    def _write(self, entry: Mapping[str, Any]) -> None:
        self._file.write(json.dumps(entry, sort_keys=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def append(self, record: EpisodeRecord) -> None:
        """Write one finished episode now."""
        self._write({"type": "episode", **record.to_dict()})

    def close(self) -> None:
        """Close the file."""
        self._file.close()
