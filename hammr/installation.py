"""The installation's own folder and key: where an operator keeps what an attacker of the logs
must not reach.

The state folder is ``$HAMMR_STATE_DIR``, else ``$XDG_STATE_HOME/hammr``, else
``~/.local/state/hammr``. It holds the installation key (``key``, 32 random bytes as hex, mode
0600, created once) and the anchors of the logs written there (see :mod:`hammr.audit` and
:mod:`hammr.evaluation.journal`). The attacker these defend against can write the folder a log
lives in, but not this folder: keep logs elsewhere, or accept that a writer of this folder can
forge them.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from hammr.errors import InvalidInputError

__all__ = ["STATE_ENV", "installation_key", "state_dir"]

STATE_ENV = "HAMMR_STATE_DIR"
"""Environment variable naming the state folder (overrides the XDG default)."""

_KEY_FILE = "key"
_KEY_BYTES = 32


def state_dir(*, create: bool = True) -> Path:
    """The installation's state folder (created with mode 0700 when ``create``).

    Raises:
        InvalidInputError: the folder cannot be created, or the path is not a folder.
    """
    given = os.environ.get(STATE_ENV)
    if given:
        folder = Path(given).expanduser()
    else:
        base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
        folder = Path(base).expanduser() / "hammr"
    if folder.exists() and not folder.is_dir():
        raise InvalidInputError(
            f"The hammr state folder {folder} is not a folder; remove it or set {STATE_ENV}."
        )
    if create and not folder.is_dir():
        try:
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidInputError(
                f"Cannot create the hammr state folder {folder} ({exc.strerror}); set "
                f"{STATE_ENV} to a folder you can write."
            ) from None
    return folder


def installation_key(*, create: bool = True) -> bytes | None:
    """The installation's HMAC key (32 bytes), made once and kept with mode 0600.

    Args:
        create: make the key when there is none (``False``: return ``None`` instead).

    Raises:
        InvalidInputError: the key file exists but is not a key this function wrote, or is
            readable by others (its mode must be 0600), or cannot be written.
    """
    folder = state_dir(create=create)
    path = folder / _KEY_FILE
    if not path.exists():
        if not create:
            return None
        blob = secrets.token_hex(_KEY_BYTES)
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:  # another process made it meanwhile: read theirs
            return installation_key(create=False)
        except OSError as exc:
            raise InvalidInputError(
                f"Cannot write the installation key {path} ({exc.strerror}); set {STATE_ENV} "
                "to a folder you can write."
            ) from None
        with os.fdopen(fd, "w", encoding="ascii") as f:
            f.write(blob + "\n")
        return bytes.fromhex(blob)
    mode = path.stat().st_mode & 0o777
    if mode & 0o077:
        raise InvalidInputError(
            f"The installation key {path} is readable by others (mode {mode:o}); run "
            f"`chmod 600 {path}`, or remove it to make a new one (earlier keyed logs then no "
            "longer verify)."
        )
    try:
        text = path.read_text(encoding="ascii").strip()
        key = bytes.fromhex(text)
    except (OSError, UnicodeDecodeError, ValueError):
        key = b""
    if len(key) != _KEY_BYTES:
        raise InvalidInputError(
            f"The installation key {path} is damaged (it is not {_KEY_BYTES} bytes of hex); "
            "restore it from a backup, or remove it to make a new one."
        )
    return key
