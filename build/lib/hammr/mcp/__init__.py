"""hammr over the Model Context Protocol (extra ``hammr[mcp]``).

* ``python -m hammr.mcp``: serve a RobotBackend as MCP tools, with approval at the operator's
  side (:mod:`hammr.mcp.server`, :mod:`hammr.mcp.cli`);
* :class:`McpBackend`: a RobotBackend over any MCP server offering those tools.

See docs/mcp.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hammr.mcp.backend import McpBackend, McpScorer
    from hammr.mcp.server import build_server

__all__ = ["McpBackend", "McpScorer", "build_server"]


def __getattr__(name: str) -> Any:
    # Lazy, so that importing hammr.mcp needs the mcp SDK only when it is used.
    if name in ("McpBackend", "McpScorer"):
        from hammr.mcp import backend

        return getattr(backend, name)
    if name == "build_server":
        from hammr.mcp.server import build_server

        return build_server
    raise AttributeError(f"module 'hammr.mcp' has no attribute {name!r}")
