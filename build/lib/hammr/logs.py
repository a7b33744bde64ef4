"""hammr's logging: every module logs to ``logging.getLogger(__name__)`` under ``"hammr"``.

The library is quiet by default (a ``NullHandler`` on the ``"hammr"`` logger, as the logging
HOWTO advises for libraries); an application turns it on with the standard ``logging`` calls or
with :func:`enable_logging` (what ``hammr ... -v`` does).
"""

from __future__ import annotations

import logging

__all__ = ["enable_logging", "logger"]

logger = logging.getLogger("hammr")
"""The root of hammr's loggers."""


def enable_logging(level: int = logging.INFO) -> None:
    """Send hammr's log records of ``level`` and above to stderr (once; idempotent)."""
    logger.setLevel(level)
    if not any(getattr(h, "_hammr", False) for h in logger.handlers):
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        handler._hammr = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
