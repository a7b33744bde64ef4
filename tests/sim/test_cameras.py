"""Cameras: intrinsics, poses in OpenCV axes, depth in metres, back-projection, lighting."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from hammr.sim import scene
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
