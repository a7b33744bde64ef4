"""The MCP server: a RobotBackend's tools over MCP, with approval on the operator's side.

:func:`build_server` puts an :class:`~hammr.operator.Operator` behind MCP tools named as the
reference system named them (``load_task``, ``get_camera_observation``, ``detect_object_3d``,
``move_to_position``, ``control_gripper``, ``get_current_state``), plus ``stop``, the plan tools
(``propose_plan``, ``edit_plan``, ``preview_plan``, ``execute_plan``, ``plan_status``) and
the rest of the RobotBackend protocol (``describe_robot``, ``check_reachable``, ``task_variations``,
``release_control``), and ``audit_status`` (the audit log's path, count, head, key and anchor).

No tool approves. ``execute_plan`` runs only a plan the operator approved at the server;
``move_to_position`` and ``control_gripper`` run only inside a manual session the operator
opened. Bad arguments come back as tool errors (``"[ErrorClass] sentence"``) and the server
keeps running. Every call is written to the audit log with its caller and outcome.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable
from typing import Annotated, Any, Literal, TypeVar

from mcp.server.mcpserver import Context, MCPServer
from mcp.server.mcpserver.exceptions import ToolError
from mcp_types import CallToolResult, ImageContent, TextContent
from pydantic import AfterValidator, Field, ValidationError

from hammr.errors import BackendError, HammrError, InvalidInputError
from hammr.mcp.observations import URI_PREFIX, ObservationStore, summarize
from hammr.mcp.wire import error_text, plain
from hammr.operator import Operator, limits
from hammr.operator.plans import PlanRecord
from hammr.pipeline import EpisodeResult

__all__ = ["build_server"]

F = TypeVar("F", bound=Callable[..., Any])

_MEASURED = (
    "tool_position",
    "tool_rotation",
    "tool_yaw",
    "joint_positions",
    "gripper_opening",
    "holding",
    "time",
)
"""The fields of get_current_state that measure the robot."""


def _checked(check: Callable[[object, str], Any], what: str) -> AfterValidator:
    """The validator of :mod:`hammr.operator.limits` for argument ``what``."""
    return AfterValidator(lambda value: check(value, what))


Metres = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Radians = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Digest = Annotated[str, Field(min_length=64, max_length=64, pattern=r"^[0-9a-f]{64}$")]
_Words = Field(min_length=1, max_length=limits.MAX_COMMAND_LENGTH)
Command = Annotated[str, _Words, _checked(limits.command, "command")]
EditText = Annotated[str, _Words, _checked(limits.edit_text, "text")]
Prompt = Annotated[str, _Words, _checked(limits.command, "text_prompt")]
_Label = Field(min_length=1, max_length=limits.MAX_LABEL_LENGTH)
TaskName = Annotated[str, _Label, _checked(limits.label, "task_name")]
Camera = Annotated[str, _Label, _checked(limits.label, "camera")]
Seed = Annotated[int | None, Field(strict=True, ge=0, le=limits.MAX_SEED)]
Variation = Annotated[int | None, Field(strict=True, ge=0, le=limits.MAX_VARIATION)]
Flag = Annotated[bool, Field(strict=True)]
Approach = Annotated[
    list[Annotated[float, Field(strict=True, allow_inf_nan=False)]],
    Field(min_length=3, max_length=3),
]

INSTRUCTIONS = """\
A robot arm served by hammr. Moving it needs the operator's approval at the server: propose a
plan with propose_plan(command), show the operator its digest, and call execute_plan(digest)
once they have approved it. No tool can approve. Raw move_to_position and control_gripper work
only inside a manual session the operator opened (bounds and a speed cap). Positions are in the
robot base frame (x forward, y left, z up) in metres; angles in radians; speeds in m/s.
stop() halts the arm at once and is never refused."""


def build_server(operator: Operator, store: ObservationStore) -> MCPServer:
    """The MCP server of ``operator``'s robot.

    Args:
        operator: the operator core holding the robot. When it holds a scorer (evaluation
            set-ups only: it reveals ground truth), a ``task_success`` tool is offered and
            ``execute_plan`` reports ``solved``.
        store: where observation arrays are kept for clients to fetch.
    """
    from hammr import __version__

    server = _AuditedServer(
        operator, "hammr", instructions=INSTRUCTIONS, version=__version__, log_level="WARNING"
    )

    def tool(fn: F) -> F:
        """Register ``fn`` as a tool whose hammr errors are tool errors with their class (and
        hammr's models refusing what the caller sent, input errors)."""

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                return fn(*args, **kwargs)
            except HammrError as exc:
                raise ToolError(error_text(exc)) from exc
            except ValidationError as exc:
                raise ToolError(error_text(limits.input_error(exc))) from exc

        server.add_tool(wrapper, name=fn.__name__, description=(fn.__doc__ or "").strip())
        names = inspect.signature(fn).parameters
        server.parameters[fn.__name__] = tuple(n for n in names if n != "ctx")
        return fn

    # ------------------------------------------------------------- what is there
    @tool
    def load_task(
        task_name: TaskName,
        ctx: Context,
        variation: Variation = None,
        seed: Seed = None,
    ) -> dict[str, Any]:
        """Prepare (simulator) or describe (real cell) an episode of a task; moves no real arm.
        task_name: reach_target, push_button, pick_and_lift, put_rubbish_in_bin,
        stack_blocks (or another the robot offers)."""
        task = operator.load_task(who(ctx), task_name, seed=seed, variation=variation)
        return plain(task)

    @tool
    def get_camera_observation(
        ctx: Context,
        camera: Camera = "front",
        include_image: Flag = True,
    ) -> CallToolResult:
        """One camera frame: the colour image as image content, depth and the point cloud
        summarised; the full arrays (rgb, depth m, points in the base frame, intrinsics,
        T_base_camera) as an .npz file at arrays_uri (an MCP resource) and arrays_path."""
        obs = operator.observe(camera)
        uri, path = store.save(obs)
        summary = {**summarize(obs), "arrays_uri": uri, "arrays_path": str(path)}
        content: list[Any] = [TextContent(type="text", text=_json(summary))]
        if include_image:
            import base64

            import cv2

            ok, png = cv2.imencode(".png", obs.rgb[..., ::-1])
            if ok:
                data = base64.b64encode(png.tobytes()).decode()
                content.insert(0, ImageContent(type="image", data=data, mime_type="image/png"))
        return CallToolResult(content=content, structured_content=summary)

    @tool
    def detect_object_3d(text_prompt: Prompt, ctx: Context) -> dict[str, Any]:
        """Locate objects named in words ("red cube", or several phrases separated by '.')
        in every camera, fused, in the base frame: position (m), top_z (m), yaw (rad), size
        (m), confidence, colour. A phrase that matches nothing is an error."""
        found = operator.detect(text_prompt)
        return {
            "objects": [
                {
                    "phrase": o.phrase,
                    "position": [round(float(v), 5) for v in o.position],
                    "top_z": round(float(o.top_z), 5),
                    "yaw": None if o.yaw is None else round(float(o.yaw), 5),
                    "size": [round(float(v), 5) for v in o.size],
                    "confidence": round(float(o.confidence), 4),
                    "color": o.color,
                    "kind": o.kind,
                    "cameras": list(o.cameras),
                }
                for o in found
            ]
        }

    @tool
    def get_current_state(ctx: Context) -> dict[str, Any]:
        """The robot's measured state (tool position m and rotation in the base frame, tool
        yaw rad, joints rad, gripper opening m, holding), who controls it, the manual session,
        whether the server is gated and which task is loaded (name, variation, seed; null
        before load_task). Before a task is loaded a simulator has no arm to measure: the
        measured fields are then null and note says so."""
        session = operator.manual_session
        task = operator.task
        about = {
            "controller": operator.lease.holder,
            "manual_session": None if session is None else session.to_dict(),
            "gated": operator.gated,
            "task": None
            if task is None
            else {"name": task.name, "variation": task.variation, "seed": task.seed},
        }
        try:
            state = operator.state()
        except BackendError as exc:
            if task is not None:  # a loaded robot that cannot say its state: an error
                raise
            measured = dict.fromkeys(_MEASURED)
            note = f"Nothing measured yet: {exc} (load_task moves no real arm)."
            return {**measured, **about, "note": note}
        return {
            "tool_position": plain(state.tool_position),
            "tool_rotation": plain(state.tool_rotation),
            "tool_yaw": float(state.tool_yaw),
            "joint_positions": plain(state.joint_positions),
            "gripper_opening": float(state.gripper_opening),
            "holding": bool(state.holding),
            "time": float(state.time),
            **about,
        }

    @tool
    def describe_robot(ctx: Context) -> dict[str, Any]:
        """What the robot is: protocol version, gripper geometry (m), capabilities (approach,
        wrist yaw range rad, speeds m/s, tolerance m) and camera names."""

        def read() -> dict[str, Any]:
            b = operator.backend
            return {
                "protocol_version": b.protocol_version,
                "gripper": plain(b.gripper),
                "capabilities": plain(b.capabilities),
                "cameras": list(b.cameras()),
            }

        return operator.call(read)

    @tool
    def task_variations(task_name: TaskName, ctx: Context) -> dict[str, Any]:
        """The parameters of each variation of a task (index = variation); moves nothing."""
        variations = operator.call(lambda: operator.backend.task_variations(task_name))
        return {"variations": plain(list(variations))}

    @tool
    def check_reachable(
        x: Metres,
        y: Metres,
        z: Metres,
        ctx: Context,
        yaw: Radians | None = None,
        approach: Approach | None = None,
    ) -> dict[str, Any]:
        """Whether the tool can take this pose (base frame, m; yaw rad), and why not."""
        direction = _approach(approach)
        yaw = operator.checked_yaw(yaw)
        answer = operator.call(
            lambda: operator.backend.reachable((x, y, z), yaw=yaw, approach=direction)
        )
        return plain(answer)

    # ------------------------------------------------------------------- motion
    @tool
    def move_to_position(
        x: Metres,
        y: Metres,
        z: Metres,
        ctx: Context,
        yaw: Radians | None = None,
        approach: Approach | None = None,
        speed: Annotated[
            float | None, Field(strict=True, ge=limits.MIN_SPEED, allow_inf_nan=False)
        ] = None,
    ) -> dict[str, Any]:
        """Move the tool centre point in a straight line to (x, y, z), base frame, metres.
        yaw: rotation of the finger-opening axis about +z from +x, rad (None keeps it);
        approach: unit approach direction (None: straight down); speed m/s. Runs only inside
        the operator's manual session (its bounds and speed cap apply)."""
        result = operator.move(
            who(ctx), (x, y, z), yaw=yaw, speed=speed, approach=_approach(approach)
        )
        return plain(result)

    @tool
    def control_gripper(action: Literal["open", "close"], ctx: Context) -> dict[str, Any]:
        """Open or close the gripper: measured opening (m) and whether it holds something.
        Runs only inside the operator's manual session."""
        return plain(operator.gripper(who(ctx), action))

    @tool
    def stop(ctx: Context) -> dict[str, Any]:
        """Halt the arm at once and cut the running plan short. Never refused."""
        operator.stop(who(ctx))
        return {"stopped": True}

    @tool
    def release_control(ctx: Context) -> dict[str, Any]:
        """Give up control of the robot so another controller may take it."""
        return {"released": operator.lease.release(who(ctx)), "controller": operator.lease.holder}

    @tool
    def audit_status(ctx: Context) -> dict[str, Any]:
        """The server's audit log: its path, record count and head (last hash), whether it is
        keyed (an HMAC on every record) and anchored (its count and head kept in the
        operator's state folder, out of reach of whoever can write the log's folder), and
        whether it verifies now. Moves nothing."""
        return operator.audit.describe()

    # -------------------------------------------------------------------- plans
    @tool
    def propose_plan(command: Command, ctx: Context) -> dict[str, Any]:
        """Plan a command in words ("pick up the red block and lift it up to the target"):
        the plan's text, risk, steps, parameters and digest. It awaits the operator's
        approval at the server; nothing moves."""
        return _plan(operator.propose(who(ctx), command, match_scene=True))

    @tool
    def edit_plan(digest: Digest, text: EditText, ctx: Context) -> dict[str, Any]:
        """Edit a proposed plan in words ("set the approach height to 12 cm"): a new plan
        with a new digest, which needs its own approval."""
        return _plan(operator.edit(who(ctx), digest, text))

    @tool
    def plan_status(digest: Digest, ctx: Context) -> dict[str, Any]:
        """Whether a plan awaits approval, was approved, rejected (and why) or executed."""
        return operator.plans.get(digest).to_dict()

    @tool
    def preview_plan(digest: Digest, ctx: Context) -> CallToolResult:
        """Ground a plan in the scene as it is, moving nothing: which located object each step
        acts on, its tool goals (m), yaws (rad), speeds (m/s), the tolerance, and an image with
        the detections drawn. An operator who approves after a preview approves that grounded
        plan: if the scene no longer matches it at execution, nothing moves."""
        import base64

        grounded = operator.preview(digest)
        data = grounded.model_dump(mode="json", exclude={"image"})
        data["text"] = grounded.to_text()
        content: list[Any] = [TextContent(type="text", text=_json(data))]
        if grounded.image is not None:
            png = base64.b64encode(grounded.image.png).decode()
            content.insert(0, ImageContent(type="image", data=png, mime_type="image/png"))
        return CallToolResult(content=content, structured_content=data)

    @tool
    def execute_plan(digest: Digest, ctx: Context) -> dict[str, Any]:
        """Execute the plan with this digest in the scene as it is (load a task first):
        sense, perceive, ground, move. Refused unless the operator approved exactly this plan
        at the server (an approval is used once); the result's digest is the plan that ran,
        which differs when the operator edited it before approving."""
        claim = operator.claim_execution(who(ctx), digest)
        return _episode(operator.execute_claimed(claim), approved_by=claim.approved_by)

    scorer = operator.scorer
    if scorer is not None:

        @tool
        def task_success(ctx: Context) -> dict[str, Any]:
            """Evaluation only: whether the loaded task's success condition holds now."""
            return {"success": bool(operator.call(scorer.task_success))}

    @server.resource(
        URI_PREFIX + "{key}",
        name="observation",
        description="The arrays of one camera observation (.npz: rgb, depth, points, ...).",
        mime_type="application/octet-stream",
    )
    def observation_arrays(key: str) -> bytes:
        try:
            return store.read(key)
        except InvalidInputError as exc:
            from mcp.server.mcpserver.exceptions import ResourceError

            raise ResourceError(str(exc)) from exc

    return server


def who(ctx: Context | None) -> str:
    """The controller name of the MCP session a call came on."""
    session = None
    try:
        request = ctx.request_context.request if ctx is not None else None
        headers = getattr(request, "headers", None)
        session = headers.get("mcp-session-id") if headers is not None else None
    except (AttributeError, ValueError):  # no request in progress
        session = None
    return controller_name(session)


def controller_name(session: str | None) -> str:
    """The controller name of MCP session ``session`` (its ``mcp-session-id``; ``None``: the
    stdio session)."""
    return f"mcp client {str(session)[:8]}" if session else "mcp client (stdio)"


class _AuditedServer(MCPServer):
    """An MCPServer that records every tool call, whether its arguments were valid or not."""

    def __init__(self, operator: Operator, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._operator = operator
        self.parameters: dict[str, tuple[str, ...]] = {}
        """Each tool's argument names: any other argument is refused, not dropped."""

    async def call_tool(
        self, name: str, arguments: dict[str, Any], context: Context | None = None
    ) -> Any:
        record = {"tool": name, "who": who(context), "arguments": _clip(arguments)}
        try:
            try:
                self._check(name, arguments, context)
                result = await super().call_tool(name, arguments, context)
            except ToolError as exc:
                if isinstance(exc.__cause__, ValidationError):
                    raise ToolError(_invalid(name, exc.__cause__)) from exc
                raise
        except Exception as exc:
            message = str(exc) if isinstance(exc, ToolError) else type(exc).__name__
            self._operator.audit.record("mcp.call", **record, ok=False, error=message[:2000])
            raise
        ok = not bool(getattr(result, "is_error", False))
        self._operator.audit.record("mcp.call", **record, ok=ok)
        return result

    def _check(self, name: str, arguments: dict[str, Any], context: Context | None) -> None:
        """Refuse arguments nested too deeply or that the tool does not take (a stop still
        stops: it is never refused)."""
        try:
            for key, value in arguments.items():
                limits.check_depth(value, what=str(key)[:40])
            takes = self.parameters.get(name)
            unknown = sorted(str(k)[:40] for k in arguments if takes is not None and k not in takes)
            if unknown:
                raise InvalidInputError(
                    f"{name} takes no argument {', '.join(map(repr, unknown[:4]))}; its "
                    f"arguments are: {', '.join(takes or ()) or 'none'}."
                )
        except InvalidInputError as exc:
            if name == "stop":
                self._operator.stop(who(context))
                exc = InvalidInputError(f"The arm was stopped; {exc}")
            raise ToolError(error_text(exc)) from None


def _invalid(tool: str, exc: ValidationError) -> str:
    """A tool error's text for arguments that fail the tool's schema (hammr's input error)."""
    problems = []
    for error in exc.errors()[:6]:
        where = ".".join(str(part) for part in error.get("loc", ())) or "arguments"
        message = str(error.get("msg", "invalid")).removeprefix("Value error, ")
        problems.append(f"{where}: {message}")
    return f"[InvalidInputError] Invalid arguments for {tool}: {'; '.join(problems)}."


def _clip(arguments: object) -> str:
    """A call's arguments as JSON text for the audit log (at most 2000 characters; arguments
    nested too deeply to write are recorded as such)."""
    import json

    try:
        limits.check_depth(arguments, what="The arguments")
    except InvalidInputError as exc:
        return str(exc)
    return json.dumps(arguments, default=repr, sort_keys=True)[:2000]


def _approach(values: list[float] | None) -> tuple[float, float, float] | None:
    if values is None:
        return None
    norm = math.sqrt(sum(v * v for v in values))
    if not 0.999 <= norm <= 1.001:
        raise InvalidInputError(f"approach must be a unit vector, got {values} (norm {norm:.4f}).")
    return (float(values[0]), float(values[1]), float(values[2]))


def _plan(record: PlanRecord) -> dict[str, Any]:
    plan = record.plan
    return {
        **record.to_dict(),
        "text": plan.to_text(),
        "command": plan.command,
        "risk": plan.risk.value,
        "risk_reason": plan.risk_reason,
        "steps": [s.model_dump(mode="json") for s in plan.steps],
        "parameters": {k: p.model_dump(mode="json") for k, p in plan.parameters.items()},
    }


def _episode(result: EpisodeResult, *, approved_by: str | None = None) -> dict[str, Any]:
    """The result of an execution; ``approved_by``: the operator whose approval, given before
    it, the execution carried out (named even when it failed before the gate sealed it)."""
    execution = result.execution
    return {
        "digest": result.plan.digest,
        "version": result.plan.version,
        "approver": approved_by if result.approved is None else result.approved.approver,
        "executed": result.executed,
        "solved": result.solved,
        "error": result.error,
        "failed_step": None if execution is None else execution.failed_step,
        "steps": [] if execution is None else [o.to_dict() for o in execution.outcomes],
        "objects": None if result.scene is None else result.scene.summary(),
        "timings": {k: round(v, 4) for k, v in result.timings.items()},
        "sim_time": round(result.sim_time, 4),
    }


def _json(data: object) -> str:
    import json

    return json.dumps(data, indent=1)
