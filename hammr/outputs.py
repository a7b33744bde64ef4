"""Checks that output files can be written, made before anything runs or moves.

A bad path (a missing or read-only folder, a folder where a file should be, a file that
cannot be replaced) is an InvalidInputError with one sentence, raised before the first episode or
before approval is asked, so nothing has moved when it is reported. Missing folders are never
made on the way: a mistyped ``--video /tmp/vidoes/x.mp4`` is refused, not written somewhere new.
An output folder (``--videos DIR``) may itself be new, but the folder it goes into must exist.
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
    """``path`` as a Path when a file can be written there (in a folder that exists).

    Args:
        path: the file to be written.
        what: what it is, for the message (``"--json"``).
        suffixes: accepted file endings (lower case, with the dot), or ``None`` for any.

    Raises:
        InvalidInputError: it cannot be written, or its folder does not exist.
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
    """``path`` as a Path when files can be written in it: an existing folder, or a new one
    (made here) in a folder that exists.

    Raises:
        InvalidInputError: it is a file, the folder it would go into does not exist, or it
            cannot be made or written.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InvalidInputError(f"{what} {folder} is a file; give a folder.")
    if not folder.exists():
        _check_folder(folder.parent, what, folder)
        try:
            folder.mkdir()
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise InvalidInputError(
                f"{what} {folder}: cannot make folder {folder} ({reason})."
            ) from None
    _check_folder(folder, what, folder)
    return folder


def _check_folder(folder: Path, what: str, shown: Path) -> None:
    if not folder.is_dir():
        raise InvalidInputError(
            f"{what} {shown}: folder {folder} does not exist; make it first or give another path."
        )
    try:  # a real probe: permission bits say little to root or on read-only mounts
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        raise InvalidInputError(f"{what} {shown}: folder {folder} is not writable.") from None
