"""The scene: a table, a floor, lights, cameras and the robot, built with ``mujoco.MjSpec``.

World frame: z up, metres. The floor is the plane ``z = 0``; the table top is the plane
``z = TABLE_HEIGHT``; tasks lay objects out around ``WORKSPACE_CENTRE`` on it. The robot base
stands on the table top at ``ROBOT_BASE_POS`` with its axes aligned with the world's, so a
base-frame point is the world point minus ``ROBOT_BASE_POS``.

The scene is data: its looks (lights, surface colours, camera poses, sensor noise) are one
:class:`SceneLook` value, :data:`NOMINAL_LOOK` by default and drawn by
:class:`hammr.sim.randomize.Randomizer` in a randomised world; a task's objects are
:class:`hammr.sim.parts.Body` values (``Layout.bodies``). :func:`build_spec` puts them into one
``MjSpec``; :func:`build_model` compiles it.

Cameras (MuJoCo cameras; :mod:`hammr.sim.cameras` reports them in OpenCV axes):

* ``front``: beyond the far side of the table, facing the robot, 25 degrees down, vertical
  field of view 40 degrees (as RLBench's front camera);
* ``overhead``: straight down onto the workspace;
* ``wrist``: on the hand, looking along the fingers (defined in :mod:`hammr.sim.robot`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.sim import robot
from hammr.sim.parts import add_body

if TYPE_CHECKING:  # the tasks import this module's constants; avoid the cycle at run time
    from hammr.sim.tasks.base import Layout

__all__ = [
    "CAMERA_NAMES",
    "FLOOR_GEOM",
    "NOMINAL_LOOK",
    "PHYSICS_TIMESTEP",
    "ROBOT_BASE_POS",
    "TABLE_GEOM",
    "TABLE_HALF_EXTENT",
    "TABLE_HEIGHT",
    "WORKSPACE_CENTRE",
    "CameraPose",
    "Light",
    "SceneLook",
    "build_model",
    "build_spec",
    "look_at_rotation",
]

TABLE_HEIGHT = 0.75
"""Height of the table top above the world origin (floor), metres."""
WORKSPACE_CENTRE = np.array([0.0, 0.0, TABLE_HEIGHT])
"""World point on the table top that task layouts are centred on, metres."""
ROBOT_BASE_POS = np.array([-0.40, 0.0, TABLE_HEIGHT])
"""World position of the robot base (on the table top), metres; base axes = world axes."""
TABLE_HALF_EXTENT = (0.75, 0.80)
"""Half lengths of the table top along world x and y, metres (centred on the world z axis)."""
TABLE_GEOM = "table_top"
FLOOR_GEOM = "floor"
FLOOR_HALF_EXTENT = 6.0
"""Half length of the square floor, metres (wide views see it beside and beyond the table)."""
FLOOR_CHECKER = 0.86
"""Brightness of the floor's darker checker squares relative to its lighter ones."""
PHYSICS_TIMESTEP = 0.002
"""Physics step, seconds."""
CAMERA_NAMES: tuple[str, ...] = ("front", "overhead", "wrist")
CAMERA_SAMPLES = 0
"""Multisamples per pixel of the cameras' colour images (MuJoCo's ``offsamples``; its default
is 4). None: each pixel shows the one surface at its centre, as the depth and segmentation
passes always have, so colour, depth and robot mask agree at every edge. Mesa's software
renderer draws a 640 x 480 colour frame in about a third of the time without multisampling
(12-20 ms against 34-45 ms on this project's 2-core machine); perception reads object
interiors and fitted geometry, not smoothed edges. Pictures for people (videos, the console's
live view) are drawn multisampled (``hammr.sim.cameras.PICTURE_SAMPLES``)."""

_TABLE_THICKNESS = 0.04
_FRONT_TARGET = np.array([-0.02, 0.0, TABLE_HEIGHT + 0.20])
_FRONT_DISTANCE = 1.85
_FRONT_PITCH = math.radians(25.0)

RGB = tuple[float, float, float]
Matrix3 = tuple[RGB, RGB, RGB]


@dataclass(frozen=True)
class Light:
    """A directional light.

    Attributes:
        name: light name.
        direction: world direction the light shines along (need not be unit).
        diffuse, specular: linear RGB intensities.
    """

    name: str
    direction: RGB
    diffuse: RGB
    specular: RGB = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class CameraPose:
    """A world camera.

    Attributes:
        name: camera name.
        position: world position, metres.
        rotation: world orientation as rows of a 3x3 matrix whose columns are the MuJoCo
            camera axes (x image right, y image up, z backwards from the view).
        fovy: vertical field of view, degrees.
    """

    name: str
    position: RGB
    rotation: Matrix3
    fovy: float


@dataclass(frozen=True)
class SceneLook:
    """Everything about how the scene looks and is sensed (not its physics).

    Attributes:
        lights: the directional lights.
        ambient, headlight: the ambient term and the headlight's diffuse, linear RGB.
        table_rgb, table_leg_rgb: colours of the table top and legs.
        floor_rgb: the floor's colour (its lighter checker squares; the darker ones are
            ``FLOOR_CHECKER`` times it). It tints a fixed grey checker texture, so every
            world has the same textures and a renderer serves them all.
        cameras: the world cameras (front, overhead).
        wrist_fovy: vertical field of view of the wrist camera, degrees.
        rgb_noise: standard deviation of Gaussian RGB noise, 8-bit levels (0: none).
        depth_noise: relative standard deviation of depth noise (0: none).
    """

    lights: tuple[Light, ...]
    ambient: RGB
    headlight: RGB
    table_rgb: RGB
    table_leg_rgb: RGB
    floor_rgb: RGB
    cameras: tuple[CameraPose, ...]
    wrist_fovy: float = 70.0
    rgb_noise: float = 0.0
    depth_noise: float = 0.0


def look_at_rotation(position: NDArray[np.float64], target: NDArray[np.float64]) -> Matrix3:
    """Rotation (rows; columns are MuJoCo camera axes) of a camera at ``position`` looking at
    ``target`` (world frame), z up."""
    forward = np.asarray(target, float) - np.asarray(position, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    R = np.column_stack([right, up, -forward])
    return tuple(tuple(float(v) for v in row) for row in R)  # type: ignore[return-value]


def _front_camera_pos() -> NDArray[np.float64]:
    offset = np.array([math.cos(_FRONT_PITCH), 0.0, math.sin(_FRONT_PITCH)]) * _FRONT_DISTANCE
    return _FRONT_TARGET + offset


_OVERHEAD_POS = WORKSPACE_CENTRE + np.array([0.0, 0.0, 1.45])
# Overhead: image right = world -y, image up = world +x, looking down.
_OVERHEAD_ROTATION: Matrix3 = ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0))

NOMINAL_LOOK = SceneLook(
    lights=(
        Light("top", (0.0, 0.0, -1.0), (0.40, 0.40, 0.40), (0.05, 0.05, 0.05)),
        Light("side", (-0.6, -0.3, -0.74), (0.16, 0.16, 0.16)),
    ),
    ambient=(0.25, 0.25, 0.25),
    headlight=(0.10, 0.10, 0.10),
    table_rgb=(0.60, 0.53, 0.45),
    table_leg_rgb=(0.30, 0.24, 0.18),
    floor_rgb=(0.42, 0.44, 0.46),
    cameras=(
        CameraPose(
            "front",
            tuple(float(v) for v in _front_camera_pos()),  # type: ignore[arg-type]
            look_at_rotation(_front_camera_pos(), _FRONT_TARGET),
            40.0,
        ),
        CameraPose(
            "overhead",
            tuple(float(v) for v in _OVERHEAD_POS),  # type: ignore[arg-type]
            _OVERHEAD_ROTATION,
            50.0,
        ),
    ),
)
"""The nominal world's looks (the values hammr's own tasks were built under)."""


def _quat(rotation: Matrix3) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rotation, dtype=float).reshape(9))
    return [float(q) for q in quat]


def _add_table(spec: mujoco.MjSpec, look: SceneLook) -> None:
    hx, hy = TABLE_HALF_EXTENT
    t = _TABLE_THICKNESS / 2
    table = spec.worldbody.add_body(name="table", pos=[0.0, 0.0, 0.0])
    table.add_geom(
        name=TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, t],
        pos=[0.0, 0.0, TABLE_HEIGHT - t],
        rgba=[*look.table_rgb, 1.0],
        condim=4,
        friction=[1.0, 0.005, 0.0001],
        solref=[0.01, 1.0],
        solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
    )
    leg = (TABLE_HEIGHT - 2 * t) / 2
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        table.add_geom(
            name=f"table_leg{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.03, 0.03, leg],
            pos=[sx * (hx - 0.06), sy * (hy - 0.06), leg],
            rgba=[*look.table_leg_rgb, 1.0],
            contype=0,
            conaffinity=0,
        )


def _add_dressing(spec: mujoco.MjSpec, look: SceneLook) -> None:
    """Floor, lights and the world cameras."""
    spec.add_texture(
        name="floor_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[1.0, 1.0, 1.0],
        rgb2=[FLOOR_CHECKER] * 3,
        width=256,
        height=256,
    )
    floor = spec.add_material(name="floor", texrepeat=[16.0, 16.0], rgba=[*look.floor_rgb, 1.0])
    floor.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_tex"
    spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[FLOOR_HALF_EXTENT, FLOOR_HALF_EXTENT, 0.05],
        material="floor",
        contype=0,
        conaffinity=0,
    )
    for light in look.lights:
        direction = np.asarray(light.direction, dtype=float)
        spec.worldbody.add_light(
            name=light.name,
            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
            pos=list(-2.5 * direction / np.linalg.norm(direction) + np.array([0, 0, 0.8])),
            dir=list(direction),
            diffuse=list(light.diffuse),
            specular=list(light.specular),
            castshadow=False,
        )
    for camera in look.cameras:
        spec.worldbody.add_camera(
            name=camera.name,
            pos=list(camera.position),
            quat=_quat(camera.rotation),
            fovy=float(camera.fovy),
        )


def build_spec(
    layout: Layout | None = None,
    *,
    offscreen: tuple[int, int] = (640, 480),
    scene_dressing: bool = True,
    look: SceneLook = NOMINAL_LOOK,
) -> mujoco.MjSpec:
    """The ``MjSpec`` of robot + table (+ floor, lights and cameras) + ``layout``.

    Args:
        layout: the task's objects; ``None`` gives the empty scene.
        offscreen: largest (width, height) in pixels that cameras will render at.
        scene_dressing: include floor, lights and the world cameras (off for the IK model).
        look: lights, colours, camera poses (the randomiser's draw, or the nominal one).
    """
    legacy_body = layout.xml if layout is not None else ""
    legacy_assets = layout.assets if layout is not None else ""
    if legacy_body or legacy_assets:  # a task of one's own written as MJCF
        spec = mujoco.MjSpec.from_string(
            '<mujoco model="hammr_scene"><compiler angle="radian" autolimits="true"/>'
            f"<asset>{legacy_assets}</asset><worldbody>{legacy_body}</worldbody></mujoco>"
        )
    else:
        spec = mujoco.MjSpec()
        spec.modelname = "hammr_scene"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    robot.add_panda(spec, ROBOT_BASE_POS)
    spec.option.timestep = PHYSICS_TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.stat.extent = 2.0
    spec.stat.center = [0.0, 0.0, 0.8]
    width, height = offscreen
    spec.visual.global_.offwidth = max(width, 640)
    spec.visual.global_.offheight = max(height, 480)
    spec.visual.headlight.ambient = list(look.ambient)
    spec.visual.headlight.diffuse = list(look.headlight)
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.map.znear = 0.005
    spec.visual.map.zfar = 20.0
    spec.visual.quality.offsamples = CAMERA_SAMPLES
    spec.camera("wrist").fovy = float(look.wrist_fovy)
    if scene_dressing:
        _add_dressing(spec, look)
    _add_table(spec, look)
    if layout is not None:
        for body in layout.bodies:
            add_body(spec.worldbody, body)
    return spec


def build_model(
    layout: Layout | None = None,
    *,
    offscreen: tuple[int, int] = (640, 480),
    scene_dressing: bool = True,
    look: SceneLook = NOMINAL_LOOK,
) -> mujoco.MjModel:
    """Compile :func:`build_spec` into an ``MjModel``.

    Raises:
        ValueError: from MuJoCo when the layout does not compile (with its message).
    """
    spec = build_spec(layout, offscreen=offscreen, scene_dressing=scene_dressing, look=look)
    return spec.compile()
