"""Opening a file that someone else may have replaced, without ever blocking on it.

A log, its head file, its anchor and the evaluation journal live in folders that whoever
attacks them can write: in a file's place they can put a named pipe (opening it blocks until
someone opens the other end), a directory, a device or a link to one. :func:`open_regular`
opens with ``O_NONBLOCK`` (so a pipe opens at once, or fails), then checks with ``fstat`` on
the open descriptor (not on the name, which can change in between) that what was opened is a
regular file; anything else is closed again and refused with :class:`NotRegularFile`.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["NotRegularFile", "file_kind", "open_regular"]


class NotRegularFile(OSError):
    """What is at a path is not a regular file (a directory, a named pipe, a device, ...).

    Attributes:
        kind: what it is, in words (``"a named pipe"``).
    """

    def __init__(self, where: str | os.PathLike[str], kind: str) -> None:
        super().__init__(f"{where} is {kind}, not a regular file")
        self.where = Path(where)
        self.kind = kind


def file_kind(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words (``"a regular file"``, ...)."""
    for test, words in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISLNK, "a symbolic link"),
    ):
        if test(mode):
            return words
    return "not a file of a known kind"


def open_regular(
    where: str | os.PathLike[str], flags: int = os.O_RDONLY, mode: int = 0o644, *, follow: bool
) -> int:
    """A blocking descriptor of the regular file at ``where``, opened with ``flags``.

    Args:
        where: the path.
        flags: ``os.open`` flags (``O_NONBLOCK`` and ``O_CLOEXEC`` are added; ``O_TRUNC`` is
            refused: truncate after the check, and after any lock, with ``os.ftruncate``).
        mode: the permissions of a file ``O_CREAT`` makes.
        follow: follow a symbolic link at ``where`` (``False``: a link is refused, as a small
            file hammr replaces by renaming is never one).

    Raises:
        NotRegularFile: ``where`` is a directory, a pipe, a device or (``follow=False``) a link.
        OSError: it cannot be opened (missing, no permission, a loop of links, ...).
    """
    if flags & os.O_TRUNC:
        raise ValueError("open_regular never truncates before it has checked the file.")
    extra = os.O_NONBLOCK | os.O_CLOEXEC | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(where, flags | extra, mode)
    except OSError as exc:
        try:
            found = os.stat(where) if follow else os.lstat(where)
        except OSError:
            raise exc from None
        if not stat.S_ISREG(found.st_mode):
            raise NotRegularFile(where, file_kind(found.st_mode)) from None
        raise
    try:
        found = os.fstat(fd)
        if not stat.S_ISREG(found.st_mode):
            raise NotRegularFile(where, file_kind(found.st_mode))
        os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return fd
