"""The operator's own channel to a running server: a Unix socket only its user can reach.

A server started by a desktop MCP client over stdio has no terminal for the operator. With
``--operator-socket PATH`` it listens on a Unix socket (mode 0600, and every connection's peer
must run as the server's own user), and the operator decides from another terminal::

    python -m hammr.operator.channel --socket PATH pending
    python -m hammr.operator.channel --socket PATH preview DIGEST
    python -m hammr.operator.channel --socket PATH approve DIGEST [GROUNDED_DIGEST]
    python -m hammr.operator.channel --socket PATH reject DIGEST "the wrong block"
    python -m hammr.operator.channel --socket PATH stop
    python -m hammr.operator.channel --socket PATH take-over

One JSON object per line each way: ``{"command": ..., "args": [...], "operator": name}`` and
``{"ok": true, "text": ...}`` or ``{"ok": false, "error": ...}``. Nothing an MCP client sends
reaches this socket; every decision taken here is in the audit log with the operator's name.

An approval is bound to what the operator saw: ``preview`` answers with the grounded plan's
``grounded_digest`` too, and ``approve DIGEST GROUNDED_DIGEST`` approves exactly that grounded
plan (refused when the plan was previewed again since, by a client perhaps, in another scene).
The command line remembers the grounded digest of the last preview it showed of each plan on
each socket (in the operator's state folder, :func:`hammr.installation.state_dir`) and sends it
with ``approve DIGEST``; the operator may name another. A plan previewed by nobody is approved
by its digest alone.

A stop is never refused: any request whose command is ``stop`` stops the arm first, whatever
else is wrong with it, and then says what was.
"""

from __future__ import annotations

import argparse
import getpass
import json
import os
import socket
import socketserver
import struct
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from hammr.errors import HammrError, InvalidInputError
from hammr.operator import limits
from hammr.operator.core import Operator
from hammr.operator.seen import remember_preview, seen_preview

__all__ = ["OperatorChannel", "ask", "main"]


class OperatorChannel:
    """Serves the operator's commands for ``operator`` on the Unix socket ``path``."""

    def __init__(self, operator: Operator, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise InvalidInputError(f"{self.path} exists; remove it or choose another path.")
        if not self.path.parent.is_dir():
            raise InvalidInputError(f"The folder {self.path.parent} does not exist.")
        channel = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self) -> None:
                if not _same_user(self.request):
                    self.wfile.write(b'{"ok": false, "error": "not the server\'s user"}\n')
                    return
                while line := self.rfile.readline(limits.MAX_LINE_BYTES + 1):
                    if len(line) > limits.MAX_LINE_BYTES:
                        while line and not line.endswith(b"\n"):  # skipped, never kept
                            line = self.rfile.readline(limits.MAX_LINE_BYTES)
                        self.wfile.write(_reply(_too_large()))
                        continue
                    self.wfile.write(_reply(channel.answer(line)))

        old = os.umask(0o177)  # the socket file is created 0600
        try:
            self._server = socketserver.ThreadingUnixStreamServer(str(self.path), Handler)
        finally:
            os.umask(old)
        self._operator = operator
        self._thread = threading.Thread(
            target=self._server.serve_forever, daemon=True, name="hammr-operator-channel"
        )
        self._thread.start()

    def answer(self, line: bytes) -> dict[str, Any]:
        """The answer to one request line (checked whole before anything runs: a bad request
        changes nothing, but a stop, which is never refused: it stops first, then says what
        was wrong with the request)."""
        if _asks_stop(line):
            return self._stop(line)
        try:
            command, args, name = _request(limits.parse_json(line, limit=limits.MAX_LINE_BYTES))
        except InvalidInputError as exc:
            return {"ok": False, "error": str(exc)}
        try:
            if command == "preview":
                grounded = self._operator.preview(args[0])
                text = f"Grounded digest: {grounded.digest}\n{grounded.to_text()}"
                return {"ok": True, "text": text, "grounded_digest": grounded.digest}
            return {"ok": True, "text": self._run(command, args, name)}
        except HammrError as exc:
            return {"ok": False, "error": str(exc)}
        except ValidationError as exc:  # hammr's own models refusing what was sent
            return {"ok": False, "error": str(limits.input_error(exc))}
        except Exception as exc:  # a backend fault: answered, and the channel serves on
            return {"ok": False, "error": f"The robot backend failed: {type(exc).__name__}: {exc}"}

    def _stop(self, line: bytes) -> dict[str, Any]:
        """Stop the arm for a request whose command is ``stop``, then check the request."""
        request = _lenient(line)
        try:
            who = f"operator {limits.name(request.get('operator'), 'operator')}"
        except InvalidInputError:
            who = "operator (name refused)"
        self._operator.stop(who)
        try:
            _request(limits.parse_json(line, limit=limits.MAX_LINE_BYTES))
        except InvalidInputError as exc:
            return {"ok": False, "error": f"The arm was stopped (recorded as {who}); {exc}"}
        return {"ok": True, "text": "Stopped."}

    def _run(self, command: str, args: list[str], name: str) -> str:
        op = self._operator
        if command == "pending":
            records = op.pending()
            if not records:
                return "No plan awaits a decision."
            return "\n\n".join(f"{r.plan.digest}\n{r.plan.to_text()}" for r in records)
        if command == "approve" and len(args) in (1, 2):
            seen = args[1] if len(args) == 2 else None
            approved = op.approve(args[0], name, grounded_digest=seen)
            what = "" if seen is None else f" (grounded plan {seen[:12]})"
            return f"Approved plan {approved.digest[:12]}{what} as {name}."
        if command == "reject" and len(args) == 2:
            op.reject(args[0], args[1], name)
            return f"Rejected plan {args[0][:12]}."
        if command == "take-over" and not args:
            previous = op.lease.take_over(f"operator {name}")
            op.audit.record("control.taken_over", operator=name, previous=previous)
            return f"The robot is now controlled by operator {name} (was {previous})."
        if command == "release" and not args:
            op.lease.release(f"operator {name}")
            return "Released."
        raise InvalidInputError(f"Unknown command {command[:40]!r}; {_USAGE}.")

    def close(self) -> None:
        """Stop serving and remove the socket file."""
        self._server.shutdown()
        self._server.server_close()
        self.path.unlink(missing_ok=True)


_ARGUMENTS: dict[str, tuple[tuple[str, Callable[[object, str], str]], ...]] = {
    "pending": (),
    "preview": (("digest", limits.digest),),
    "approve": (("digest", limits.digest), ("grounded_digest", limits.digest)),
    "reject": (("digest", limits.digest), ("reason", limits.reason)),
    "stop": (),
    "take-over": (),
    "release": (),
}
"""Each command's arguments, in order, with the validator of each."""

_OPTIONAL = {"approve": 1}
"""How many of a command's last arguments may be left out."""

_USAGE = (
    "commands: pending, preview DIGEST, approve DIGEST [GROUNDED_DIGEST], reject DIGEST REASON, "
    "stop, take-over, release"
)


def _lenient(line: bytes) -> dict[str, Any]:
    """``line`` read as a JSON object however badly formed otherwise (a key twice, NaN, deep
    nesting), or ``{}`` when it is none: only to see whether it asks for a stop."""
    try:
        request = json.loads(line)
    except (ValueError, RecursionError):
        return {}
    return request if isinstance(request, dict) else {}


def _asks_stop(line: bytes) -> bool:
    """Whether the request line's command is ``stop`` (then it stops, whatever is wrong)."""
    return _lenient(line).get("command") == "stop"


def _request(request: object) -> tuple[str, list[str], str]:
    """(command, arguments, operator name) of a parsed request, every part checked."""
    if not isinstance(request, dict):
        raise InvalidInputError("A request is one JSON object {command, args, operator}.")
    unknown = sorted(set(request) - {"command", "args", "operator"})
    if unknown:
        names = ", ".join(repr(str(k)[:40]) for k in unknown[:4])
        raise InvalidInputError(f"Unknown field {names}; a request is {{command, args, operator}}.")
    command = request.get("command")
    if not isinstance(command, str) or command not in _ARGUMENTS:
        shown = repr(command[:40]) if isinstance(command, str) else "not a word"
        raise InvalidInputError(f"Unknown command ({shown}); {_USAGE}.")
    args = request.get("args", [])
    if not isinstance(args, list):
        raise InvalidInputError("args must be a list of the command's arguments.")
    kinds = _ARGUMENTS[command]
    fewest = len(kinds) - _OPTIONAL.get(command, 0)
    if not fewest <= len(args) <= len(kinds):
        takes = str(len(kinds)) if fewest == len(kinds) else f"{fewest} to {len(kinds)}"
        raise InvalidInputError(
            f"{command} takes {takes} arguments, args holds {len(args)}; {_USAGE}."
        )
    checked = [check(value, what) for (what, check), value in zip(kinds, args, strict=False)]
    name = limits.name(request.get("operator"), "operator")
    return command, checked, name


def _too_large() -> dict[str, Any]:
    return {
        "ok": False,
        "error": f"The request is too large: at most {limits.MAX_LINE_BYTES} bytes a line.",
    }


def _reply(answer: dict[str, Any]) -> bytes:
    return (json.dumps(answer) + "\n").encode()


def _same_user(conn: socket.socket) -> bool:
    """Whether the peer runs as this process's user (Linux SO_PEERCRED; elsewhere the socket
    file's 0600 mode alone guards it)."""
    option = getattr(socket, "SO_PEERCRED", None)
    if option is None:
        return True
    raw = conn.getsockopt(socket.SOL_SOCKET, option, struct.calcsize("3i"))
    _, uid, _ = struct.unpack("3i", raw)
    return bool(uid == os.getuid())


def ask(path: str | os.PathLike[str], command: str, *args: str, operator: str) -> dict[str, Any]:
    """Send one command to the channel at ``path``; returns its answer."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
        conn.connect(str(path))
        request = {"command": command, "args": list(args), "operator": operator}
        conn.sendall((json.dumps(request) + "\n").encode())
        reply = conn.makefile("rb").readline()
    answer: dict[str, Any] = json.loads(reply)
    return answer


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hammr.operator.channel --socket PATH COMMAND [ARGS]``."""
    p = argparse.ArgumentParser(prog="python -m hammr.operator.channel", description=__doc__)
    p.add_argument("--socket", required=True, help="the server's --operator-socket path")
    p.add_argument("--operator", default=None, help="your name (default: the user)")
    p.add_argument("command")
    p.add_argument("args", nargs="*")
    a = p.parse_args(argv)
    args = list(a.args)
    if a.command == "approve" and len(args) == 1:
        seen = seen_preview(a.socket, args[0])
        if seen is not None:
            args.append(seen)
    try:
        answer = ask(a.socket, a.command, *args, operator=a.operator or getpass.getuser())
    except OSError as exc:
        print(f"Cannot reach the server at {a.socket}: {exc}", file=sys.stderr)
        return 2
    if not answer.get("ok"):
        print(answer.get("error"), file=sys.stderr)
        return 1
    print(answer.get("text"))
    grounded = answer.get("grounded_digest")
    if a.command == "preview" and len(args) == 1 and isinstance(grounded, str):
        try:
            remember_preview(a.socket, args[0], grounded)
        except (HammrError, OSError) as exc:
            print(
                f"This preview could not be remembered ({exc}); approve it by naming its "
                f"grounded digest: approve {args[0]} {grounded}",
                file=sys.stderr,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
