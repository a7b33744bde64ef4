"""The scene: a table, lights, cameras and the robot, composed with a task layout into one model.

World frame: z up, metres. The table top is the plane ``z = TABLE_HEIGHT``; tasks lay objects
out around ``WORKSPACE_CENTRE`` on it. The robot base stands on the table top at
``ROBOT_BASE_POS`` with its axes aligned with the world's, so a base-frame point is the world
point minus ``ROBOT_BASE_POS``.

Cameras (MuJoCo cameras; :mod:`hammr.sim.cameras` reports them in OpenCV axes):

* ``front``: beyond the far side of the table, facing the robot, 25 degrees down, vertical
  field of view 40 degrees (as RLBench's front camera);
* ``overhead``: straight down onto the workspace;
* ``wrist``: on the hand, looking along the fingers (defined in :mod:`hammr.sim.robot`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.sim import robot

if TYPE_CHECKING:  # the tasks import this module's constants; avoid the cycle at run time
    from hammr.sim.tasks.base import Layout

__all__ = [
    "CAMERA_NAMES",
    "PHYSICS_TIMESTEP",
    "ROBOT_BASE_POS",
    "TABLE_GEOM",
    "TABLE_HALF_EXTENT",
    "TABLE_HEIGHT",
    "WORKSPACE_CENTRE",
    "build_model",
    "build_xml",
    "look_at_xyaxes",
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
PHYSICS_TIMESTEP = 0.002
"""Physics step, seconds."""
CAMERA_NAMES: tuple[str, ...] = ("front", "overhead", "wrist")

_TABLE_THICKNESS = 0.04
_FRONT_TARGET = np.array([-0.02, 0.0, TABLE_HEIGHT + 0.20])
_FRONT_DISTANCE = 1.85
_FRONT_PITCH = math.radians(25.0)


def look_at_xyaxes(position: NDArray[np.float64], target: NDArray[np.float64]) -> str:
    """MJCF ``xyaxes`` of a camera at ``position`` looking at ``target`` (world frame), z up.

    A MuJoCo camera looks along its -z axis with +y up in the image; the returned string lists
    its x (image right) and y (image up) axes in world coordinates.
    """
    forward = np.asarray(target, float) - np.asarray(position, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return " ".join(f"{v:.6f}" for v in (*right, *up))


def _front_camera_pos() -> NDArray[np.float64]:
    offset = np.array([math.cos(_FRONT_PITCH), 0.0, math.sin(_FRONT_PITCH)]) * _FRONT_DISTANCE
    return _FRONT_TARGET + offset


def _table_xml() -> str:
    hx, hy = TABLE_HALF_EXTENT
    t = _TABLE_THICKNESS / 2
    legs = []
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        x, y = sx * (hx - 0.06), sy * (hy - 0.06)
        legs.append(
            f'<geom name="table_leg{i}" type="box" size="0.03 0.03 {(TABLE_HEIGHT - 2 * t) / 2}" '
            f'pos="{x} {y} {(TABLE_HEIGHT - 2 * t) / 2}" material="table_leg" contype="0" '
            f'conaffinity="0"/>'
        )
    return f"""
    <body name="table" pos="0 0 0">
      <geom name="{TABLE_GEOM}" type="box" size="{hx} {hy} {t}" pos="0 0 {TABLE_HEIGHT - t}"
            material="table" condim="4" friction="1 0.005 0.0001" solref="0.01 1"
            solimp="0.95 0.99 0.001"/>
      {"".join(legs)}
    </body>"""


def build_xml(
    layout: Layout | None = None,
    *,
    offscreen: tuple[int, int] = (640, 480),
    scene_dressing: bool = True,
) -> str:
    """The MJCF text of robot + table (+ lights, floor and cameras) + ``layout``.

    Args:
        layout: the task's objects; ``None`` gives the empty scene.
        offscreen: largest (width, height) in pixels that cameras will render at.
        scene_dressing: include floor, lights and the world cameras (off for the IK model).
    """
    panda = robot.panda_mjcf(ROBOT_BASE_POS)
    width, height = offscreen
    front_pos = _front_camera_pos()
    overhead_pos = WORKSPACE_CENTRE + np.array([0.0, 0.0, 1.45])
    dressing = ""
    if scene_dressing:
        dressing = f"""
    <light name="top" directional="true" pos="0 0 3" dir="0 0 -1" diffuse="0.40 0.40 0.40"
           specular="0.05 0.05 0.05" castshadow="false"/>
    <light name="side" directional="true" pos="2 1 2.5" dir="-0.6 -0.3 -0.74"
           diffuse="0.16 0.16 0.16" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="2.2 2.2 0.05" material="floor" contype="0"
          conaffinity="0"/>
    <camera name="front" pos="{" ".join(f"{v:.6f}" for v in front_pos)}"
            xyaxes="{look_at_xyaxes(front_pos, _FRONT_TARGET)}" fovy="40"/>
    <camera name="overhead" pos="{" ".join(f"{v:.6f}" for v in overhead_pos)}"
            xyaxes="0 -1 0 1 0 0" fovy="50"/>"""
    layout_xml = layout.xml if layout is not None else ""
    layout_assets = layout.assets if layout is not None else ""
    return f"""<mujoco model="hammr_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{PHYSICS_TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <statistic extent="2" center="0 0 0.8"/>
  <visual>
    <global offwidth="{max(width, 640)}" offheight="{max(height, 480)}"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.10 0.10 0.10" specular="0 0 0"/>
    <map znear="0.005" zfar="20"/>
  </visual>
  <default>{panda.default}
  </default>
  <asset>{panda.asset}
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.42 0.44 0.46"
             rgb2="0.36 0.38 0.40" width="256" height="256"/>
    <material name="floor" texture="floor_tex" texrepeat="6 6"/>
    <material name="table" rgba="0.60 0.53 0.45 1"/>
    <material name="table_leg" rgba="0.30 0.24 0.18 1"/>
    {layout_assets}
  </asset>
  <worldbody>{dressing}
    {_table_xml()}
    {panda.body}
    {layout_xml}
  </worldbody>
  <tendon>{panda.tendon}
  </tendon>
  <equality>{panda.equality}
  </equality>
  <actuator>
    {panda.actuator}
  </actuator>
</mujoco>"""


def build_model(
    layout: Layout | None = None,
    *,
    offscreen: tuple[int, int] = (640, 480),
    scene_dressing: bool = True,
) -> mujoco.MjModel:
    """Compile :func:`build_xml` into an ``MjModel``.

    Raises:
        ValueError: from MuJoCo when the layout's MJCF does not compile (with its message).
    """
    return mujoco.MjModel.from_xml_string(
        build_xml(layout, offscreen=offscreen, scene_dressing=scene_dressing)
    )
