"""``hammr serve``: the console for one robot (the simulated one by default) over HTTP.

It binds to loopback unless ``--allow-remote`` is given, prints the address with a random
access token, and serves until interrupted; the audit log is kept in ``--audit`` (default: a
new file in the state folder's ``audit`` folder), keyed with the installation's key unless
``HAMMR_AUDIT_KEY`` or ``--audit-unkeyed`` says otherwise (see :mod:`hammr.server_audit`).
SIGTERM, SIGHUP, SIGQUIT, SIGUSR1 and SIGUSR2 end it as Ctrl-C does (the arm stopped, the
operator closed, one line on stderr, whatever further signal comes; exit status 0 after
SIGTERM or SIGHUP, 130 after Ctrl-C, 128 + the number after the others):
:mod:`hammr.operator.shutdown`.
"""

from __future__ import annotations

import argparse
import getpass
import importlib.util
import sys
from collections.abc import Sequence
from pathlib import Path

from hammr.console.guard import AccessGuard, check_bind
from hammr.console.live import LiveView
from hammr.console.session import Console, WatchedAudit
from hammr.errors import HammrError, InvalidInputError
from hammr.server_audit import AuditKey, note_key, open_server_audit

__all__ = [
    "DESCRIPTION",
    "add_arguments",
    "build_console",
    "console_audit",
    "main",
    "run_from_args",
]


def console_audit(
    audit_path: str | Path | None, *, unkeyed: bool = False
) -> tuple[WatchedAudit, AuditKey]:
    """The console's audit log and its key: ``audit_path`` (``None``: a new file in the state
    folder's ``audit`` folder), keyed with ``HAMMR_AUDIT_KEY`` or else the installation's key,
    unless ``unkeyed`` (see :func:`hammr.server_audit.open_server_audit`)."""
    return open_server_audit(audit_path, server="console", unkeyed=unkeyed, factory=WatchedAudit)


def build_console(
    audit_path: str | Path | None,
    *,
    audit_unkeyed: bool = False,
    backend: object | None = None,
    operator_name: str | None = None,
    pace: float | None = 1.0,
    fps: float = 12.0,
    seed: int | None = 0,
    width: int = 640,
    height: int = 480,
    task: str | None = "pick_and_lift",
) -> Console:
    """A console on a new operator core (and a new simulated robot unless ``backend``), with
    its audit log from :func:`console_audit` (keyed by default; ``audit_unkeyed`` is recorded)."""
    from hammr.backend import Scorer
    from hammr.operator import Operator

    audit, key = console_audit(audit_path, unkeyed=audit_unkeyed)
    if backend is None:
        from hammr.sim import MujocoBackend

        backend = MujocoBackend(width=width, height=height)
    operator = Operator(
        backend,  # type: ignore[arg-type]
        audit=audit,
        scorer=backend if isinstance(backend, Scorer) else None,
    )
    note_key(audit, key, server="console")
    console = Console(
        operator,
        backend,
        LiveView(fps=fps, pace=pace),
        operator_name=operator_name or getpass.getuser(),
        seed=seed,
    )
    if task is not None:
        console.load(task)
    return console


DESCRIPTION = (
    "Serve the operator's console in the browser for one robot (the simulated one): plan, look, "
    "edit, approve or reject, watch live and stop. Binds to loopback and prints the address "
    "with a random access token."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``hammr serve``."""
    parser.add_argument("--host", default="127.0.0.1", help="bind address (default: loopback)")
    parser.add_argument("--port", type=int, default=8765, help="port (default: 8765)")
    parser.add_argument(
        "--allow-remote", action="store_true", help="allow a non-loopback --host (explicit)"
    )
    parser.add_argument("--operator", default=None, help="default approver name (your login)")
    parser.add_argument(
        "--audit",
        default=None,
        help="audit log JSONL file (appended to; default: a new file in the state folder)",
    )
    parser.add_argument(
        "--audit-unkeyed",
        action="store_true",
        help="write the audit log without an HMAC (recorded in the log; default: keyed with "
        "HAMMR_AUDIT_KEY, else the installation key)",
    )
    parser.add_argument(
        "--pace",
        type=float,
        default=1.0,
        help="simulated seconds per wall second (1: real time; 0: unpaced)",
    )
    parser.add_argument("--fps", type=float, default=12.0, help="live frames per second at most")
    parser.add_argument("--seed", type=int, default=0, help="episode seed of the scenes")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the console until interrupted; returns the exit status."""
    parser = argparse.ArgumentParser(prog="hammr serve", description=DESCRIPTION)
    add_arguments(parser)
    try:
        return run_from_args(parser.parse_args(argv))
    except HammrError as exc:
        print(f"hammr serve: {exc}", file=sys.stderr)
        return 2


def run_from_args(args: argparse.Namespace) -> int:
    """``hammr serve`` with parsed options (HammrError for bad ones)."""
    return _serve(args)


def _serve(args: argparse.Namespace) -> int:
    if importlib.util.find_spec("uvicorn") is None:
        raise InvalidInputError(
            "hammr serve needs the console extra: pip install 'hammr[console]'."
        )
    from hammr.console.app import build_app
    from hammr.operator.shutdown import Shutdown, serve_http

    check_bind(args.host, args.allow_remote)
    if not 1 <= args.port <= 65535:
        raise InvalidInputError(f"--port must be 1 to 65535, got {args.port}.")
    console = build_console(
        args.audit,
        audit_unkeyed=args.audit_unkeyed,
        operator_name=args.operator,
        pace=None if args.pace == 0 else args.pace,
        fps=args.fps,
        seed=args.seed,
    )
    guard = AccessGuard(args.host, args.port)
    print(f"hammr serve: {_audit_line(console)}", file=sys.stderr, flush=True)
    print(f"hammr serve: open {guard.url(args.host, args.port)}", flush=True)
    with Shutdown(ends_process=True) as ending:
        try:
            serve_http(build_app(console, guard), args.host, args.port, ending)
        except KeyboardInterrupt:  # a signal before serving began
            ending.interrupted()
        finally:
            ending.hold()  # the clean-up runs to its end, whatever signal comes now
            console.close()  # stops the arm, closes the operator core once
        if ending.name is not None:
            print(
                f"hammr serve: {ending.name}: the arm was stopped and the console closed "
                f"(audit log {console.audit.path}).",
                file=sys.stderr,
                flush=True,
            )
    return ending.exit_status


def _audit_line(console: Console) -> str:
    """The operator's line about the audit log: its path, key and anchor."""
    log = console.audit
    keyed = "keyed" if log.keyed else "UNKEYED (--audit-unkeyed)"
    anchor = "not anchored" if log.anchor_path is None else f"anchored in {log.anchor_path.parent}"
    return f"audit log {log.path} ({keyed}, {anchor})"
