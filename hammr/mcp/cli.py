"""``python -m hammr.mcp``: serve a robot over MCP (stdio, or streamable HTTP on loopback).

Everything for the operator (the audit log's path, the HTTP address and token, approval
prompts with ``--approve tty``) goes to standard error or the terminal: standard output is the
MCP channel on stdio.
"""

from __future__ import annotations

import argparse
import getpass
import importlib
import secrets
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hammr.errors import HammrError, InvalidInputError

if TYPE_CHECKING:
    from hammr.audit import AuditLog
    from hammr.operator import Operator
    from hammr.operator.shutdown import Shutdown
    from hammr.server_audit import AuditKey

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m hammr.mcp",
        description="Serve a robot over the Model Context Protocol; the operator approves at "
        "the server, never a client.",
    )
    p.add_argument(
        "--backend",
        default="hammr.sim:MujocoBackend",
        help="module:factory returning the RobotBackend to serve (default: the simulator)",
    )
    p.add_argument("--http", action="store_true", help="streamable HTTP instead of stdio")
    p.add_argument("--host", default="127.0.0.1", help="loopback address for --http")
    p.add_argument("--port", type=int, default=8765, help="port for --http")
    p.add_argument("--token", help="bearer token for --http (default: a random one, printed)")
    p.add_argument(
        "--audit", help="audit log file (default: a new file in the state folder's audit folder)"
    )
    p.add_argument(
        "--audit-unkeyed",
        action="store_true",
        help="write the audit log without an HMAC (recorded in the log; default: keyed with "
        "HAMMR_AUDIT_KEY, else the installation key)",
    )
    p.add_argument("--operator", default=None, help="the operator's name (default: the user)")
    p.add_argument(
        "--approve",
        choices=("none", "tty"),
        default="none",
        help="tty: ask the operator on this terminal when a plan is executed; none: plans wait "
        "for a console's approval (default)",
    )
    p.add_argument("--approver", help="module:factory returning the operator's approval callback")
    p.add_argument(
        "--operator-socket",
        metavar="PATH",
        help="listen for the operator's decisions on this Unix socket (python -m "
        "hammr.operator.channel --socket PATH pending | approve DIGEST | ...)",
    )
    p.add_argument(
        "--manual",
        metavar="X0:X1,Y0:Y1,Z0:Z1",
        help="open a manual session at start: raw moves inside these bounds (base frame, m)",
    )
    p.add_argument("--speed-cap", type=float, default=0.1, help="manual session speed cap, m/s")
    p.add_argument("--manual-duration", type=float, help="manual session length, s")
    p.add_argument(
        "--ungated",
        action="store_true",
        help="trusted set-ups only: run plans and raw moves with no operator approval "
        "(written into the audit log)",
    )
    p.add_argument(
        "--scoring",
        action="store_true",
        help="evaluation set-ups: offer a task_success tool (reveals the simulator's truth)",
    )
    return p


def _load(spec: str, what: str) -> Any:
    module, _, name = spec.partition(":")
    if not module or not name:
        raise InvalidInputError(f"{what} must read module:factory, got {spec!r}.")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise InvalidInputError(f"Cannot load {what} {spec!r}: {exc}") from exc
    return factory()


def audit_log(given: str | None, *, unkeyed: bool = False) -> tuple[AuditLog, AuditKey]:
    """The server's audit log and its key: ``given`` (``None``: a new file in the state
    folder's ``audit`` folder), keyed with ``HAMMR_AUDIT_KEY`` or else the installation's key,
    unless ``unkeyed`` (see :func:`hammr.server_audit.open_server_audit`)."""
    from hammr.server_audit import open_server_audit

    return open_server_audit(given, server="mcp", unkeyed=unkeyed)


def _tty_approver(name: str) -> Any:
    from hammr.approval import ConsoleApprover

    try:
        tty = open("/dev/tty", "r+", encoding="utf-8")  # noqa: SIM115 (lives as long as the server)
    except OSError as exc:
        raise InvalidInputError(
            f"--approve tty needs a terminal ({exc}); use a console or --approver instead."
        ) from exc
    return ConsoleApprover(name, input=tty, output=tty)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the server until its client goes away (stdio) or it is interrupted (HTTP)."""
    args = _parser().parse_args(argv)
    try:
        return _serve(args)
    except HammrError as exc:
        print(f"hammr mcp: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # before the server was up: nothing had moved
        print("hammr mcp: interrupted while starting; nothing moved.", file=sys.stderr)
        return 130


def _serve(args: argparse.Namespace) -> int:
    from hammr.backend import Scorer
    from hammr.backend_compat import adapt
    from hammr.mcp.http import check_loopback
    from hammr.mcp.observations import ObservationStore
    from hammr.mcp.server import build_server
    from hammr.operator import Bounds, Operator
    from hammr.operator.shutdown import Shutdown
    from hammr.server_audit import note_key

    if args.http:
        check_loopback(args.host)
    operator_name = args.operator or getpass.getuser()
    approver = None
    if args.approver:
        approver = _load(args.approver, "--approver")
    elif args.approve == "tty":
        approver = _tty_approver(operator_name)
    bounds = Bounds.parse(args.manual) if args.manual else None
    made = _load(args.backend, "--backend")
    scorer = made if isinstance(made, Scorer) else None
    backend = adapt(made)  # InvalidInputError for anything that is no robot backend
    if args.scoring and scorer is None:
        raise InvalidInputError("--scoring needs a backend with a task_success() check.")
    audit, key = audit_log(args.audit, unkeyed=args.audit_unkeyed)
    operator = Operator(
        backend,
        audit=audit,
        approver=approver,
        gated=not args.ungated,
        scorer=scorer if args.scoring else None,
    )
    note_key(audit, key, server="mcp")
    if bounds is not None:
        operator.open_manual_session(
            bounds, args.speed_cap, operator_name, duration=args.manual_duration
        )
    channel = None
    if args.operator_socket:
        from hammr.operator.channel import OperatorChannel

        channel = OperatorChannel(operator, args.operator_socket)
    anchored = "not anchored" if audit.anchor_path is None else "anchored"
    say = f"hammr mcp: audit log {audit.path} ({key.source}, {anchored})"
    if channel is not None:
        say += f" | operator socket {channel.path}"
    if args.ungated:
        say += " | UNGATED: plans and raw moves run without approval"
    ending = Shutdown(ends_process=True)
    with ending, tempfile.TemporaryDirectory(prefix="hammr-mcp-") as folder:
        try:
            store = ObservationStore(Path(folder))
            server = build_server(operator, store)
            print(say, file=sys.stderr, flush=True)
            if args.http:
                token = args.token or secrets.token_urlsafe(32)
                _serve_http(server, operator, args.host, args.port, token, ending)
            else:  # its reader blocks on stdin: a signal ends the wait, not the transport
                ending.serve_on_thread(lambda: server.run("stdio"), "hammr-mcp-stdio")
        except KeyboardInterrupt:  # a signal before serving began
            ending.interrupted()
        finally:
            ending.hold()  # the clean-up runs to its end, whatever signal comes now
            operator.stop(
                f"mcp server (closing{'' if ending.name is None else ': ' + ending.name})"
            )
            if channel is not None:
                channel.close()
            operator.close()  # closes the backend on the robot thread
        if ending.name is not None:
            print(
                f"hammr mcp: {ending.name}: the arm was stopped and the server closed "
                f"(audit log {audit.path}).",
                file=sys.stderr,
                flush=True,
            )
    return ending.exit_status


def _serve_http(
    server: Any, operator: Operator, host: str, port: int, token: str, ending: Shutdown
) -> None:
    from hammr.mcp.http import BearerToken, SessionEnd
    from hammr.mcp.server import controller_name
    from hammr.operator import limits
    from hammr.operator.shutdown import serve_http

    def ended(session: str) -> None:  # the client ended its session: it controls nothing now
        name = controller_name(session)
        if operator.lease.release(name):
            operator.audit.record("control.released", who=name, reason="MCP session ended")

    served = server.streamable_http_app(host=host, max_request_body_size=limits.MAX_MESSAGE_BYTES)
    app = BearerToken(SessionEnd(served, ended), token)
    print(
        f"hammr mcp: http://{host}:{port}/mcp  bearer token: {token}",
        file=sys.stderr,
        flush=True,
    )
    serve_http(app, host, port, ending)
