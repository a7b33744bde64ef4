"""Checks that output files can be written, made before anything runs or moves.

A bad path (a missing or read-only folder, a folder where a file should be, a file that
cannot be replaced) is an InvalidInputError with one sentence, raised before the first episode or
before approval is asked, so nothing has moved when it is reported.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from hammr.errors import InvalidInputError

__all__ = ["check_output_dir", "check_output_file"]


def check_output_file(
    path: str | os.PathLike[str], what: str, *, suffixes: Sequence[str] | None = None
) -> Path:
    """``path`` as a Path when a file can be written there (its folder is made if missing).

    Args:
        path: the file to be written.
        what: what it is, for the message (``"--json"``).
        suffixes: accepted file endings (lower case, with the dot), or ``None`` for any.

    Raises:
        InvalidInputError: it cannot be written.
    """
    file = Path(path)
    if suffixes is not None and file.suffix.lower() not in suffixes:
        raise InvalidInputError(f"{what} {file}: the file must end in {' or '.join(suffixes)}.")
    if file.is_dir():
        raise InvalidInputError(f"{what} {file} is a folder; give a file name.")
    folder = file.parent
    _check_folder(folder, what, file)
    if file.exists() and not os.access(file, os.W_OK):
        raise InvalidInputError(f"{what} {file} exists and cannot be written.")
    return file


def check_output_dir(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` as a Path when files can be written in it (it is made if missing).

    Raises:
        InvalidInputError: it is a file, or it cannot be made or written.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InvalidInputError(f"{what} {folder} is a file; give a folder.")
    _check_folder(folder, what, folder)
    return folder


def _check_folder(folder: Path, what: str, shown: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InvalidInputError(
            f"{what} {shown}: cannot make folder {folder} ({reason})."
        ) from None
    try:  # a real probe: permission bits say little to root or on read-only mounts
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        raise InvalidInputError(f"{what} {shown}: folder {folder} is not writable.") from None
