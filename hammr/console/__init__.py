"""The operator's console in the browser (``hammr serve``, extra ``hammr[console]``).

:func:`~hammr.console.server.build_console` makes a :class:`~hammr.console.session.Console` on
the shared operator core (:mod:`hammr.operator`); :func:`~hammr.console.app.build_app` serves
it, guarded by :class:`~hammr.console.guard.AccessGuard` (token, Host, Origin).
"""

from hammr.console.guard import AccessGuard, check_bind
from hammr.console.live import LiveView
from hammr.console.session import ConflictError, Console, WatchedAudit

__all__ = ["AccessGuard", "ConflictError", "Console", "LiveView", "WatchedAudit", "check_bind"]
