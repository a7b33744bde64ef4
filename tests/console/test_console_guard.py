"""AccessGuard and check_bind: the console's access rules on their own."""

from __future__ import annotations

import pytest

from hammr.console import AccessGuard, check_bind
from hammr.errors import InvalidInputError


def test_tokens_are_random_and_compared_exactly() -> None:
    a, b = AccessGuard("127.0.0.1", 8765), AccessGuard("127.0.0.1", 8765)
    assert a.token != b.token and len(a.token) >= 24
    assert a.token_ok(a.token) and not a.token_ok(b.token) and not a.token_ok(None)
    assert a.url("127.0.0.1", 8765) == f"http://127.0.0.1:8765/?token={a.token}"


def test_origins_and_hosts_are_the_servers_own() -> None:
    guard = AccessGuard("127.0.0.1", 8765)
    assert guard.origin_ok("http://127.0.0.1:8765") and guard.origin_ok("http://localhost:8765")
    for other in (None, "null", "http://127.0.0.1:9999", "https://127.0.0.1:8765", "http://a.b"):
        assert not guard.origin_ok(other)
    assert guard.host_ok("localhost:8765") and not guard.host_ok("evil.example:8765")


def test_the_console_binds_to_loopback_unless_told() -> None:
    check_bind("127.0.0.1", False)
    check_bind("::1", False)
    with pytest.raises(InvalidInputError, match="loopback"):
        check_bind("0.0.0.0", False)
    check_bind("0.0.0.0", True)
