"""McpBackend: a RobotBackend over any MCP server that offers hammr's robot tools.

hammr's own agents can then drive a robot or simulator served elsewhere (``python -m
hammr.mcp`` or any server with the same tool names and schemas). Motion through it is the *raw*
way: the server must have the operator's manual session open (or run ``--ungated``), and
hammr's approval gate runs on this, the client's, side. The *gated* way keeps the robot behind
the operator: :meth:`McpBackend.propose_plan` and :meth:`McpBackend.execute_plan`.

The MCP session runs on a private event-loop thread; every method blocks until its tool call
returns. :meth:`stop` is sent at once, even while a move is in flight. Tool errors come back as
the hammr errors the server named (InvalidInputError, ApprovalError, ...). No ground truth
crosses: an evaluation scores through :meth:`scorer` (only servers started with ``--scoring``
offer it).
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import threading
from collections.abc import Coroutine, Mapping, Sequence
from concurrent.futures import Future
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from hammr.backend import (
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    Observation,
    Reachability,
    RobotState,
    TaskInfo,
)
from hammr.errors import BackendError, InvalidInputError
from hammr.mcp import wire
from hammr.mcp.observations import load_arrays

__all__ = ["McpBackend", "McpScorer"]

T = TypeVar("T")

TOOLS = (
    "load_task",
    "get_camera_observation",
    "detect_object_3d",
    "move_to_position",
    "control_gripper",
    "get_current_state",
    "stop",
    "describe_robot",
)
"""The tools a server must offer to be driven as a RobotBackend."""


class McpBackend:
    """A RobotBackend whose robot sits behind an MCP server.

    Make one with :meth:`stdio` (start the server as a subprocess) or :meth:`http` (connect
    to a running server's streamable HTTP endpoint with its bearer token). Close it (or use it
    as a context manager) to end the session.

    Args:
        connect: an async context manager factory yielding the MCP ``(read, write)`` streams.
        timeout: seconds to wait for the connection and for each tool call.
    """

    def __init__(self, connect: Any, *, timeout: float = 600.0) -> None:
        self._timeout = float(timeout)
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, daemon=True, name="hammr-mcp"
        )
        self._thread.start()
        self._session: Any = None
        self._closing: asyncio.Event | None = None
        ready: Future[None] = Future()
        self._runner = asyncio.run_coroutine_threadsafe(self._hold(connect, ready), self._loop)
        try:
            ready.result(timeout=self._timeout)
        except Exception as exc:
            self._shutdown_loop()
            raise BackendError(
                f"Could not connect to the MCP server: {_leaf(exc)} (see the server's standard "
                "error for why it stopped)."
            ) from exc
        description = self._call("describe_robot", {})
        self._version = int(description["protocol_version"])
        self._gripper = wire.geometry_from(description["gripper"])
        self._capabilities = wire.capabilities_from(description["capabilities"])
        self._cameras = tuple(description["cameras"])

    # ----------------------------------------------------------------- connecting
    @classmethod
    def stdio(
        cls,
        command: str,
        args: Sequence[str] = (),
        *,
        env: Mapping[str, str] | None = None,
        cwd: str | None = None,
        timeout: float = 600.0,
    ) -> McpBackend:
        """Start ``command args`` as an MCP server over stdio and drive its robot."""
        from mcp.client.stdio import StdioServerParameters, stdio_client

        params = StdioServerParameters(
            command=command, args=list(args), env=None if env is None else dict(env), cwd=cwd
        )
        return cls(lambda: stdio_client(params), timeout=timeout)

    @classmethod
    def http(cls, url: str, token: str, *, timeout: float = 600.0) -> McpBackend:
        """Connect to a streamable HTTP MCP endpoint (``http://127.0.0.1:8765/mcp``)."""
        import httpx2
        from mcp.client.streamable_http import streamable_http_client

        def connect() -> Any:
            client = httpx2.AsyncClient(
                headers={"Authorization": f"Bearer {token}"}, timeout=timeout
            )
            return _with_client(client, streamable_http_client(url, http_client=client))

        return cls(connect, timeout=timeout)

    async def _hold(self, connect: Any, ready: Future[None]) -> None:
        from mcp.client.session import ClientSession

        self._closing = asyncio.Event()
        try:
            async with connect() as streams, ClientSession(streams[0], streams[1]) as session:
                await session.initialize()
                listed = await session.list_tools()
                names = {t.name for t in listed.tools}
                missing = [t for t in TOOLS if t not in names]
                if missing:
                    raise BackendError(f"The MCP server lacks the tools {missing}.")
                self._tools = names
                self._session = session
                ready.set_result(None)
                await self._closing.wait()
        except BaseException as exc:
            if not ready.done():
                ready.set_exception(exc)
            raise

    def _run(self, coro: Coroutine[Any, Any, T]) -> T:
        if self._session is None:
            coro.close()
            raise BackendError("The MCP session is closed.")
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout=self._timeout)

    def _result(self, name: str, arguments: dict[str, Any]) -> Any:
        result = self._run(self._session.call_tool(name, arguments))
        if result.is_error:
            text = " ".join(getattr(c, "text", "") for c in result.content)
            raise wire.error_from_text(text)
        return result

    def _call(self, name: str, arguments: dict[str, Any]) -> dict[str, Any]:
        data = self._result(name, arguments).structured_content
        if not isinstance(data, dict):
            raise BackendError(f"The MCP server's {name} returned no structured result.")
        return data

    def close(self) -> None:
        """End the MCP session (a stdio server exits)."""
        if self._session is None:
            return
        self._session = None
        closing = self._closing
        if closing is not None:
            self._loop.call_soon_threadsafe(closing.set)
        with contextlib.suppress(Exception):  # the session ends either way
            self._runner.result(timeout=30)
        self._shutdown_loop()

    def _shutdown_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=10)

    def __enter__(self) -> McpBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -------------------------------------------------------------- RobotBackend
    @property
    def protocol_version(self) -> int:
        """The server's RobotBackend protocol version."""
        return self._version

    @property
    def gripper(self) -> GripperGeometry:
        """The served robot's gripper geometry (m)."""
        return self._gripper

    @property
    def capabilities(self) -> Capabilities:
        """The served robot's capabilities."""
        return self._capabilities

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The parameters of each variation of task ``name`` (moves nothing)."""
        if "task_variations" not in self._tools:
            return ()
        return tuple(self._call("task_variations", {"task_name": name})["variations"])

    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        """Load (or describe) task ``name`` on the server."""
        args: dict[str, Any] = {"task_name": name}
        if seed is not None:
            args["seed"] = seed
        if variation is not None:
            args["variation"] = variation
        return wire.task_from(self._call("load_task", args))

    def cameras(self) -> tuple[str, ...]:
        """The served robot's cameras."""
        return self._cameras

    def get_camera_observation(self, camera: str) -> Observation:
        """One frame, its arrays fetched as the server's observation resource."""
        summary = self._call("get_camera_observation", {"camera": camera, "include_image": False})
        contents = self._run(self._session.read_resource(summary["arrays_uri"])).contents
        blob = getattr(contents[0], "blob", None) if contents else None
        if blob is None:
            raise BackendError(f"The MCP server sent no arrays for camera {camera!r}.")
        return load_arrays(base64.b64decode(blob), camera)

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Move the tool centre point to ``position`` (base frame, m) through the server."""
        args = _pose(position, yaw, approach)
        if speed is not None:
            args["speed"] = _finite(speed, "speed")
        return wire.move_from(self._call("move_to_position", args))

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """Whether the tool can take this pose (asked of the server, moving nothing)."""
        return wire.reachability_from(self._call("check_reachable", _pose(position, yaw, approach)))

    def control_gripper(self, action: str) -> GripperResult:
        """Open or close the gripper through the server."""
        if not isinstance(action, str) or action not in ("open", "close"):
            raise InvalidInputError(
                f"Gripper action must be exactly 'open' or 'close', got {action!r}."
            )
        return wire.gripper_from(self._call("control_gripper", {"action": action}))

    def get_state(self) -> RobotState:
        """The served robot's measured state."""
        return wire.state_from(self._call("get_current_state", {}))

    def stop(self) -> None:
        """Halt the arm now (sent at once, even while a move is in flight)."""
        self._call("stop", {})

    # ---------------------------------------------------- the gated way, and scoring
    def propose_plan(self, command: str) -> dict[str, Any]:
        """Have the server plan ``command``: its text, risk, parameters and digest."""
        return self._call("propose_plan", {"command": command})

    def edit_plan(self, digest: str, text: str) -> dict[str, Any]:
        """Have the server edit plan ``digest``: a new plan with a new digest."""
        return self._call("edit_plan", {"digest": digest, "text": text})

    def preview_plan(self, digest: str) -> dict[str, Any]:
        """Have the server ground plan ``digest`` in the scene (moving nothing)."""
        return self._call("preview_plan", {"digest": digest})

    def execute_plan(self, digest: str) -> dict[str, Any]:
        """Have the server's agents execute plan ``digest`` once the operator approved it."""
        return self._call("execute_plan", {"digest": digest})

    def scorer(self) -> McpScorer:
        """The server's success check (servers started with ``--scoring`` only)."""
        if "task_success" not in self._tools:
            raise BackendError(
                "This MCP server offers no task_success tool; start it with --scoring."
            )
        return McpScorer(self)


class McpScorer:
    """A :class:`~hammr.backend.Scorer` over an MCP server's ``task_success`` tool."""

    def __init__(self, backend: McpBackend) -> None:
        self._backend = backend

    def task_success(self) -> bool:
        """Whether the served task's success condition holds now."""
        return bool(self._backend._call("task_success", {})["success"])


def _leaf(exc: BaseException) -> BaseException:
    """The first plain exception inside (possibly nested) exception groups."""
    inner = getattr(exc, "exceptions", None)
    while inner:
        exc = inner[0]
        inner = getattr(exc, "exceptions", None)
    return exc


def _finite(value: object, label: str) -> float:
    """``value`` as a finite float, checked here: JSON would carry NaN as null ("none given")."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidInputError(f"{label} must be a finite number, got {value!r}.")
    number = float(value)
    if not np.isfinite(number):
        raise InvalidInputError(f"{label} must be a finite number, got {value!r}.")
    return number


def _pose(position: object, yaw: float | None, approach: object) -> dict[str, Any]:
    """The tool arguments of a pose: ``x, y, z`` (base frame, m), ``yaw`` (rad) and ``approach``
    (a unit vector) when given; InvalidInputError for anything not finite."""
    goal = _three(position, "position")
    args: dict[str, Any] = {"x": goal[0], "y": goal[1], "z": goal[2]}
    if yaw is not None:
        args["yaw"] = _finite(yaw, "yaw")
    if approach is not None:
        args["approach"] = _three(approach, "approach")
    return args


def _three(values: object, label: str) -> list[float]:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        arr = np.asarray(None)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{label} must be three finite numbers, got {values!r}.")
    return [float(v) for v in arr]


class _with_client:
    """An async context manager that also closes an httpx client after the transport."""

    def __init__(self, client: Any, transport: Any) -> None:
        self._client = client
        self._transport = transport

    async def __aenter__(self) -> Any:
        await self._client.__aenter__()
        return await self._transport.__aenter__()

    async def __aexit__(self, *exc: Any) -> None:
        try:
            await self._transport.__aexit__(*exc)
        finally:
            await self._client.__aexit__(None, None, None)
