"""Camera images of the simulated scene: RGB, metric depth and a base-frame point cloud.

Conventions (those of :mod:`hammr.backend`):

* intrinsics ``K`` are a pinhole model with square pixels and the principal point at the image
  centre in pixel-index coordinates (pixel ``(u, v)`` is column ``u``, row ``v``, its centre at
  integer coordinates), so ``cx = (W - 1) / 2``, ``cy = (H - 1) / 2``;
* ``T_base_camera`` maps OpenCV camera coordinates (x right, y down, z forward) to the robot
  base frame; a MuJoCo camera looks along its -z with +y up, hence the axis flip;
* depth is the distance along the optical axis in metres, ``0.0`` where a ray hits nothing;
  the point cloud is ``NaN`` there;
* the robot mask is ``True`` where the pixel shows a geom of the robot (any body under the
  robot's root body ``panda_link0``: links, hand, fingers), from a segmentation render.
"""

from __future__ import annotations

import hashlib
import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.sim import robot, scene

__all__ = ["CameraRig", "depth_to_points", "intrinsics_matrix", "robot_geoms"]

_MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


def intrinsics_matrix(fovy_deg: float, width: int, height: int) -> NDArray[np.float64]:
    """``(3, 3)`` pinhole matrix of a camera with vertical field of view ``fovy_deg`` degrees."""
    f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def robot_geoms(model: mujoco.MjModel, root_body: str = robot.ROOT_BODY) -> NDArray[np.bool_]:
    """``(ngeom,)`` bool: which geoms belong to a body under ``root_body`` (the robot)."""
    root = model.body(root_body).id
    return np.asarray(model.body_rootid[model.geom_bodyid] == root, dtype=bool)


class CameraRig:
    """Renders the named cameras of one model at a fixed image size.

    Args:
        model: the compiled scene; its offscreen buffer must be at least ``width x height``.
        width, height: image size in pixels.
        base_position: world position of the robot base (base axes = world axes), metres.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        base_position: NDArray[np.float64] = scene.ROBOT_BASE_POS,
    ) -> None:
        self.model = model
        self.width = width
        self.height = height
        self._base = np.asarray(base_position, dtype=float)
        self._renderer: mujoco.Renderer | None = None
        self.names: tuple[str, ...] = tuple(
            model.camera(i).name for i in range(model.ncam) if model.camera(i).name
        )
        # The far clipping distance in metres; the depth buffer returns it where nothing is hit.
        self._far = float(model.vis.map.zfar * model.stat.extent)
        self._robot_geoms = robot_geoms(model)

    def _get_renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
        return self._renderer

    def adopt(self, previous: CameraRig) -> bool:
        """Take over ``previous``'s renderer when it can draw this model (same image size and
        the same meshes, textures and buffers: episodes of one scene family); ``True`` if it
        did. Building a renderer (a GL context, uploading every asset) costs a tenth of a
        second or more; a new layout of the same assets needs none of that.
        ``previous`` is left without a renderer either way only when it was adopted.
        """
        renderer = previous._renderer
        if (
            renderer is None
            or self._renderer is not None
            or (previous.width, previous.height) != (self.width, self.height)
            or _render_assets(previous.model) != _render_assets(self.model)
            or not hasattr(renderer, "_model")  # a mujoco whose Renderer cannot be rebound
        ):
            return False
        renderer._model = self.model
        renderer._scene = mujoco.MjvScene(self.model, maxgeom=renderer._scene.maxgeom)
        previous._renderer = None
        self._renderer = renderer
        return True

    def close(self) -> None:
        """Release the rendering context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def intrinsics(self, camera: str) -> NDArray[np.float64]:
        """``(3, 3)`` intrinsics of ``camera`` at this rig's image size."""
        return intrinsics_matrix(
            float(self.model.cam_fovy[self.model.camera(camera).id]), self.width, self.height
        )

    def T_base_camera(self, camera: str, data: mujoco.MjData) -> NDArray[np.float64]:
        """``(4, 4)`` pose of ``camera`` (OpenCV axes) in the base frame, from ``data``'s
        kinematics (call after ``mj_forward``/``mj_step``)."""
        cid = self.model.camera(camera).id
        T = np.eye(4)
        T[:3, :3] = data.cam_xmat[cid].reshape(3, 3) @ _MUJOCO_TO_OPENCV
        T[:3, 3] = data.cam_xpos[cid] - self._base
        return T

    def rgb(self, camera: str, data: mujoco.MjData) -> NDArray[np.uint8]:
        """``(H, W, 3)`` uint8 colour image."""
        renderer = self._get_renderer()
        renderer.update_scene(data, camera=camera)
        return np.array(renderer.render(), dtype=np.uint8)

    def depth(self, camera: str, data: mujoco.MjData) -> NDArray[np.float32]:
        """``(H, W)`` float32 depth along the optical axis, metres; 0 where nothing is hit."""
        renderer = self._get_renderer()
        renderer.update_scene(data, camera=camera)
        renderer.enable_depth_rendering()
        try:
            depth = np.array(renderer.render(), dtype=np.float32)
        finally:
            renderer.disable_depth_rendering()
        depth[depth >= 0.999 * self._far] = 0.0
        return depth

    def robot_mask(self, camera: str, data: mujoco.MjData) -> NDArray[np.bool_]:
        """``(H, W)`` bool, ``True`` where ``camera`` sees a geom of the robot."""
        renderer = self._get_renderer()
        renderer.update_scene(data, camera=camera)
        return self._segment(renderer)

    def _segment(self, renderer: mujoco.Renderer) -> NDArray[np.bool_]:
        renderer.enable_segmentation_rendering()
        try:
            segmentation = renderer.render()
        finally:
            renderer.disable_segmentation_rendering()
        ids = segmentation[..., 0]
        is_geom = (segmentation[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        return np.asarray(is_geom & self._robot_geoms[np.where(is_geom, ids, 0)], dtype=bool)

    def observe(self, camera: str, data: mujoco.MjData, *, mask: bool = True) -> Observation:
        """RGB, depth, base-frame point cloud, intrinsics and pose of ``camera``, and (with
        ``mask``) the robot mask; the scene is updated once for all renders."""
        renderer = self._get_renderer()
        renderer.update_scene(data, camera=camera)
        rgb = np.array(renderer.render(), dtype=np.uint8)
        renderer.enable_depth_rendering()
        try:
            depth = np.array(renderer.render(), dtype=np.float32)
        finally:
            renderer.disable_depth_rendering()
        depth[depth >= 0.999 * self._far] = 0.0
        robot_mask = self._segment(renderer) if mask else None
        K = self.intrinsics(camera)
        T = self.T_base_camera(camera, data)
        points = depth_to_points(depth, K, T)
        return Observation(
            camera=camera,
            rgb=rgb,
            depth=depth,
            points=points,
            intrinsics=K,
            T_base_camera=T,
            robot_mask=robot_mask,
        )


def _render_assets(model: mujoco.MjModel) -> str:
    """Digest of what a renderer uploads for ``model`` (meshes, textures, height fields, skins,
    buffer sizes): two models with one digest can share a renderer."""
    digest = hashlib.sha256()
    sizes = (
        model.nmesh,
        model.ntex,
        model.nhfield,
        model.nskin,
        model.nflex,
        model.vis.global_.offwidth,
        model.vis.global_.offheight,
        model.vis.quality.offsamples,
        model.vis.quality.shadowsize,
    )
    digest.update(repr(sizes).encode())
    for name in (
        "mesh_vert",
        "mesh_face",
        "mesh_normal",
        "mesh_texcoord",
        "tex_data",
        "tex_width",
        "tex_height",
        "hfield_data",
    ):
        digest.update(np.ascontiguousarray(getattr(model, name)).tobytes())
    return digest.hexdigest()


def depth_to_points(
    depth: NDArray[np.float32], K: NDArray[np.float64], T_base_camera: NDArray[np.float64]
) -> NDArray[np.float32]:
    """``(H, W, 3)`` float32 base-frame points (m) from a depth image; NaN where depth is 0."""
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    z = depth.astype(np.float64)
    x = (u - K[0, 2]) / K[0, 0] * z
    y = (v - K[1, 2]) / K[1, 1] * z
    p_camera = np.stack([x, y, z], axis=-1)
    p_base = p_camera @ T_base_camera[:3, :3].T + T_base_camera[:3, 3]
    p_base[depth <= 0.0] = np.nan
    return p_base.astype(np.float32)
