"""The per-episode JSONL journal: one line per finished episode, flushed as it finishes.

The first line describes the evaluation (``{"type": "config", ...}``); every further line is one
finished episode (``{"type": "episode", ...}``). Each line is chained: it holds its number
(``seq``, from 1), the hash of the line before (``prev``) and the SHA-256 of its own canonical
JSON without ``hash`` and ``mac`` (``hash``); keyed (the default), it also holds ``mac``, the
HMAC-SHA256 of its hash under the installation's key (:func:`hammr.installation.
installation_key`), and after every line the journal's anchor (its number of lines and last
hash) is rewritten in the installation's state folder.

``--resume`` believes nothing it cannot check (:func:`check_journal`): a line that is not intact
(cut short, not JSON, changed, forged, out of place), every line after a break in the chain, a
line that fails the record's own checks (:mod:`hammr.evaluation.validate`) and every line of an
episode held by two lines is reported and not counted; those episodes run again. A journal
cut at its end, or replaced by another, is seen against the anchor.

The chain's mechanics (canonical form, hashing, HMAC, strict reading of a line) are
:mod:`hammr.chain`'s and the anchor file is :mod:`hammr.anchor`'s, shared with the audit log.
"""

from __future__ import annotations

import fcntl
import os
import secrets
import stat
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from hammr.anchor import JOURNAL, Anchor, log_name
from hammr.chain import GENESIS, SPACED_ASCII, loads_strict, mac_matches, seal
from hammr.errors import InvalidInputError
from hammr.evaluation.records import EpisodeRecord, EpisodeSpec
from hammr.evaluation.validate import BadRecord, claimed_key, record_from_entry
from hammr.regular_file import NotRegularFile, file_kind, open_regular
from hammr.shutdown import deferred

__all__ = [
    "MAX_LINE_BYTES",
    "Journal",
    "JournalCheck",
    "anchor_path",
    "check_journal",
    "read_journal",
]

MAX_LINE_BYTES = 64 * 1024
"""A longer line is not an episode (a real one is well under a kilobyte)."""

MAX_PROBLEMS = 100
"""At most this many problems are kept and told; the rest are counted."""

_CHAIN = ("seq", "prev", "hash", "mac")
_CONFIG_KEYS = frozenset({"type", "config", "journal"})
_CONFIG_START = b'{"config": '


_FORM = SPACED_ASCII
"""The one text of a line: sorted keys, JSON's default separators, ASCII (:mod:`hammr.chain`)."""


def anchor_path(path: str | os.PathLike[str]) -> Path:
    """Where the anchor of the journal at ``path`` is kept: a file in the state folder's
    ``journals`` folder, named by the hash of the journal's absolute path (a link in the
    journal's place is not followed: see :mod:`hammr.anchor`)."""
    return JOURNAL.path(path)


@dataclass
class JournalCheck:
    """What :func:`check_journal` found.

    Attributes:
        records: the episodes it believes, in the journal's order.
        problems: one sentence per line it does not believe (``"line 7: ...; re-running
            reach_target episode 3"``) and per doubt about the whole journal.
        intact: every line is believed and the file ends at a line's end: the journal can be
            appended to as it is.
        lines: how many lines from the first are intact in the chain (the config line counted).
        head: ``hash`` of the last of those lines.
        journal: the journal's own random name (from its config line), or ``None``.
    """

    records: list[EpisodeRecord] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    intact: bool = True
    lines: int = 0
    head: str = GENESIS
    journal: str | None = None
    _untold: int = field(default=0, init=False, repr=False)

    def tell(self, problem: str) -> None:
        """Keep ``problem`` (the first :data:`MAX_PROBLEMS`; the rest are counted)."""
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(problem)
        else:
            self._untold += 1

    def close(self) -> None:
        """Say how many problems were not kept."""
        if self._untold:
            self.problems.append(f"... and {self._untold} more lines are not believed.")
            self._untold = 0


@dataclass
class _Line:
    number: int
    entry: dict[str, Any] | None
    problem: str | None = None  # what breaks the chain here


def _not_regular(file: Path, kind: str) -> InvalidInputError:
    return InvalidInputError(
        f"The journal {file} is {kind}, not a regular file; nothing was read or written. Move "
        "it aside (restore the journal from a copy to resume it), or choose another --jsonl file."
    )


def _size(file: Path) -> int | None:
    """The journal's length in bytes, ``None`` when there is none; refused, never opened,
    when it is no regular file (a named pipe would block whoever opens it)."""
    try:
        found = os.stat(file)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(found.st_mode):
        raise _not_regular(file, file_kind(found.st_mode))
    return found.st_size


def _read_lines(file: Path) -> Iterator[tuple[bytes | None, bool]]:
    """Each line's bytes (``None``: longer than :data:`MAX_LINE_BYTES`) and whether it ended."""
    try:
        fd = open_regular(file, follow=True)
    except NotRegularFile as exc:
        raise _not_regular(file, exc.kind) from None
    with os.fdopen(fd, "rb") as f:
        while True:
            raw = f.readline(MAX_LINE_BYTES + 1)
            if not raw:
                return
            ended = raw.endswith(b"\n")
            if len(raw) > MAX_LINE_BYTES and not ended:
                while raw and not raw.endswith(b"\n"):  # skip the rest of it, a piece at a time
                    raw = f.readline(MAX_LINE_BYTES)
                yield None, bool(raw)
                continue
            yield (raw[:-1] if ended else raw), ended


def _chain_problem(
    entry: dict[str, Any], raw: bytes, number: int, prev: str, key: bytes | None
) -> str | None:
    """What breaks the chain at this line, or ``None``."""
    if not all(name in entry for name in _CHAIN[:3]):
        return (
            "has no place in a chain (no seq, prev and hash): it was not written by this "
            "journal, or was written by an older hammr"
        )
    if entry["seq"] != number or type(entry["seq"]) is not int:
        return (
            f"is numbered {_show(entry['seq'])} where line {number} should be: lines were deleted, "
            "inserted or reordered"
        )
    if _FORM.encode(entry) != raw:
        return "is not in the journal's own form: it was rewritten"
    if entry["hash"] != _FORM.hash(entry):
        return "was changed (its hash does not match it)"
    if entry["prev"] != prev:
        return f"does not follow line {number - 1}: a line before it was changed or replaced"
    if key is not None:
        if "mac" not in entry:
            return "has no HMAC: it was not written with this installation's key"
        if not mac_matches(key, entry["hash"], entry["mac"]):
            return "has an HMAC that does not match this installation's key: it was forged"
    return None


def _parse(file: Path, key: bytes | None) -> tuple[list[_Line], int | None]:
    """Every line, and the number of the first line at which the chain breaks (or ``None``)."""
    lines: list[_Line] = []
    prev, broken = GENESIS, None
    for number, (raw, ended) in enumerate(_read_lines(file), start=1):
        if raw is None:
            lines.append(_Line(number, None, f"is longer than {MAX_LINE_BYTES} bytes"))
        else:
            value, problem = loads_strict(raw)
            entry = value if isinstance(value, dict) else None
            if problem is None and entry is None:
                problem = "is not a JSON object"
            if not ended:
                problem = "was cut short (the journal ends inside it)"
            elif problem is None and entry is not None:
                try:
                    problem = _chain_problem(entry, raw, number, prev, key)
                except (ValueError, TypeError, RecursionError):
                    problem = "cannot be written back as it reads (it was not written here)"
            lines.append(_Line(number, entry, problem))
        line = lines[-1]
        if broken is None and line.problem is not None:
            broken = number
        if broken is None and line.entry is not None:
            prev = line.entry["hash"]
    return lines, broken


def _specs_from(config: Mapping[str, Any]) -> list[EpisodeSpec]:
    from hammr.evaluation.specs import plan_episodes

    try:
        return plan_episodes(
            config.get("tasks"),
            episodes=config.get("episodes"),  # type: ignore[arg-type]
            seed=config.get("seed"),  # type: ignore[arg-type]
            variation=config.get("variation"),
        )
    except InvalidInputError as exc:
        raise InvalidInputError(f"The journal's evaluation cannot be planned: {exc}") from None


def _check_config(file: Path, lines: list[_Line], config: Mapping[str, Any]) -> str | None:
    """Refuse a file that is not a journal of this evaluation; its random name, if it has one."""
    first = lines[0].entry
    if first is None or first.get("type") != "config" or "config" not in first:
        raise InvalidInputError(
            f"{file} is not an evaluation journal (its first line describes no evaluation); "
            "choose another --jsonl file."
        )
    if not isinstance(first["config"], dict) or not _same(first["config"], config):
        raise InvalidInputError(
            f"{file} was written by a different evaluation ({_show(first['config'])}); resume "
            "with the same options or choose another --jsonl file."
        )
    name = first.get("journal")
    return name if type(name) is str else None


def _same(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """The same JSON, types included (``1`` is not ``true``, ``2.0`` is not ``2``)."""
    try:
        return _FORM.text(a) == _FORM.text(b)
    except (ValueError, TypeError, RecursionError):
        return False


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 300 else text[:297] + "..."


def _read_anchor(file: Path, key: bytes) -> tuple[Anchor | None, str | None]:
    """The journal's anchor, signed with ``key``; or ``None`` and why there is none usable."""
    where = JOURNAL.path(file)
    anchor, problem = JOURNAL.read(where)
    if anchor is None:
        return None, problem
    if anchor.name != log_name(file):
        return None, f"its anchor {where} is another journal's ({_show(anchor.name)})"
    if not JOURNAL.signed_by(anchor, key):
        return None, f"its anchor {where} does not match this installation's key"
    return anchor, None


def _against_anchor(
    file: Path, lines: list[_Line], broken: int | None, key: bytes, check: JournalCheck
) -> int | None:
    """Check the intact chain against the anchor in the state folder; the break, maybe earlier."""
    anchor, problem = _read_anchor(file, key)
    intact = (broken - 1) if broken is not None else len(lines)
    if anchor is None:
        why = problem or "the state folder holds no anchor for this journal (was it moved?)"
        check.tell(f"{why}: a cut end cannot be ruled out; the lines are believed on their HMACs.")
        return broken
    if anchor.records > intact:
        if broken is None:
            check.tell(
                f"the journal ends at line {intact}, but its anchor in the state folder records "
                f"{anchor.records} lines: lines were cut from its end; their episodes run again."
            )
        return broken
    at = anchor.records
    head = GENESIS if at == 0 else lines[at - 1].entry["hash"]  # type: ignore[index]
    if head != anchor.head:
        check.tell(
            f"the journal is not the one last written at {file}: its line {at} is not the line "
            "its anchor in the state folder records (it was replaced); no line of it is believed."
        )
        return 1
    return broken


def check_journal(
    path: str | os.PathLike[str],
    config: Mapping[str, Any],
    *,
    specs: Sequence[EpisodeSpec] | None = None,
    key: bytes | None,
) -> JournalCheck:
    """Read the journal at ``path`` back and believe only what can be checked.

    Args:
        path: the journal.
        config: the evaluation's description; the journal must describe the same.
        specs: the evaluation's episodes (``None``: planned from ``config`` by
            :func:`hammr.evaluation.specs.plan_episodes`).
        key: the installation's key (each line's HMAC is checked and the chain against the
            anchor in the state folder), or ``None``: unkeyed, the chain and the records' own
            checks only, which find damage but not a forger who rewrites the whole chain.

    Returns:
        A :class:`JournalCheck`: the believed records and a sentence per line not believed.
        A missing or empty file holds none; when its anchor records lines (with ``key``), it
        was emptied or removed, and that is told.

    Raises:
        InvalidInputError: the file is not an evaluation journal, was written by a different
            evaluation (other tasks, seed, episodes, options), is no regular file (a
            directory, a named pipe: refused without blocking), or cannot be read.
    """
    file = Path(path)
    check = JournalCheck()
    try:
        if not _size(file):
            if key is not None:
                _emptied(file, key, check)
            return check
        lines, broken = _parse(file, key)
    except OSError as exc:
        raise InvalidInputError(f"The journal {file} cannot be read ({exc.strerror}).") from None
    if len(lines) == 1 and lines[0].problem and lines[0].problem.startswith("was cut short"):
        with file.open("rb") as f:
            start = f.read(len(_CONFIG_START))
        if _CONFIG_START.startswith(start):
            check.intact = False  # cut inside its first line: nothing finished
            return check
    check.journal = _check_config(file, lines, config)
    first = lines[0]
    if broken != 1 and (set(first.entry or ()) - set(_CHAIN) != _CONFIG_KEYS or not check.journal):
        first.problem, broken = "is not a config line as the journal writes one", 1
    if key is not None and broken != 1:
        broken = _against_anchor(file, lines, broken, key, check)
    if broken == 1 and lines[0].problem is not None:
        check.tell(f"line 1: {lines[0].problem}; no line of the journal is believed.")
    by_key = {s.key: s for s in (_specs_from(config) if specs is None else specs)}
    claims: dict[tuple[str, int], list[int]] = {}
    for line in lines[1:]:
        claimed = claimed_key(line.entry)
        if claimed is not None:
            claims.setdefault(claimed, []).append(line.number)
    believed: list[EpisodeRecord] = []
    for line in lines[1:]:
        claimed = claimed_key(line.entry)
        record, problem = _episode(line, broken, by_key)
        if record is not None and claimed is not None and len(claims[claimed]) > 1:
            numbers = ", ".join(str(n) for n in claims[claimed])
            record, problem = None, f"is one of {len(claims[claimed])} lines for one episode "
            problem += f"(lines {numbers})"
        if record is not None:
            believed.append(record)
            continue
        if claimed is not None and claimed in by_key:
            action = f"re-running {claimed[0]} episode {claimed[1]}"
        elif claimed is not None:
            action = "not counted (this evaluation has no such episode)"
        else:
            action = "not counted (every episode the journal lacks runs again)"
        check.tell(f"line {line.number}: {problem}; {action}.")
    check.records = believed
    check.intact = broken is None and len(believed) == len(lines) - 1
    check.lines = len(lines) if broken is None else broken - 1
    if check.lines:
        check.head = lines[check.lines - 1].entry["hash"]  # type: ignore[index]
    check.close()
    return check


def _emptied(file: Path, key: bytes, check: JournalCheck) -> None:
    """Tell of a journal that is empty or missing although its anchor records lines."""
    anchor, problem = _read_anchor(file, key)
    how = (
        "every episode runs again, and the journal and its anchor start afresh. To start "
        "afresh on purpose, run without --resume (or remove the journal's anchor "
        f"{anchor_path(file)})."
    )
    if anchor is not None and anchor.records:
        check.tell(
            f"the journal at {file} was emptied or removed: its anchor in "
            f"{anchor_path(file).parent} records {anchor.records} lines; {how}"
        )
    elif problem is not None:
        check.tell(f"the journal at {file} is empty or missing, and {problem}; {how}")


def _record_fields(entry: Mapping[str, Any] | None) -> dict[str, Any]:
    assert entry is not None
    return {k: v for k, v in entry.items() if k not in ("type", *_CHAIN)}


def _episode(
    line: _Line, broken: int | None, specs: Mapping[tuple[str, int], EpisodeSpec]
) -> tuple[EpisodeRecord | None, str]:
    """The record an episode line holds, or ``None`` and why it is not believed (duplicates
    apart)."""
    if broken is not None and line.number >= broken:
        if line.number == broken and line.problem is not None:
            return None, line.problem
        return None, f"comes after the break in the journal's chain at line {broken}"
    entry = line.entry
    assert entry is not None
    if entry.get("type") != "episode":
        return None, f"is a {_show(entry.get('type'))} line where an episode line should be"
    try:
        return record_from_entry(_record_fields(entry), specs), ""
    except BadRecord as exc:
        return None, str(exc)


def read_journal(
    path: str | os.PathLike[str],
    config: Mapping[str, Any],
    *,
    specs: Sequence[EpisodeSpec] | None = None,
    keyed: bool = True,
) -> list[EpisodeRecord]:
    """The finished episodes in the journal at ``path`` that :func:`check_journal` believes.

    ``keyed``: check the lines with the installation's key (made if there is none yet).

    Raises:
        InvalidInputError: as :func:`check_journal`, or the installation's key is unusable.
    """
    return check_journal(path, config, specs=specs, key=_installation_key(keyed)).records


def _installation_key(keyed: bool) -> bytes | None:
    if not keyed:
        return None
    from hammr.installation import installation_key

    return installation_key(create=True)


def _lock(fd: int, file: Path) -> None:
    """Take the journal's exclusive lock on ``fd`` at once, or refuse."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise InvalidInputError(
            f"Another evaluation is writing the journal {file} (it holds the journal's lock); "
            "nothing was written. Wait for it to finish (then --resume continues from it), or "
            "choose another --jsonl file."
        ) from None


def _open_locked(file: Path) -> int:
    """The journal at ``file`` opened for reading and appending (made empty if absent), and
    locked for this writer alone until it is closed.

    Raises:
        InvalidInputError: it is no regular file, cannot be opened, another writer holds its
            lock, or it was replaced by another file while it was being locked.
    """
    try:
        fd = open_regular(file, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644, follow=True)
    except NotRegularFile as exc:
        raise _not_regular(file, exc.kind) from None
    try:
        _lock(fd, file)
        mine, there = os.fstat(fd), os.stat(file)
        if (mine.st_dev, mine.st_ino) != (there.st_dev, there.st_ino):
            raise InvalidInputError(
                f"The journal {file} was replaced while this evaluation opened it (another "
                "evaluation rewrote it); nothing was written. Run again, or choose another "
                "--jsonl file."
            )
    except BaseException:
        os.close(fd)
        raise
    return fd


class Journal:
    """Appends chained episode lines to a JSONL file, each flushed to disk as it is written.

    The journal is locked (``fcntl.flock``, exclusive) from the moment it is opened, before it
    is read back, until :meth:`close`: a second evaluation writing the same journal is
    refused at once, with a sentence naming the other writer's lock, instead of interleaving
    its lines. A rewrite on resume keeps the lock: the new file is locked before it is
    renamed into the journal's place.

    Args:
        path: the file.
        config: the evaluation's description (written as the first line of a new file).
        resume: keep what the file holds that :func:`check_journal` believes (``finished``)
            and say what it does not (``problems``); ``False`` starts the file afresh.
        specs: the evaluation's episodes (``None``: planned from ``config``).
        keyed: key every line with the installation's key (made if there is none yet) and
            keep the anchor in the state folder; ``False``: the chain alone.

    Raises:
        InvalidInputError: see :func:`check_journal`; or the state folder or its key is
            unusable, the file cannot be written, or another evaluation holds its lock.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        config: Mapping[str, Any],
        *,
        resume: bool,
        specs: Sequence[EpisodeSpec] | None = None,
        keyed: bool = True,
    ) -> None:
        self.path = Path(path)
        self.config = dict(config)
        self._key = _installation_key(keyed)
        self._anchor = None if self._key is None else JOURNAL.path(self.path, create=True)
        try:
            fd = _open_locked(self.path)
        except OSError as exc:
            raise InvalidInputError(
                f"The journal {self.path} cannot be opened ({exc.strerror}); choose another "
                "--jsonl file."
            ) from None
        self._file: IO[str] = os.fdopen(fd, "a", encoding="utf-8")
        try:
            self._start(resume, specs)
        except BaseException:
            self._file.close()  # and the lock with it
            raise

    def _start(self, resume: bool, specs: Sequence[EpisodeSpec] | None) -> None:
        """Read the locked journal back (``resume``) and continue it, or start it afresh."""
        check = (
            check_journal(self.path, self.config, specs=specs, key=self._key)
            if resume
            else JournalCheck()
        )
        self.finished: list[EpisodeRecord] = check.records
        self.problems: list[str] = check.problems
        self._seq, self._head = 0, GENESIS
        try:
            if resume and check.intact and check.lines:
                self._seq, self._head = check.lines, check.head
            elif resume and check.records:
                self._rewrite(check.records)
            else:
                self._file.flush()
                os.ftruncate(self._file.fileno(), 0)  # under the lock, never before it
                self._write(self._config_entry())
        except OSError as exc:
            raise InvalidInputError(
                f"The journal {self.path} cannot be written ({exc.strerror}); choose another "
                "--jsonl file."
            ) from None

    def _config_entry(self) -> dict[str, Any]:
        return {"type": "config", "config": self.config, "journal": secrets.token_hex(16)}

    def _rewrite(self, records: list[EpisodeRecord]) -> None:
        """Start a new chain holding only ``records``, then append to it; the new file is
        locked before it takes the journal's place, so the lock is never let go."""
        tmp = self.path.with_name(f".{self.path.name}.{secrets.token_hex(6)}.tmp")
        fd = os.open(tmp, os.O_RDWR | os.O_APPEND | os.O_CREAT | os.O_EXCL, 0o644)
        old, self._file = self._file, os.fdopen(fd, "a", encoding="utf-8")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # a new file of its own: nobody else holds it
            for entry in (self._config_entry(), *(self._episode(r) for r in records)):
                self._write(entry, anchor=False)
            os.replace(tmp, self.path)
        except BaseException:
            self._file.close()
            self._file = old
            tmp.unlink(missing_ok=True)
            raise
        old.close()
        self._write_anchor()

    @staticmethod
    def _episode(record: EpisodeRecord) -> dict[str, Any]:
        return {"type": "episode", **record.to_dict()}

    def _write(self, entry: Mapping[str, Any], *, anchor: bool = True) -> None:
        line = seal({**entry, "seq": self._seq + 1, "prev": self._head}, _FORM, self._key)
        with deferred():  # a line and its anchor are written whole, or not at all
            self._file.write(_FORM.text(line) + "\n")
            self._file.flush()
            os.fsync(self._file.fileno())
            self._seq, self._head = line["seq"], line["hash"]
            if anchor:
                self._write_anchor()

    def _write_anchor(self) -> None:
        if self._anchor is not None:
            JOURNAL.write(self._anchor, JOURNAL.make(self.path, self._seq, self._head, self._key))

    def append(self, record: EpisodeRecord) -> None:
        """Write one finished episode now (and the anchor after it).

        Raises:
            InvalidInputError: the journal or its anchor cannot be written.
        """
        try:
            self._write(self._episode(record))
        except OSError as exc:
            raise InvalidInputError(
                f"The journal {self.path} or its anchor cannot be written ({exc.strerror})."
            ) from None

    def close(self) -> None:
        """Close the file."""
        self._file.close()
