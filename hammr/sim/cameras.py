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

Each observation draws two passes of one scene at once: the colour image in the calling thread
and the flat pass (depth and segmentation, then the point cloud) in a thread of the rig's own,
whose GL context is current there only (headless rendering: ``MUJOCO_GL=egl`` or ``osmesa``;
otherwise both are drawn in the calling thread). With Mesa's software renderer (llvmpipe) one
pass rasterises at a time, but each pass's reading back and arithmetic overlap the other's
drawing.

Pictures for people (:meth:`CameraRig.picture`: videos, the console's live view) come from a
third renderer of the same view, multisampled (``PICTURE_SAMPLES``), whose edges are smooth;
observations keep the model's own multisampling (``hammr.sim.scene.CAMERA_SAMPLES``: none).

A camera's frame is drawn only when what it would draw has changed: rendering is a function of
the abstract scene MuJoCo builds for the camera (``mjv_updateScene``: every geom's pose, size,
colour and material, the lights, the camera), so when that scene is exactly the one of the
camera's last frame, the last frame is handed out again (as new arrays). Anything that moved,
changed colour or was lit differently, by the physics or by a hand writing ``qpos`` or the
model, draws anew.
"""

from __future__ import annotations

import copy
import math
import sys
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation
from hammr.sim import robot, scene
from hammr.sim.render_digest import render_assets_digest, scene_digest

__all__ = [
    "PICTURE_SAMPLES",
    "CameraRig",
    "depth_to_points",
    "intrinsics_matrix",
    "robot_geoms",
]

PICTURE_SAMPLES = 4
"""Multisamples per pixel of the pictures drawn for people (videos, the console's live view):
smooth edges. The observations' colour images have the model's own (``scene.CAMERA_SAMPLES``:
none, as a depth or segmentation pass)."""

_MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])

_T = TypeVar("_T")
_Flat = tuple[NDArray[np.float32], NDArray[np.bool_] | None, NDArray[np.float32] | None]
"""What the flat pass gives: depth, robot mask (or ``None``), point cloud (or ``None``)."""


def _headless() -> bool:
    """Whether MuJoCo renders through EGL or OSMesa, whose contexts may be made current in any
    thread (a GLFW window may belong to the main thread only)."""
    from mujoco.rendering.classic import gl_context

    context = getattr(gl_context, "GLContext", None)
    return getattr(context, "__module__", "") in ("mujoco.egl", "mujoco.osmesa")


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
        self._picture: mujoco.Renderer | None = None  # multisampled, for people
        self._flat: mujoco.Renderer | None = None  # the depth and segmentation passes' own
        # the one thread the flat renderer is made and drawn in (None: drawn inline)
        self._flat_thread: ThreadPoolExecutor | None = None
        self._flat_scene = mujoco.MjvScene(model, maxgeom=_max_geom(model))
        self._flat_camera = mujoco.MjvCamera()
        self._flat_camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._option = mujoco.MjvOption()  # what both passes show (MuJoCo's defaults)
        self.names: tuple[str, ...] = tuple(
            model.camera(i).name for i in range(model.ncam) if model.camera(i).name
        )
        # The far clipping distance in metres; the depth buffer returns it where nothing is hit.
        self._far = float(model.vis.map.zfar * model.stat.extent)
        self._robot_geoms = robot_geoms(model)
        # camera -> (digest of the scene drawn, mask drawn, its observation): the last frame
        self._frames: dict[str, tuple[bytes, bool, Observation]] = {}

    def _get_renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(
                self.model, height=self.height, width=self.width, max_geom=_max_geom(self.model)
            )
        return self._renderer

    def _sampled(self, samples: int, max_geom: int) -> mujoco.Renderer:
        """A renderer of this rig's image size whose context draws ``samples`` multisamples
        per pixel (built from a copy of the model where its own ``offsamples`` differs)."""
        model = self.model
        if model.vis.quality.offsamples != samples:
            model = copy.copy(self.model)
            model.vis.quality.offsamples = samples
        return mujoco.Renderer(model, height=self.height, width=self.width, max_geom=max_geom)

    def _get_picture(self) -> mujoco.Renderer:
        """The renderer of pictures for people: ``PICTURE_SAMPLES`` multisamples."""
        if self._picture is None:
            self._picture = self._sampled(PICTURE_SAMPLES, _max_geom(self.model))
            self._picture._model = self.model  # scenes are this model's, whatever its context's
        return self._picture

    def _get_flat(self) -> mujoco.Renderer:
        """The renderer of the flat pass (depth and segmentation): one without multisampling.

        Multisampling smooths the edges of a colour image; the flat pass's depth and
        segmentation ids come out the same without it (MuJoCo draws that pass without
        blending samples), and a software rasteriser draws it in half the time without it.
        Its context draws the rig's own scene (:meth:`_flat_pass`). Called in the flat
        pass's thread only (:meth:`_in_flat_thread`), where its context is current.
        """
        if self._flat is None:
            self._flat = self._sampled(0, max_geom=1)
        return self._flat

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
            or render_assets_digest(previous.model) != render_assets_digest(self.model)
            or not hasattr(renderer, "_model")  # a mujoco whose Renderer cannot be rebound
        ):
            return False
        for adopted in (renderer, previous._picture):
            if adopted is not None:
                adopted._model = self.model
                adopted._scene = mujoco.MjvScene(self.model, maxgeom=_max_geom(self.model))
        previous._renderer = None
        self._renderer = renderer
        self._picture, previous._picture = previous._picture, None
        self._flat, previous._flat = previous._flat, None  # same assets: its context serves
        self._flat_thread, previous._flat_thread = previous._flat_thread, None
        return True

    def forget(self) -> None:
        """Forget the last frame of every camera: the next observation draws anew."""
        self._frames.clear()

    def close(self) -> None:
        """Release the rendering contexts (and the flat pass's thread)."""
        self._frames.clear()
        flat, self._flat = self._flat, None
        if flat is not None:
            self._in_flat_thread(flat.close).result()
        if self._flat_thread is not None:
            self._flat_thread.shutdown(wait=True)
            self._flat_thread = None
        for renderer in (self._renderer, self._picture):
            if renderer is not None:
                renderer.close()
        self._renderer = self._picture = None

    def __del__(self, _finalizing: Callable[[], bool] = sys.is_finalizing) -> None:
        # A rig dropped without close(): its flat renderer's context is current in the flat
        # pass's thread, so it is closed there (closed from another thread, it would fail).
        flat, thread = self.__dict__.get("_flat"), self.__dict__.get("_flat_thread")
        if flat is None or thread is None:
            return
        self._flat = self._flat_thread = None
        # At interpreter exit (module globals may already be gone, hence the bound default)
        # the process's exit releases the context.
        if _finalizing():
            return
        try:
            thread.submit(flat.close)
            thread.shutdown(wait=False)
        except Exception:  # a pool half torn down: nothing more to release here
            pass

    def _in_flat_thread(self, work: Callable[[], _T]) -> Future[_T]:
        """Run ``work`` where the flat renderer lives: in the rig's one flat-pass thread when
        rendering is headless (:func:`_headless`), else here and now."""
        if self._flat_thread is None and _headless():
            self._flat_thread = ThreadPoolExecutor(1, thread_name_prefix="hammr-flat-pass")
        if self._flat_thread is not None:
            return self._flat_thread.submit(work)
        done: Future[_T] = Future()
        try:
            done.set_result(work())
        except BaseException as exc:
            done.set_exception(exc)
        return done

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
        """``(H, W, 3)`` uint8 colour image, as an observation's (the model's multisampling)."""
        return self._draw(self._get_renderer(), camera, data)

    def picture(self, camera: str, data: mujoco.MjData) -> NDArray[np.uint8]:
        """``(H, W, 3)`` uint8 colour image for people (videos, live views): the same view
        drawn with ``PICTURE_SAMPLES`` multisamples, its edges smoothed."""
        return self._draw(self._get_picture(), camera, data)

    def _draw(
        self, renderer: mujoco.Renderer, camera: str, data: mujoco.MjData
    ) -> NDArray[np.uint8]:
        renderer.update_scene(data, camera=camera, scene_option=self._option)
        return np.array(renderer.render(), dtype=np.uint8)

    def depth(self, camera: str, data: mujoco.MjData) -> NDArray[np.float32]:
        """``(H, W)`` float32 depth along the optical axis, metres; 0 where nothing is hit."""
        depth, _, _ = self._depth_and_mask(camera, data, mask=False).result()
        return depth

    def robot_mask(self, camera: str, data: mujoco.MjData) -> NDArray[np.bool_]:
        """``(H, W)`` bool, ``True`` where ``camera`` sees a geom of the robot."""
        _, mask, _ = self._depth_and_mask(camera, data, mask=True).result()
        assert mask is not None
        return mask

    def _depth_and_mask(
        self,
        camera: str,
        data: mujoco.MjData,
        *,
        mask: bool,
        points: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> Future[_Flat]:
        """Metric depth (m, 0 where nothing is hit), with ``mask`` the robot mask, and with
        ``points = (K, T_base_camera)`` the point cloud (:func:`depth_to_points`) of
        ``camera``, from ONE flat render, started in the flat pass's thread
        (:meth:`_in_flat_thread`): the caller may draw the colour image meanwhile, and must
        leave ``data`` as it is until the result is in."""
        return self._in_flat_thread(lambda: self._flat_pass(camera, data, mask, points))

    def _flat_pass(
        self,
        camera: str,
        data: mujoco.MjData,
        mask: bool,
        points: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
    ) -> _Flat:
        """:meth:`_depth_and_mask`'s work, in the thread where the flat renderer lives.

        The scene is updated from ``data`` as the colour renderer's is (same model, same
        options, the camera's fixed view) and drawn as ``mujoco.Renderer`` draws for depth
        (and for segmentation): geoms flat in their segmentation colours. Its depth buffer
        gives the depth, the same values the renderer's depth mode returns; its colour
        buffer, read in the same call, holds each pixel's segmentation id, which is all the
        mask needs. It is drawn by the flat renderer (:meth:`_get_flat`: the same pixels,
        no multisampling).
        """
        model = self.model
        scn = self._flat_scene
        flat = self._get_flat()
        context = flat._mjr_context
        if context is None:
            raise RuntimeError("The renderer was closed.")
        self._flat_camera.fixedcamid = model.camera(camera).id
        mujoco.mjv_updateScene(
            model,
            data,
            self._option,
            None,
            self._flat_camera,
            mujoco.mjtCatBit.mjCAT_ALL.value,
            scn,
        )
        h, w = self.height, self.width
        rect = mujoco.MjrRect(0, 0, w, h)
        scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        gl = flat._gl_context
        if gl:
            gl.make_current()
        zbuffer = np.empty((h, w), dtype=np.float32)
        ids = np.empty((h, w, 3), dtype=np.uint8) if mask else None
        mujoco.mjr_render(rect, scn, context)
        mujoco.mjr_readPixels(ids, zbuffer, rect, context)
        robot_mask = self._robot_segments(scn, ids) if ids is not None else None
        depth = _metric_depth(zbuffer, model, orthographic=bool(scn.camera[0].orthographic))
        if gl:  # rows read bottom-up from an EGL/OSMesa/GLFW buffer: flip as mujoco.Renderer does
            depth = depth[::-1]
            robot_mask = None if robot_mask is None else robot_mask[::-1]
        depth[depth >= 0.999 * self._far] = 0.0
        depth = np.ascontiguousarray(depth)
        cloud = None if points is None else depth_to_points(depth, *points)
        return depth, None if robot_mask is None else np.ascontiguousarray(robot_mask), cloud

    def _robot_segments(self, scn: mujoco.MjvScene, ids: NDArray[np.uint8]) -> NDArray[np.bool_]:
        """Which pixels of a segmentation-colour image show a geom of the robot."""
        ngeom = scn.ngeom
        is_robot = np.zeros(ngeom + 1, dtype=bool)  # segmentation id 0: nothing drawn
        geom = int(mujoco.mjtObj.mjOBJ_GEOM)
        for g in scn.geoms[:ngeom]:
            if g.segid != -1 and g.objtype == geom and 0 <= g.objid < len(self._robot_geoms):
                is_robot[g.segid + 1] = self._robot_geoms[g.objid]
        segid = (
            ids[..., 0].astype(np.int32)
            + (ids[..., 1].astype(np.int32) << 8)
            + (ids[..., 2].astype(np.int32) << 16)
        )
        return np.asarray(is_robot[np.minimum(segid, ngeom)], dtype=bool)

    def observe(self, camera: str, data: mujoco.MjData, *, mask: bool = True) -> Observation:
        """RGB, depth, base-frame point cloud, intrinsics and pose of ``camera``, and (with
        ``mask``) the robot mask; the scene is drawn twice at once: in colour here, and flat in
        segmentation colours for the depth and the mask together in the flat pass's thread
        (the module docs). When that scene
        is exactly the one of ``camera``'s last observation, nothing is drawn: that
        observation's images are returned again, copied (the module docs)."""
        renderer = self._get_renderer()
        renderer.update_scene(data, camera=camera, scene_option=self._option)
        K = self.intrinsics(camera)
        T = self.T_base_camera(camera, data)
        digest = scene_digest(renderer.scene)
        last = self._frames.get(camera)
        if (
            digest is not None
            and last is not None
            and last[0] == digest
            and last[1] == mask
            and np.array_equal(last[2].intrinsics, K)
            and np.array_equal(last[2].T_base_camera, T)
        ):
            return _copied(last[2])
        self._frames.pop(camera, None)
        flat = self._depth_and_mask(camera, data, mask=mask, points=(K, T))
        try:
            rgb = renderer.render()
        finally:
            depth, robot_mask, points = flat.result()  # data untouched until the flat pass is done
        assert points is not None
        observation = Observation(
            camera=camera,
            rgb=rgb,
            depth=depth,
            points=points,
            intrinsics=K,
            T_base_camera=T,
            robot_mask=robot_mask,
        )
        if digest is not None:
            self._frames[camera] = (digest, mask, _copied(observation))
        return observation


def _copied(observation: Observation) -> Observation:
    """``observation`` with every array copied (what one caller writes, no other sees)."""
    mask = observation.robot_mask
    return Observation(
        camera=observation.camera,
        rgb=observation.rgb.copy(),
        depth=observation.depth.copy(),
        points=observation.points.copy(),
        intrinsics=observation.intrinsics.copy(),
        T_base_camera=observation.T_base_camera.copy(),
        robot_mask=None if mask is None else mask.copy(),
    )


def _metric_depth(
    zbuffer: NDArray[np.float32], model: mujoco.MjModel, *, orthographic: bool
) -> NDArray[np.float32]:
    """Depth along the optical axis (m) from a reversed-Z depth buffer, as ``mujoco.Renderer``
    converts it (float32 frustum constants, float64 arithmetic, float32 result)."""
    extent = model.stat.extent
    znear = np.float32(model.vis.map.znear * extent)
    zfar = np.float32(model.vis.map.zfar * extent)
    z = zbuffer.astype(np.float64)
    if orthographic:
        return np.asarray(zfar - z * (zfar - znear), dtype=np.float32)
    c_coef = -(zfar + znear) / (zfar - znear)
    d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
    c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
    d_coef = np.float32(-0.5) * d_coef
    return np.asarray(d_coef / (z + c_coef), dtype=np.float32)


def _max_geom(model: mujoco.MjModel) -> int:
    """Room for the geoms a scene of ``model`` draws (one per model geom, with ample spare):
    a scene allocates every slot, and ``mujoco.Renderer``'s default of 10000 costs more to build
    per episode than the few dozen geoms a task draws need."""
    return max(1000, 4 * int(model.ngeom))


def depth_to_points(
    depth: NDArray[np.float32], K: NDArray[np.float64], T_base_camera: NDArray[np.float64]
) -> NDArray[np.float32]:
    """``(H, W, 3)`` float32 base-frame points (m) from a depth image; NaN where depth is 0.

    Pixel ``(u, v)`` at depth ``z`` is ``((u - cx) / fx * z, (v - cy) / fy * z, z)`` in the
    camera frame, mapped by ``T_base_camera``; float64 arithmetic, one base axis at a time
    (``x R[i, 0] + y R[i, 1] + z R[i, 2] + t[i]``, in that order), a band of rows at a time.
    """
    h, w = depth.shape
    ray_x = (np.arange(w, dtype=np.float64) - K[0, 2]) / K[0, 0]
    ray_y = (np.arange(h, dtype=np.float64) - K[1, 2]) / K[1, 1]
    R, t = T_base_camera[:3, :3], T_base_camera[:3, 3]
    points = np.empty((h, w, 3), dtype=np.float32)
    rows = max(1, min(h, _BAND // max(w, 1)))
    z, x, y, acc, term = (np.empty((rows, w), dtype=np.float64) for _ in range(5))
    for top in range(0, h, rows):
        n = min(rows, h - top)
        zb, xb, yb, ab, tb = z[:n], x[:n], y[:n], acc[:n], term[:n]
        zb[...] = depth[top : top + n]
        np.multiply(ray_x[None, :], zb, out=xb)
        np.multiply(ray_y[top : top + n, None], zb, out=yb)
        band = points[top : top + n]
        for axis in range(3):
            np.multiply(xb, R[axis, 0], out=ab)
            np.multiply(yb, R[axis, 1], out=tb)
            ab += tb
            np.multiply(zb, R[axis, 2], out=tb)
            ab += tb
            ab += t[axis]
            band[..., axis] = ab
    points[depth <= 0.0] = np.nan
    return points


_BAND = 1 << 14
"""Pixels per band of rows in :func:`depth_to_points` (its float64 rows stay in cache)."""
