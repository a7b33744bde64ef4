"""Cameras: intrinsics, poses in OpenCV axes, depth in metres, back-projection, lighting."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from hammr.sim import robot, scene
from hammr.sim.cameras import CameraRig, depth_to_points, intrinsics_matrix
from hammr.sim.tasks.base import Layout, SceneObject

W, H = 320, 240
MARKER_WORLD = np.array([0.08, -0.12, scene.TABLE_HEIGHT + 0.10])
MARKER_RADIUS = 0.02


def _marker_layout() -> Layout:
    x, y, z = MARKER_WORLD
    white = scene.TABLE_HEIGHT + 0.025
    xml = f"""
    <body name="marker" pos="{x} {y} {z}">
      <geom type="sphere" size="{MARKER_RADIUS}" rgba="1 0 0 1" contype="0" conaffinity="0"/>
    </body>
    <body name="white_cube" pos="-0.1 0.15 {white}">
      <geom type="box" size="0.025 0.025 0.025" rgba="1 1 1 1"/>
    </body>"""
    return Layout(xml=xml, objects={"marker": SceneObject("marker", "sphere", "red", (0.02,) * 3)})


@pytest.fixture(scope="module")
def rig_and_data() -> tuple[CameraRig, mujoco.MjData]:
    model = scene.build_model(_marker_layout(), offscreen=(W, H))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rig = CameraRig(model, W, H)
    yield rig, data
    rig.close()


def test_intrinsics_from_field_of_view() -> None:
    K = intrinsics_matrix(40.0, 640, 480)
    assert K[0, 0] == K[1, 1] == pytest.approx(240.0 / math.tan(math.radians(20.0)))
    assert (K[0, 2], K[1, 2]) == (319.5, 239.5)
    assert K[2].tolist() == [0.0, 0.0, 1.0]


def test_camera_names(rig_and_data: tuple[CameraRig, mujoco.MjData]) -> None:
    rig, _ = rig_and_data
    assert set(scene.CAMERA_NAMES) <= set(rig.names)


@pytest.mark.parametrize("camera", scene.CAMERA_NAMES)
def test_pose_is_rigid_and_opencv(
    rig_and_data: tuple[CameraRig, mujoco.MjData], camera: str
) -> None:
    rig, data = rig_and_data
    T = rig.T_base_camera(camera, data)
    R = T[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    if camera != "wrist":
        # optical axis (camera +z) points down towards the table
        assert R[2, 2] < -0.4


def test_front_camera_is_rlbench_like(rig_and_data: tuple[CameraRig, mujoco.MjData]) -> None:
    rig, data = rig_and_data
    T = rig.T_base_camera("front", data)
    axis = T[:3, 2]
    assert math.degrees(math.asin(-axis[2])) == pytest.approx(25.0, abs=0.5)
    assert axis[0] < -0.85  # faces the robot (base -x)
    assert T[0, 3] > 0.8  # beyond the far side of the workspace
    assert rig.model.cam_fovy[rig.model.camera("front").id] == pytest.approx(40.0)


def _project(T: np.ndarray, K: np.ndarray, p_base: np.ndarray) -> tuple[np.ndarray, float]:
    p_cam = np.linalg.inv(T) @ np.append(p_base, 1.0)
    uv = K @ p_cam[:3]
    return uv[:2] / uv[2], float(p_cam[2])


@pytest.mark.parametrize("camera", ["front", "overhead"])
def test_workspace_is_in_view(rig_and_data: tuple[CameraRig, mujoco.MjData], camera: str) -> None:
    rig, data = rig_and_data
    T, K = rig.T_base_camera(camera, data), rig.intrinsics(camera)
    centre = scene.WORKSPACE_CENTRE - scene.ROBOT_BASE_POS
    corners = [
        centre + np.array([dx, dy, dz])
        for dx, dy, dz in itertools.product((-0.3, 0.35), (-0.45, 0.45), (0.0, 0.3))
    ]
    for p in corners:
        (u, v), depth = _project(T, K, p)
        assert depth > 0 and 0 <= u < W and 0 <= v < H, (camera, p, u, v)


@pytest.mark.parametrize("camera", ["front", "overhead"])
def test_known_point_projects_and_back_projects(
    rig_and_data: tuple[CameraRig, mujoco.MjData], camera: str
) -> None:
    rig, data = rig_and_data
    obs = rig.observe(camera, data)
    marker_base = MARKER_WORLD - scene.ROBOT_BASE_POS
    (u, v), z_centre = _project(obs.T_base_camera, obs.intrinsics, marker_base)
    rgb = obs.rgb.astype(int)
    red = (rgb[..., 0] > 120) & (rgb[..., 1] < 60) & (rgb[..., 2] < 60)
    rows, cols = np.nonzero(red)
    assert len(rows) > 10
    assert cols.mean() == pytest.approx(u, abs=1.0)
    assert rows.mean() == pytest.approx(v, abs=1.0)
    # depth at the marker's centre pixel: the near surface of the sphere, along the axis
    pixel = (round(v), round(u))
    assert obs.depth[pixel] == pytest.approx(z_centre - MARKER_RADIUS, abs=3e-3)
    # back through depth and the pose: a point on the sphere's surface
    p = obs.points[pixel].astype(float)
    assert np.linalg.norm(p - marker_base) == pytest.approx(MARKER_RADIUS, abs=3e-3)
    # every red pixel away from the (anti-aliased) rim back-projects onto the sphere
    inner = red.copy()
    inner[1:-1, 1:-1] &= red[:-2, 1:-1] & red[2:, 1:-1] & red[1:-1, :-2] & red[1:-1, 2:]
    surface = np.linalg.norm(obs.points[inner].astype(float) - marker_base, axis=1)
    assert np.all(np.abs(surface - MARKER_RADIUS) < 4e-3)


def test_depth_zero_and_points_nan_where_nothing_is_hit(
    rig_and_data: tuple[CameraRig, mujoco.MjData],
) -> None:
    rig, data = rig_and_data
    obs = rig.observe("front", data)
    empty = obs.depth == 0.0
    assert empty.any() and not empty.all()  # the view above the floor's far edge is empty
    assert np.isnan(obs.points[empty]).all()
    assert np.isfinite(obs.points[~empty]).all()
    assert obs.depth.dtype == np.float32 and obs.points.dtype == np.float32
    table = obs.points[~empty][:, 2]
    assert table.max() < 1.5 and table.min() > -scene.TABLE_HEIGHT - 0.01


def test_depth_to_points_inverts_projection() -> None:
    K = intrinsics_matrix(45.0, 8, 6)
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.2, 0.3]
    depth = np.full((6, 8), 2.0, dtype=np.float32)
    depth[0, 0] = 0.0
    points = depth_to_points(depth, K, T)
    assert np.isnan(points[0, 0]).all()
    np.testing.assert_allclose(
        points[3, 5], np.array([1.5 / K[0, 0] * 2, 0.5 / K[1, 1] * 2, 2.0]) + T[:3, 3], rtol=1e-6
    )


def test_white_does_not_saturate(rig_and_data: tuple[CameraRig, mujoco.MjData]) -> None:
    rig, data = rig_and_data
    rgb = rig.rgb("overhead", data).astype(int)
    white = (rgb.min(axis=-1) > 150) & (np.ptp(rgb, axis=-1) < 20)
    assert white.sum() > 20  # the white cube's top face is seen
    assert rgb[white].max() < 250


# --- the robot as the cameras see it ------------------------------------------------------------


@pytest.fixture(scope="module")
def home_rig() -> tuple[CameraRig, mujoco.MjData]:
    """The marker scene with the arm at its home posture (hand down over the table)."""
    model = scene.build_model(_marker_layout(), offscreen=(W, H))
    data = mujoco.MjData(model)
    for joint, q in zip(robot.ARM_JOINTS, robot.HOME_ARM_QPOS, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = q
    for joint in robot.FINGER_JOINTS:
        data.qpos[model.joint(joint).qposadr[0]] = robot.GRIPPER_OPEN
    mujoco.mj_forward(model, data)
    rig = CameraRig(model, W, H)
    yield rig, data
    rig.close()


def _hand_geoms(model: mujoco.MjModel) -> np.ndarray:
    bodies = {model.body(b).id for b in (robot.HAND_BODY, *robot.FINGER_BODIES)}
    return np.array([int(model.geom_bodyid[g]) in bodies for g in range(model.ngeom)])


@pytest.mark.parametrize("camera", scene.CAMERA_NAMES)
def test_hand_and_fingers_are_rendered(
    home_rig: tuple[CameraRig, mujoco.MjData], camera: str
) -> None:
    rig, data = home_rig
    model = rig.model
    hand = _hand_geoms(model)
    option = mujoco.MjvOption()  # the default render options
    assert all(option.geomgroup[int(g)] for g in model.geom_group[hand])
    renderer = mujoco.Renderer(model, H, W)
    try:
        renderer.update_scene(data, camera=camera)
        with_hand = renderer.render().copy()
        hidden = mujoco.MjvOption()
        for group in set(model.geom_group[hand].tolist()):
            hidden.geomgroup[group] = 0
        renderer.update_scene(data, camera=camera, scene_option=hidden)
        without_hand = renderer.render().copy()
    finally:
        renderer.close()
    changed = np.any(with_hand != without_hand, axis=-1)
    assert changed.sum() > 50, f"the hand is not seen by {camera}"


@pytest.mark.parametrize("camera", scene.CAMERA_NAMES)
def test_robot_mask_covers_the_robot_and_nothing_else(
    home_rig: tuple[CameraRig, mujoco.MjData], camera: str
) -> None:
    rig, data = home_rig
    obs = rig.observe(camera, data)
    mask = obs.robot_mask
    assert mask is not None and mask.shape == (H, W) and mask.dtype == bool
    assert mask.any()
    # Every masked pixel back-projects near a robot body; pixels off the mask do not lie on
    # the hand: the hand's geoms rendered alone fall inside the mask.
    bodies = [rig.model.body(b).id for b in robot.ROBOT_BODIES]
    origins = data.xpos[bodies] - scene.ROBOT_BASE_POS
    points = obs.points[mask & obs.valid].astype(float)
    nearest = np.min(np.linalg.norm(points[:, None, :] - origins[None], axis=-1), axis=1)
    assert nearest.max() < 0.25
    option = mujoco.MjvOption()
    hand = _hand_geoms(rig.model)
    only_hand_group = 5  # render the hand alone by moving its geoms to a group of their own
    saved = rig.model.geom_group.copy()
    rig.model.geom_group[hand] = only_hand_group
    option.geomgroup[:] = 0
    option.geomgroup[only_hand_group] = 1
    renderer = mujoco.Renderer(rig.model, H, W)
    try:
        renderer.update_scene(data, camera=camera, scene_option=option)
        renderer.enable_depth_rendering()
        alone = renderer.render()
    finally:
        renderer.close()
        rig.model.geom_group[:] = saved
    hand_pixels = alone < 0.999 * rig.model.vis.map.zfar * rig.model.stat.extent
    visible = hand_pixels & (np.abs(alone - obs.depth) < 1e-3)  # not hidden behind something
    assert visible.sum() > 20
    assert mask[visible].mean() > 0.99
    # The marker and the white cube are not the robot.
    marker_base = MARKER_WORLD - scene.ROBOT_BASE_POS
    (u, v), _ = _project(obs.T_base_camera, obs.intrinsics, marker_base)
    if camera != "wrist" and 0 <= u < W and 0 <= v < H:
        assert not mask[round(v), round(u)]


def test_observation_without_mask(home_rig: tuple[CameraRig, mujoco.MjData]) -> None:
    rig, data = home_rig
    assert rig.observe("front", data, mask=False).robot_mask is None
    np.testing.assert_array_equal(
        rig.robot_mask("overhead", data), rig.observe("overhead", data).robot_mask
    )
