"""What the operator's command line showed: the grounded plan of the last preview of each plan.

``python -m hammr.operator.channel ... preview DIGEST`` shows the operator a grounded plan;
``... approve DIGEST`` must approve exactly that one, not one a client previewed since. Each run
of the command line is its own process, so the grounded digest it showed is kept in the
operator's state folder (:func:`hammr.installation.state_dir`, file ``channel-previews.json``,
mode 0600), keyed by the server's socket and the plan's digest, the newest
:data:`MAX_REMEMBERED` only. A file that cannot be read is treated as empty: the approval then
names no grounded plan, and the server refuses it when the plan was previewed.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from hammr.errors import InvalidInputError
from hammr.installation import state_dir

__all__ = ["MAX_REMEMBERED", "remember_preview", "seen_preview"]

MAX_REMEMBERED = 200
"""How many previews the command line remembers (the oldest are forgotten first)."""

_FILE = "channel-previews.json"


def _key(socket_path: str | os.PathLike[str], digest: str) -> str:
    return f"{os.path.realpath(socket_path)} {digest}"


def _read(path: Path) -> dict[str, str]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, str)}


def seen_preview(socket_path: str | os.PathLike[str], digest: str) -> str | None:
    """The grounded digest of the last preview of plan ``digest`` this command line showed
    for the server at ``socket_path``, or ``None``."""
    try:
        path = state_dir(create=False) / _FILE
    except InvalidInputError:  # no usable state folder: nothing was remembered
        return None
    return _read(path).get(_key(socket_path, digest))


def remember_preview(socket_path: str | os.PathLike[str], digest: str, grounded: str) -> None:
    """Keep ``grounded`` as the preview of plan ``digest`` shown for ``socket_path``."""
    folder = state_dir()
    path = folder / _FILE
    seen = _read(path)
    key = _key(socket_path, digest)
    seen.pop(key, None)
    seen[key] = grounded
    kept = dict(list(seen.items())[-MAX_REMEMBERED:])
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".previews-")  # mode 0600
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(kept, f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
