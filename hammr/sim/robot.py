"""The simulated Franka-Panda-like arm, written in MJCF with primitive geometry.

Kinematics, joint ranges, masses and gains follow the Franka Panda (MuJoCo Menagerie's model);
the geometry is our own capsules and boxes. Every geom is rendered: the arm's visual capsules
in group 1, the hand's and fingers' collision boxes (which are also what the cameras show of
the hand) in group 2, both shown by MuJoCo's default render options. The arm is
gravity-compensated and driven by joint position servos; the two fingers are coupled by a
fixed tendon and driven by one position servo on it (kp 800, strong enough to hold a 1 kg
block by friction).

Frames: the robot's own frame is the base frame (x forward, y left, z up, metres). Every hinge
axis is its link's local z. The tool-centre-point site ``tcp`` sits on the hand between the
finger-pad centres, 0.1034 m from the hand origin along hand +z; the finger-opening axis is
hand +y, and at the home posture the hand points straight down with the opening axis along
base +x (tool yaw 0).

Names are prefixed with ``panda_`` so that task layouts cannot clash with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hammr.backend import GripperGeometry

__all__ = [
    "ARM_JOINTS",
    "FINGER_BODIES",
    "FINGER_JOINTS",
    "GRIPPER_ACTUATOR",
    "GRIPPER_CLOSED",
    "GRIPPER_GEOMETRY",
    "GRIPPER_OPEN",
    "HAND_BODY",
    "HAND_COLLISION_GEOMS",
    "HOME_ARM_QPOS",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "LEFT_FINGER_BODY",
    "LEFT_PAD_GEOM",
    "RIGHT_FINGER_BODY",
    "RIGHT_PAD_GEOM",
    "ROBOT_BODIES",
    "ROOT_BODY",
    "TCP_OFFSET",
    "TCP_SITE",
    "TIP_OFFSET",
    "VELOCITY_LIMITS",
    "RobotMjcf",
    "panda_mjcf",
    "robot_xml",
]

ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The seven arm hinges, base to wrist."""
FINGER_JOINTS: tuple[str, str] = ("panda_finger_joint1", "panda_finger_joint2")
"""The two finger slides (m); each opens 0 to 0.04, so the pad opening is their sum."""

JOINT_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
"""Arm joint lower limits, radians."""
JOINT_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
"""Arm joint upper limits, radians."""
VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
"""Arm joint speed limits, rad/s (Franka's figures)."""
HOME_ARM_QPOS = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])
"""Home posture of the arm, radians: the hand points down, opening axis along base +x."""

GRIPPER_OPEN = 0.04
"""Finger-slide (and tendon) target when open, m: a pad opening of 0.08 m."""
GRIPPER_CLOSED = 0.0
"""Finger-slide target when closed, m."""

TCP_SITE = "panda_tcp"
TCP_OFFSET = 0.1034
"""Distance of the tool centre point from the hand origin along hand +z, metres."""
TIP_OFFSET = 0.0584 + 0.045 + 0.009 - TCP_OFFSET
"""How far the fingertips (finger origin 0.0584 + tip geom centre 0.045 + its half height
0.009 along hand +z) reach below the tool centre point, metres."""
GRIPPER_GEOMETRY = GripperGeometry(
    max_opening=2 * GRIPPER_OPEN,
    finger_width=0.021,
    finger_depth=0.020,
    tip_offset=TIP_OFFSET,
    hand_half_length=0.095,
    hand_half_width=0.025,
    hand_clearance=0.045,
)
"""The simulated hand as the RobotBackend protocol describes it (m)."""
HAND_BODY = "panda_hand"
LEFT_FINGER_BODY = "panda_left_finger"
RIGHT_FINGER_BODY = "panda_right_finger"
FINGER_BODIES: tuple[str, str] = (LEFT_FINGER_BODY, RIGHT_FINGER_BODY)
LEFT_PAD_GEOM = "panda_left_pad"
RIGHT_PAD_GEOM = "panda_right_pad"
GRIPPER_ACTUATOR = "panda_gripper"
HAND_COLLISION_GEOMS: tuple[str, ...] = (
    "panda_hand_col",
    "panda_left_finger_col",
    "panda_left_tip_col",
    LEFT_PAD_GEOM,
    "panda_right_finger_col",
    "panda_right_tip_col",
    RIGHT_PAD_GEOM,
)
"""Geoms of the hand and fingers that collide with the world (and that IK keeps off the table)."""
ROOT_BODY = "panda_link0"
"""The robot's root body: every robot geom hangs under it (cameras' robot masks use it)."""
ROBOT_BODIES: tuple[str, ...] = (
    *(f"panda_link{i}" for i in range(8)),
    HAND_BODY,
    LEFT_FINGER_BODY,
    RIGHT_FINGER_BODY,
)

# (kp, kv, force limit) per arm joint, as on the Franka Panda.
_ARM_GAINS = [(4500, 450, 87), (4500, 450, 87), (3500, 350, 87), (3500, 350, 87)] + [
    (2000, 200, 12)
] * 3


@dataclass(frozen=True)
class RobotMjcf:
    """MJCF fragments of the robot, to be placed into the matching sections of one model.

    Attributes:
        default: elements inside ``<default>`` (the ``panda*`` classes).
        asset: elements inside ``<asset>`` (materials).
        body: the robot's root body, to go inside ``<worldbody>``.
        tendon: elements inside ``<tendon>`` (the finger coupling).
        equality: elements inside ``<equality>``.
        actuator: elements inside ``<actuator>``: 7 joint servos then the gripper servo.
    """

    default: str
    asset: str
    body: str
    tendon: str
    equality: str
    actuator: str


def _fmt(values: np.ndarray | tuple[float, ...] | list[float]) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _finger(side: str, sign: int) -> str:
    """One finger body; the right one is the left one turned 180 degrees about hand z."""
    quat = "1 0 0 0" if sign > 0 else "0 0 0 1"
    joint = FINGER_JOINTS[0] if sign > 0 else FINGER_JOINTS[1]
    # Finger frame: slides along +y (outwards); the pad's inner face is at y = 0, so the pad
    # opening equals the sum of the two slide positions.
    return f"""
        <body name="panda_{side}_finger" pos="0 0 0.0584" quat="{quat}" gravcomp="1">
          <inertial pos="0 0.012 0.03" mass="0.015" diaginertia="2.4e-6 2.4e-6 1.0e-6"/>
          <joint name="{joint}" class="panda_finger" type="slide" axis="0 1 0" range="0 0.04"/>
          <geom name="panda_{side}_finger_col" class="panda_col" type="box"
                size="0.0105 0.008 0.018" pos="0 0.012 0.018"/>
          <geom name="panda_{side}_tip_col" class="panda_col" type="box"
                size="0.0095 0.005 0.009" pos="0 0.013 0.045"/>
          <geom name="panda_{side}_pad" class="panda_pad" type="box"
                size="0.0085 0.004 0.009" pos="0 0.004 0.045"/>
        </body>"""


def panda_mjcf(base_pos: np.ndarray | tuple[float, float, float]) -> RobotMjcf:
    """The robot's MJCF fragments with its base placed at ``base_pos`` (world frame, metres).

    The base frame's axes are the world's; only the origin is shifted.
    """
    default = """
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1"/>
      <geom type="capsule" contype="0" conaffinity="0" group="1" density="0"
            material="panda_white"/>
      <default class="panda_col">
        <geom contype="2" conaffinity="1" group="2" condim="4" friction="1 0.005 0.0001"
              solref="0.01 1" solimp="0.95 0.99 0.001" density="0" material="panda_dark"/>
      </default>
      <default class="panda_pad">
        <geom contype="2" conaffinity="1" group="2" condim="4" friction="1.5 0.005 0.0001"
              solref="0.01 1" solimp="0.95 0.99 0.001" priority="1" density="0"
              material="panda_pad"/>
      </default>
      <default class="panda_finger">
        <joint armature="0.01" damping="20"/>
      </default>
    </default>"""
    asset = """
    <material name="panda_white" rgba="0.92 0.92 0.92 1"/>
    <material name="panda_dark" rgba="0.22 0.22 0.24 1"/>
    <material name="panda_pad" rgba="0.1 0.1 0.1 1"/>"""

    body = f"""
    <body name="panda_link0" childclass="panda" pos="{_fmt(tuple(base_pos))}">
      <inertial pos="-0.041 0 0.05" mass="0.629769" diaginertia="0.00315 0.00388 0.00429"/>
      <geom type="cylinder" size="0.075 0.07" pos="0 0 0.07" material="panda_dark"/>
      <body name="panda_link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0 -0.032 -0.068" mass="4.970684" diaginertia="0.70337 0.70661 0.0091170"/>
        <joint name="panda_joint1" range="-2.8973 2.8973"/>
        <geom fromto="0 0 -0.19 0 0 -0.03" size="0.06"/>
        <geom type="cylinder" fromto="0 -0.065 0 0 0.065 0" size="0.06"/>
        <body name="panda_link2" quat="1 -1 0 0" gravcomp="1">
          <inertial pos="0 -0.07 0.032" mass="0.646926" diaginertia="0.0079620 0.028110 0.025995"/>
          <joint name="panda_joint2" range="-1.7628 1.7628"/>
          <geom fromto="0 0 0 0 -0.2 0" size="0.06"/>
          <body name="panda_link3" pos="0 -0.316 0" quat="1 1 0 0" gravcomp="1">
            <inertial pos="0.044 0.025 -0.038" mass="3.228604"
                      diaginertia="0.037242 0.036155 0.010830"/>
            <joint name="panda_joint3" range="-2.8973 2.8973"/>
            <geom fromto="0 0 -0.12 0 0 0" size="0.057"/>
            <geom fromto="0 0 0 0.0825 0 0" size="0.055"/>
            <body name="panda_link4" pos="0.0825 0 0" quat="1 1 0 0" gravcomp="1">
              <inertial pos="-0.039 0.073 0.028" mass="3.587895"
                        diaginertia="0.025853 0.019552 0.028323"/>
              <joint name="panda_joint4" range="-3.0718 -0.0698"/>
              <geom type="cylinder" fromto="0 0 -0.06 0 0 0.06" size="0.056"
                    material="panda_dark"/>
              <geom fromto="0 0 0 -0.0825 0.12 0" size="0.055"/>
              <body name="panda_link5" pos="-0.0825 0.384 0" quat="1 -1 0 0" gravcomp="1">
                <inertial pos="0 0.038 -0.11" mass="1.225946"
                          diaginertia="0.035549 0.029474 0.008627"/>
                <joint name="panda_joint5" range="-2.8973 2.8973"/>
                <geom fromto="0 0 -0.26 0 0 -0.06" size="0.05"/>
                <geom type="cylinder" fromto="0 -0.05 0 0 0.05 0" size="0.052"/>
                <body name="panda_link6" quat="1 1 0 0" gravcomp="1">
                  <inertial pos="0.051 0.009 0.011" mass="1.666555"
                            diaginertia="0.001964 0.004354 0.005433"/>
                  <joint name="panda_joint6" range="-0.0175 3.7525"/>
                  <geom type="cylinder" fromto="0 0 -0.05 0 0 0.05" size="0.05"/>
                  <geom fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="panda_link7" pos="0.088 0 0" quat="1 1 0 0" gravcomp="1">
                    <inertial pos="0 0 0.079" mass="0.735522"
                              diaginertia="0.012516 0.010027 0.004815"/>
                    <joint name="panda_joint7" range="-2.8973 2.8973"/>
                    <geom type="cylinder" fromto="0 0 -0.03 0 0 0.1" size="0.045"
                          material="panda_dark"/>
                    <body name="panda_hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834"
                          gravcomp="1">
                      <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.0025 0.0023 0.00072"/>
                      <geom name="panda_hand_col" class="panda_col" type="box"
                            size="0.025 0.095 0.028" pos="0 0 0.03" material="panda_white"/>
                      <geom type="cylinder" size="0.04 0.006" pos="0 0 0.004"
                            material="panda_dark"/>
                      <site name="{TCP_SITE}" pos="0 0 {TCP_OFFSET}" size="0.004" group="4"
                            rgba="1 0 0 1"/>
                      <camera name="wrist" pos="0.065 0 0.02" xyaxes="0 1 0 0.985 0 0.174"
                              fovy="70"/>
                      {_finger("left", 1)}
                      {_finger("right", -1)}
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""

    tendon = f"""
    <fixed name="panda_split">
      <joint joint="{FINGER_JOINTS[0]}" coef="0.5"/>
      <joint joint="{FINGER_JOINTS[1]}" coef="0.5"/>
    </fixed>"""
    equality = f"""
    <joint joint1="{FINGER_JOINTS[0]}" joint2="{FINGER_JOINTS[1]}" solimp="0.95 0.99 0.001"
           solref="0.005 1"/>"""

    servos = []
    for joint, (kp, kv, force), lo, hi in zip(
        ARM_JOINTS, _ARM_GAINS, JOINT_LOWER, JOINT_UPPER, strict=True
    ):
        servos.append(
            f'<general name="{joint}_servo" joint="{joint}" gainprm="{kp}" '
            f'biasprm="0 -{kp} -{kv}" biastype="affine" ctrlrange="{lo} {hi}" '
            f'forcerange="-{force} {force}"/>'
        )
    servos.append(
        f'<general name="{GRIPPER_ACTUATOR}" tendon="panda_split" gainprm="800" '
        f'biasprm="0 -800 -20" biastype="affine" ctrlrange="0 0.04" forcerange="-100 100"/>'
    )
    actuator = "\n    ".join(servos)
    return RobotMjcf(default, asset, body, tendon, equality, actuator)


def robot_xml(
    base_pos: np.ndarray | tuple[float, float, float],
    extra_body: str = "",
    extra_assets: str = "",
) -> str:
    """A whole MJCF model holding only the robot (base at ``base_pos``, world frame, m), from
    which the scene's ``MjSpec`` starts; ``extra_body`` and ``extra_assets`` are raw MJCF
    elements for ``<worldbody>`` and ``<asset>`` (a task of one's own written as MJCF)."""
    panda = panda_mjcf(base_pos)
    return f"""<mujoco model="hammr_scene">
  <compiler angle="radian" autolimits="true"/>
  <default>{panda.default}
  </default>
  <asset>{panda.asset}
    {extra_assets}
  </asset>
  <worldbody>
    {panda.body}
    {extra_body}
  </worldbody>
  <tendon>{panda.tendon}
  </tendon>
  <equality>{panda.equality}
  </equality>
  <actuator>
    {panda.actuator}
  </actuator>
</mujoco>"""
