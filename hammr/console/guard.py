"""Who may use the console: the token, the Host, and (for every state change) the Origin.

Every request and stream must carry the access token the server printed (``?token=`` in the
address, or the ``X-Hammr-Token`` header the page's scripts send). A request whose Host is not
the server's own address is refused (a rebound DNS name cannot reach it). A state-changing
request must be a POST whose Origin is the console's own, so another site open in the same
browser cannot approve, reject or move anything even if it guessed the address.
"""

from __future__ import annotations

import ipaddress
import secrets

from hammr.errors import InvalidInputError

__all__ = ["AccessGuard", "check_bind"]

TOKEN_HEADER = "x-hammr-token"


def check_bind(host: str, allow_remote: bool) -> None:
    """Refuse a non-loopback bind address unless ``allow_remote`` (an explicit operator act)."""
    if allow_remote:
        return
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise InvalidInputError(
            f"--host {host} is not a loopback address; the console binds to the local machine "
            "only unless --allow-remote is given (then anyone who can reach it and has the token "
            "controls the robot)."
        )


class AccessGuard:
    """The console's access rules for one server address.

    Args:
        token: the access token (random when ``None``).
        host, port: the address the server listens on.
    """

    def __init__(self, host: str, port: int, token: str | None = None) -> None:
        self.token = token or secrets.token_urlsafe(24)
        names = {host, "127.0.0.1", "localhost"} if host in ("127.0.0.1", "localhost") else {host}
        self.hosts = {f"{n}:{port}" for n in names}
        self.origins = {f"http://{h}" for h in self.hosts}

    def url(self, host: str, port: int) -> str:
        """The address to open, with the token."""
        return f"http://{host}:{port}/?token={self.token}"

    def token_ok(self, given: str | None) -> bool:
        """Whether ``given`` is the access token (constant-time)."""
        return given is not None and secrets.compare_digest(given.encode(), self.token.encode())

    def host_ok(self, host: str | None) -> bool:
        """Whether the request's Host header names this server."""
        return host is not None and host.lower() in self.hosts

    def origin_ok(self, origin: str | None) -> bool:
        """Whether a state-changing request comes from the console's own page."""
        return origin is not None and origin.lower() in self.origins
