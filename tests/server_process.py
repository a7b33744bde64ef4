"""What the tests of a server run as a subprocess share: its output read line by line on a
thread (so every wait is bounded), a free loopback port, waiting for it to answer, and the exit
status each ending signal gives (docs/approval.md)."""

from __future__ import annotations

import queue
import signal
import socket
import threading
import time
from collections.abc import Iterable

EXIT = {signal.SIGINT: 130, signal.SIGTERM: 0, signal.SIGHUP: 0}
"""The exit status of a server ended by each signal."""


def lines_of(stream: Iterable[str]) -> queue.Queue[str]:
    """The lines of ``stream`` as they come, read on a thread; ``""`` once it has ended."""
    lines: queue.Queue[str] = queue.Queue()

    def pump() -> None:
        for line in stream:
            lines.put(line)
        lines.put("")

    threading.Thread(target=pump, daemon=True).start()
    return lines


def free_port() -> int:
    """A loopback TCP port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def answering(port: int, timeout: float = 120.0) -> None:
    """Wait (at most ``timeout`` s) until something listens on loopback ``port``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise AssertionError(f"nothing listens on port {port}")
