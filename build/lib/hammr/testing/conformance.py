"""Conformance checks of a RobotBackend: what hammr's agents rely on, tested on a live backend.

:func:`check_backend` loads ``task`` once and then checks, each as one named :class:`Check`:

* the protocol's declared members (version, gripper geometry, capabilities, variations);
* every camera's frames: array shapes and types, ``T_base_camera`` a rigid transform (a
  rotation with determinant +1 and ``[0, 0, 0, 1]`` as last row), a pinhole ``K``, the robot's
  pixels (where ``robot_mask`` is given and the tool projects into the image) near the reported
  tool position, and the *points
  consistent with the depth and K*: each valid pixel's point, taken back into the camera frame,
  projects onto that pixel's centre (pixel ``(u, v)`` at integer coordinates, so a centred
  principal point is ``((W - 1) / 2, (H - 1) / 2)``) at that pixel's depth, and invalid pixels
  have NaN points;
* typed errors for bad input (NaN, infinite and wrongly shaped positions, bad yaws, speeds and
  approach directions, gripper words other than exactly ``"open"``/``"close"``, an unknown
  camera), each leaving the robot's measured state as it was;
* ``holding`` false with the gripper open and after closing on nothing;
* ``stop()`` callable while nothing moves, changing nothing.

What it moves: **never the arm** (every move it sends must be refused, and each targets the
tool's current position, so even a backend that wrongly accepts one stays where it is); the
gripper opens and closes once in place, so run it with nothing between the fingers.
``load_task`` must not move a real arm either (the protocol says so).

Nothing raised by the backend escapes: an unexpected exception is a failed check whose detail
names it. Use :func:`assert_conforms` in a test.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from numbers import Real
from typing import Any

import numpy as np

from hammr.backend import (
    PROTOCOL_VERSION,
    Capabilities,
    GripperGeometry,
    Observation,
    RobotBackend,
    RobotState,
    TaskInfo,
)
from hammr.backend_compat import adapt
from hammr.errors import HammrError, InvalidInputError

__all__ = ["Check", "Report", "assert_conforms", "check_backend"]

PIXEL_TOLERANCE = 0.05
"""Largest reprojection error of a point onto its own pixel's centre, pixels."""
DEPTH_TOLERANCE = 1e-3
"""Largest relative difference between a point's camera-frame z and its pixel's depth."""
RIGID_TOLERANCE = 1e-5
"""Largest deviation of ``R^T R`` from the identity (and of det R from 1)."""
TOOL_VIEW_MARGIN = 0.1
"""Slack (m) beyond the hand's own extent within which a camera must see some of the robot
around the reported tool position (the arm's links are seen, not only the fingers)."""
STATE_TOLERANCE = 1e-6
"""Largest change of a measured position or angle (m, rad) that counts as unchanged."""


@dataclass(frozen=True)
class Check:
    """One conformance check.

    Attributes:
        name: what was checked, e.g. ``"camera front: points match depth and K"``.
        passed: ``True``, ``False``, or ``None`` when it could not be run (skipped).
        detail: a sentence: what was found (why it failed, or why it was skipped).
    """

    name: str
    passed: bool | None
    detail: str = ""


@dataclass(frozen=True)
class Report:
    """The outcome of :func:`check_backend`.

    Attributes:
        backend: the backend's class name.
        task: the task it was checked on.
        checks: every check, in the order run.
    """

    backend: str
    task: str
    checks: tuple[Check, ...]

    @property
    def ok(self) -> bool:
        """No check failed (skipped ones do not count)."""
        return all(c.passed is not False for c in self.checks)

    @property
    def failures(self) -> tuple[Check, ...]:
        """The checks that failed."""
        return tuple(c for c in self.checks if c.passed is False)

    def __str__(self) -> str:
        marks = {True: "ok  ", False: "FAIL", None: "skip"}
        failed = len(self.failures)
        head = f"{self.backend} on {self.task!r}: " + (
            "conforms" if self.ok else f"{failed} of {len(self.checks)} checks failed"
        )
        lines = [head]
        for c in self.checks:
            lines.append(f"  {marks[c.passed]} {c.name}" + (f": {c.detail}" if c.detail else ""))
        return "\n".join(lines)


class _Checks:
    """Collects checks; never lets the backend's exceptions through."""

    def __init__(self) -> None:
        self.items: list[Check] = []

    def add(self, name: str, passed: bool | None, detail: str = "") -> bool:
        self.items.append(Check(name, passed, detail))
        return bool(passed)

    def run(self, name: str, test: Callable[[], str | None]) -> bool:
        """Run ``test``: it returns ``None`` when all is well, else why not."""
        try:
            problem = test()
        except Exception as exc:  # a conformance kit reports, it does not crash
            return self.add(name, False, f"raised {type(exc).__name__}: {exc}")
        return self.add(name, problem is None, problem or "")


def check_backend(
    backend: object,
    *,
    task: str,
    seed: int | None = 0,
    cameras: Sequence[str] | None = None,
    gripper: GripperGeometry | None = None,
) -> Report:
    """Check ``backend`` against the RobotBackend protocol (see the module docstring).

    Args:
        backend: the backend (version 1 is checked through :func:`hammr.backend_compat.adapt`,
            with ``gripper`` when it cannot say its own).
        task: a task name the backend loads (one of hammr's canonical names).
        seed: passed to ``load_task``.
        cameras: the cameras to check (``None``: all of ``backend.cameras()``).
        gripper: for a version-1 backend only.

    Returns:
        The report; it never raises for what the backend does.
    """
    checks = _Checks()
    name = type(backend).__name__
    try:
        robot = adapt(backend, gripper=gripper)
    except HammrError as exc:
        checks.add("is a RobotBackend", False, str(exc))
        return Report(name, task, tuple(checks.items))
    checks.add("is a RobotBackend", True)
    _declared(checks, robot, task)
    info: list[TaskInfo] = []

    def load() -> str | None:
        loaded = robot.load_task(task, seed=seed)
        if not isinstance(loaded, TaskInfo):
            return f"returned {type(loaded).__name__}, not a TaskInfo"
        info.append(loaded)
        if not 0 <= loaded.variation < max(1, loaded.num_variations):
            return f"variation {loaded.variation} outside [0, {loaded.num_variations})"
        variations = robot.task_variations(task)
        if variations and len(variations) != loaded.num_variations:
            return (
                f"task_variations lists {len(variations)} variations, TaskInfo says "
                f"{loaded.num_variations}"
            )
        return None

    if not checks.run(f"load_task({task!r})", load):
        return Report(name, task, tuple(checks.items))
    _frames(checks, robot, cameras)
    _refusals(checks, robot)
    _holding(checks, robot)
    _stop(checks, robot)
    return Report(name, task, tuple(checks.items))


def assert_conforms(backend: object, *, task: str, **options: Any) -> Report:
    """:func:`check_backend`, raising AssertionError with the whole report when a check fails
    (for pytest); returns the report otherwise."""
    report = check_backend(backend, task=task, **options)
    if not report.ok:
        raise AssertionError(str(report))
    return report


# --- declared members -------------------------------------------------------------------
def _declared(checks: _Checks, robot: RobotBackend, task: str) -> None:
    def version() -> str | None:
        v = robot.protocol_version
        return None if v == PROTOCOL_VERSION else f"speaks {v!r}, expected {PROTOCOL_VERSION}"

    def gripper() -> str | None:
        g = robot.gripper
        if not isinstance(g, GripperGeometry):
            return f"is {type(g).__name__}, not a GripperGeometry"
        values = {k: getattr(g, k) for k in g.__dataclass_fields__}
        bad = [k for k, v in values.items() if not (isinstance(v, Real) and math.isfinite(v))]
        if bad:
            return f"non-finite or non-numeric {', '.join(bad)}"
        if g.max_opening <= 0 or g.finger_width <= 0 or g.finger_depth <= 0:
            return "max_opening, finger_width and finger_depth must be positive (m)"
        if g.max_opening > 0.5:
            return f"max_opening {g.max_opening} m is not plausible (metres expected)"
        return None

    def capabilities() -> str | None:
        c = robot.capabilities
        if not isinstance(c, Capabilities):
            return f"is {type(c).__name__}, not Capabilities"
        if c.approach not in ("down", "any"):
            return f"approach {c.approach!r} is neither 'down' nor 'any'"
        if c.yaw_range is not None and not c.yaw_range[0] < c.yaw_range[1]:
            return f"yaw_range {c.yaw_range} is empty"
        if not 0 < c.default_speed <= c.max_speed:
            return f"speeds must satisfy 0 < default ({c.default_speed}) <= max ({c.max_speed})"
        if not c.position_tolerance > 0:
            return f"position_tolerance {c.position_tolerance} must be positive (m)"
        return None

    def variations() -> str | None:
        got = robot.task_variations(task)
        if not isinstance(got, tuple):
            return f"returned {type(got).__name__}, not a tuple"
        return None

    checks.run("protocol_version", version)
    checks.run("gripper geometry", gripper)
    checks.run("capabilities", capabilities)
    checks.run(f"task_variations({task!r})", variations)


# --- frames -----------------------------------------------------------------------------
def _frames(checks: _Checks, robot: RobotBackend, cameras: Sequence[str] | None) -> None:
    names: list[str] = []

    def listed() -> str | None:
        got = robot.cameras()
        if not isinstance(got, tuple) or not got or not all(isinstance(c, str) for c in got):
            return f"cameras() must be a non-empty tuple of names, got {got!r}"
        names.extend(got if cameras is None else [c for c in cameras if c in got])
        return None if names else f"none of {list(cameras or [])} is among {got}"

    if not checks.run("cameras()", listed):
        return
    for camera in names:
        observation: list[Observation] = []

        def observe(camera: str = camera, into: list[Observation] = observation) -> str | None:
            obs = robot.get_camera_observation(camera)
            if not isinstance(obs, Observation):
                return f"returned {type(obs).__name__}, not an Observation"
            into.append(obs)
            return _shapes(obs, camera)

        if not checks.run(f"camera {camera}: observation shapes", observe):
            continue
        obs = observation[0]
        checks.run(f"camera {camera}: T_base_camera is rigid", partial(_rigid, obs))
        checks.run(f"camera {camera}: intrinsics are a pinhole K", partial(_pinhole, obs))
        checks.run(
            f"camera {camera}: points match depth and K (pixel centres at integers)",
            partial(_consistent, obs),
        )
        _tool_in_view(checks, robot, obs)

    def unknown() -> str | None:
        return _refused(lambda: robot.get_camera_observation("no such camera"))

    checks.run("unknown camera refused", unknown)


def _shapes(obs: Observation, camera: str) -> str | None:
    if obs.camera != camera:
        return f"observation says camera {obs.camera!r}"
    rgb, depth, points = np.asarray(obs.rgb), np.asarray(obs.depth), np.asarray(obs.points)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        return f"rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}"
    h, w = rgb.shape[:2]
    if depth.shape != (h, w) or depth.dtype != np.float32:
        return f"depth must be ({h}, {w}) float32, got {depth.shape} {depth.dtype}"
    if points.shape != (h, w, 3) or points.dtype != np.float32:
        return f"points must be ({h}, {w}, 3) float32, got {points.shape} {points.dtype}"
    if np.asarray(obs.intrinsics).shape != (3, 3):
        return f"intrinsics must be 3 x 3, got {np.asarray(obs.intrinsics).shape}"
    if np.asarray(obs.T_base_camera).shape != (4, 4):
        return f"T_base_camera must be 4 x 4, got {np.asarray(obs.T_base_camera).shape}"
    if obs.robot_mask is not None:
        mask = np.asarray(obs.robot_mask)
        if mask.shape != (h, w) or mask.dtype != np.bool_:
            return f"robot_mask must be None or ({h}, {w}) bool, got {mask.shape} {mask.dtype}"
    if not np.all(np.isfinite(depth)) or np.any(depth < 0):
        return "depth must be finite and >= 0 (0 where nothing was hit)"
    return None


def _rigid(obs: Observation) -> str | None:
    t = np.asarray(obs.T_base_camera, dtype=float)
    r = t[:3, :3]
    if not np.all(np.isfinite(t)):
        return "has non-finite entries"
    if not np.allclose(t[3], (0.0, 0.0, 0.0, 1.0), atol=RIGID_TOLERANCE):
        return f"last row is {t[3].round(6).tolist()}, not [0, 0, 0, 1]"
    off = float(np.max(np.abs(r.T @ r - np.eye(3))))
    if off > RIGID_TOLERANCE:
        return f"rotation part is not orthonormal (R^T R off the identity by {off:.2e})"
    det = float(np.linalg.det(r))
    if abs(det - 1.0) > RIGID_TOLERANCE:
        return f"rotation has determinant {det:.6f} (a reflection?), not +1"
    return None


def _pinhole(obs: Observation) -> str | None:
    k = np.asarray(obs.intrinsics, dtype=float)
    if not np.all(np.isfinite(k)):
        return "has non-finite entries"
    if not np.allclose(k[2], (0.0, 0.0, 1.0)) or abs(k[1, 0]) > 1e-9:
        return f"must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]], got {k.round(4).tolist()}"
    if k[0, 0] <= 0 or k[1, 1] <= 0:
        return f"focal lengths must be positive, got fx={k[0, 0]}, fy={k[1, 1]}"
    h, w = obs.height, obs.width
    if not (-0.5 <= k[0, 2] <= w - 0.5 and -0.5 <= k[1, 2] <= h - 0.5):
        return f"principal point ({k[0, 2]}, {k[1, 2]}) lies outside the {w} x {h} image"
    return None


def _consistent(obs: Observation) -> str | None:
    depth = np.asarray(obs.depth, dtype=float)
    points = np.asarray(obs.points, dtype=float)
    valid = depth > 0.0
    finite = np.all(np.isfinite(points), axis=2)
    if np.any(finite & ~valid):
        return f"{int(np.sum(finite & ~valid))} pixels without depth have finite points (use NaN)"
    if np.any(valid & ~finite):
        return f"{int(np.sum(valid & ~finite))} pixels with depth have NaN points"
    if not np.any(valid):
        return None
    v, u = np.nonzero(valid)
    t = np.asarray(obs.T_base_camera, dtype=float)
    p_base = points[v, u]
    p_cam = (p_base - t[:3, 3]) @ t[:3, :3]  # R^T (p - t), row-wise
    z = p_cam[:, 2]
    rel = np.abs(z - depth[v, u]) / np.maximum(depth[v, u], 1e-9)
    if float(np.max(rel)) > DEPTH_TOLERANCE:
        return (
            f"a point's camera-frame z differs from its pixel's depth by up to "
            f"{100 * float(np.max(rel)):.2f} %"
        )
    k = np.asarray(obs.intrinsics, dtype=float)
    pu = k[0, 0] * p_cam[:, 0] / z + k[0, 1] * p_cam[:, 1] / z + k[0, 2]
    pv = k[1, 1] * p_cam[:, 1] / z + k[1, 2]
    du, dv = pu - u, pv - v
    error = float(np.max(np.hypot(du, dv)))
    if error > PIXEL_TOLERANCE:
        hint = ""
        half = [abs(abs(float(np.median(d))) - 0.5) < 0.1 for d in (du, dv)]
        if any(half):
            hint = (
                " (about half a pixel: the points were made with the principal point at "
                "W/2, H/2 while K says otherwise; pixel centres are at integers)"
            )
        return f"points project up to {error:.2f} px from their own pixels{hint}"
    return None


def _tool_in_view(checks: _Checks, robot: RobotBackend, obs: Observation) -> None:
    """Where the camera shows the robot (``robot_mask``), it is near the reported tool: the
    state and the point cloud speak of the same base frame. Skipped without a mask, or when
    the tool is out of the image or the robot unseen."""
    name = f"camera {obs.camera}: robot seen near the reported tool position"
    try:
        tool = np.asarray(_state(robot).tool_position, dtype=float).reshape(3)
        g = robot.gripper
    except Exception as exc:
        checks.add(name, False, f"raised {type(exc).__name__}: {exc}")
        return
    if obs.robot_mask is None:
        checks.add(name, None, "no robot_mask: the robot's pixels are unknown")
        return
    t = np.asarray(obs.T_base_camera, dtype=float)
    k = np.asarray(obs.intrinsics, dtype=float)
    p = (tool - t[:3, 3]) @ t[:3, :3]
    if p[2] <= 0:
        checks.add(name, None, "the tool is behind the camera")
        return
    u, v = k[0, 0] * p[0] / p[2] + k[0, 2], k[1, 1] * p[1] / p[2] + k[1, 2]
    if not (0 <= u <= obs.width - 1 and 0 <= v <= obs.height - 1):
        checks.add(name, None, "the tool is outside the image")
        return
    mask = np.asarray(obs.robot_mask, dtype=bool) & np.all(np.isfinite(obs.points), axis=2)
    if not np.any(mask):
        checks.add(name, None, "no robot pixel with depth in view")
        return
    reach = float(np.hypot(g.hand_half_length, g.hand_half_width)) + g.hand_clearance
    reach += TOOL_VIEW_MARGIN
    nearest = float(np.min(np.linalg.norm(np.asarray(obs.points)[mask] - tool, axis=1)))
    if nearest > reach:
        checks.add(
            name,
            False,
            f"the nearest robot point is {nearest:.3f} m from the reported tool position "
            f"(the hand reaches about {reach:.3f} m): are the points and the state in the same "
            "base frame?",
        )
        return
    checks.add(name, True, f"nearest robot point {nearest:.3f} m from the tool")


# --- refusals ---------------------------------------------------------------------------
def _state(robot: RobotBackend) -> RobotState:
    state = robot.get_state()
    if not isinstance(state, RobotState):
        raise TypeError(f"get_state() returned {type(state).__name__}, not a RobotState")
    return state


def _changed(before: RobotState, after: RobotState) -> str | None:
    pairs = (
        ("tool_position", before.tool_position, after.tool_position),
        ("joint_positions", before.joint_positions, after.joint_positions),
        ("tool_yaw", before.tool_yaw, after.tool_yaw),
        ("gripper_opening", before.gripper_opening, after.gripper_opening),
    )
    for label, a, b in pairs:
        diff = np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
        if not diff <= STATE_TOLERANCE:
            return f"{label} changed by {float(diff):.2e}"
    if before.holding != after.holding:
        return "holding changed"
    return None


def _refused(call: Callable[[], object]) -> str | None:
    try:
        call()
    except InvalidInputError:
        return None
    except Exception as exc:
        return f"raised {type(exc).__name__} ({exc}), not InvalidInputError"
    return "was accepted; it must raise InvalidInputError"


def _refusals(checks: _Checks, robot: RobotBackend) -> None:
    here = np.asarray(_safe_position(robot), dtype=float)
    x, y, z = (float(a) for a in here)
    caps = robot.capabilities
    cases: list[tuple[str, Callable[[], object]]] = [
        ("move to NaN", lambda: robot.move_to_position([x, float("nan"), z])),
        ("move to infinity", lambda: robot.move_to_position([float("inf"), y, z])),
        ("move to two numbers", lambda: robot.move_to_position([x, y])),
        ("move to a word", lambda: robot.move_to_position("home")),  # type: ignore[arg-type]
        ("move with NaN yaw", lambda: robot.move_to_position(here, yaw=float("nan"))),
        ("move with speed 0", lambda: robot.move_to_position(here, speed=0.0)),
        ("move with negative speed", lambda: robot.move_to_position(here, speed=-0.1)),
        ("move with NaN speed", lambda: robot.move_to_position(here, speed=float("nan"))),
        (
            "move faster than max_speed",
            lambda: robot.move_to_position(here, speed=2.0 * caps.max_speed),
        ),
        (
            "move with NaN approach",
            lambda: robot.move_to_position(here, approach=(0.0, float("nan"), -1.0)),
        ),
        ("reachable(NaN)", lambda: robot.reachable([x, y, float("nan")])),
    ]
    if caps.approach == "down" or caps.max_tilt < math.pi - 1e-6:
        up = (0.0, 0.0, 1.0)
        cases.append(("move pointing up", lambda: robot.move_to_position(here, approach=up)))
    if caps.yaw_range is None:
        cases.append(("yaw given to a fixed wrist", lambda: robot.move_to_position(here, yaw=0.0)))
    for word in ("release", "OPEN", "Open", "closed", "", "open "):
        cases.append((f"gripper word {word!r}", _gripper_call(robot, word)))
    cases.append(("gripper None", lambda: robot.control_gripper(None)))  # type: ignore[arg-type]
    for label, call in cases:

        def test(call: Callable[[], object] = call) -> str | None:
            before = _state(robot)
            problem = _refused(call)
            if problem is not None:
                return problem
            return _changed(before, _state(robot))

        checks.run(f"refused, state unchanged: {label}", test)


def _gripper_call(robot: RobotBackend, word: str) -> Callable[[], object]:
    return lambda: robot.control_gripper(word)


def _safe_position(robot: RobotBackend) -> np.ndarray:
    try:
        return np.asarray(robot.get_state().tool_position, dtype=float).reshape(3)
    except Exception:
        return np.array([0.4, 0.0, 0.3])


# --- holding and stop -------------------------------------------------------------------
def _holding(checks: _Checks, robot: RobotBackend) -> None:
    def opened() -> str | None:
        result = robot.control_gripper("open")
        if result.holding or _state(robot).holding:
            return "holding is true with the gripper open"
        return None

    def closed_on_nothing() -> str | None:
        result = robot.control_gripper("close")
        state = _state(robot)
        robot.control_gripper("open")
        if result.holding or state.holding:
            return (
                f"holding is true after closing on nothing (opening {result.opening:.4f} m): "
                "judge it from the fingers, not the command"
            )
        return None

    checks.run("holding false with the gripper open", opened)
    checks.run("holding false after closing on nothing", closed_on_nothing)


def _stop(checks: _Checks, robot: RobotBackend) -> None:
    def stop() -> str | None:
        before = _state(robot)
        robot.stop()
        return _changed(before, _state(robot))

    checks.run("stop() callable when idle, changing nothing", stop)
