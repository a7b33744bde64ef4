"""A camera draws again only when what it shows changed; an unchanged scene gives its last frame."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from hammr.sim import MujocoBackend, cameras, scene
from hammr.sim.cameras import CameraRig, depth_to_points, robot_geoms


@pytest.fixture
def sim():  # type: ignore[no-untyped-def]
    backend = MujocoBackend(width=96, height=72)
    backend.load_task("pick_and_lift", seed=0)
    yield backend
    backend.close()


def _count_draws(rig: CameraRig, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    draws: list[str] = []
    depth_and_mask = rig._depth_and_mask

    def counted(camera, data, **kwargs):  # type: ignore[no-untyped-def]
        draws.append("drawn")
        return depth_and_mask(camera, data, **kwargs)

    monkeypatch.setattr(rig, "_depth_and_mask", counted)
    return draws


def _fresh(sim: MujocoBackend, camera: str):  # type: ignore[no-untyped-def]
    rig = CameraRig(sim.model, sim.width, sim.height)
    try:
        return rig.observe(camera, sim.data)
    finally:
        rig.close()


def _same(a, b) -> bool:  # type: ignore[no-untyped-def]
    return all(
        np.array_equal(getattr(a, n), getattr(b, n), equal_nan=n == "points")
        for n in ("rgb", "depth", "points", "robot_mask", "intrinsics", "T_base_camera")
    )


def test_an_unchanged_scene_is_not_drawn_again_and_gives_the_same_frame(sim, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    draws = _count_draws(sim.camera_rig, monkeypatch)
    first = sim.get_camera_observation("front")
    second = sim.get_camera_observation("front")
    assert len(draws) == 1
    assert _same(first, second)
    assert _same(second, _fresh(sim, "front"))  # what drawing it anew gives
    second.rgb[:] = 0  # a caller's arrays are its own
    second.depth[:] = 0.0
    assert _same(sim.get_camera_observation("front"), first)
    sim.get_camera_observation("overhead")  # each camera keeps its own last frame
    sim.get_camera_observation("front")
    assert len(draws) == 2


def test_a_block_moved_by_hand_is_drawn_anew(sim, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    before = sim.get_camera_observation("front")
    draws = _count_draws(sim.camera_rig, monkeypatch)
    body = sim.ground_truth().objects["target"].body
    address = sim.model.jnt_qposadr[sim.model.body(body).jntadr[0]]
    sim.data.qpos[address] += 0.01
    mujoco.mj_forward(sim.model, sim.data)
    after = sim.get_camera_observation("front")
    assert len(draws) == 1
    assert not np.array_equal(before.depth, after.depth)
    assert _same(after, _fresh(sim, "front"))


def test_a_recoloured_block_or_a_robot_that_moved_is_drawn_anew(sim, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    before = sim.get_camera_observation("front")
    draws = _count_draws(sim.camera_rig, monkeypatch)
    body = sim.ground_truth().objects["target"].body
    geom = int(sim.model.body(body).geomadr[0])
    sim.model.geom_rgba[geom, :3] = 1.0 - sim.model.geom_rgba[geom, :3]
    recoloured = sim.get_camera_observation("front")
    assert len(draws) == 1
    assert not np.array_equal(before.rgb, recoloured.rgb)
    assert np.array_equal(before.depth, recoloured.depth)
    sim.move_to_position(sim.get_state().tool_position + np.array([0.0, 0.0, 0.05]))
    moved = sim.get_camera_observation("front")
    assert len(draws) == 2
    assert _same(moved, _fresh(sim, "front"))


def test_forget_draws_the_next_frame_anew(sim, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    sim.get_camera_observation("wrist")
    draws = _count_draws(sim.camera_rig, monkeypatch)
    sim.camera_rig.forget()
    sim.get_camera_observation("wrist")
    assert len(draws) == 1


def test_the_flat_pass_draws_without_multisampling_the_depth_and_ids_of_one_that_does(sim) -> None:  # type: ignore[no-untyped-def]
    rig = sim.camera_rig
    assert sim.model.vis.quality.offsamples == scene.CAMERA_SAMPLES
    colour = mujoco.Renderer(sim.model, height=sim.height, width=sim.width)
    multisampled = copy.copy(sim.model)
    multisampled.vis.quality.offsamples = 4
    reference = mujoco.Renderer(multisampled, height=sim.height, width=sim.width)
    try:
        for camera in sim.cameras():
            observed = sim.get_camera_observation(camera)
            colour.update_scene(sim.data, camera=camera)
            assert np.array_equal(observed.rgb, colour.render())
            reference.update_scene(sim.data, camera=camera)
            reference.enable_depth_rendering()
            depth = reference.render()
            reference.disable_depth_rendering()
            depth[depth >= 0.999 * rig._far] = 0.0
            assert np.array_equal(observed.depth, depth)
            reference.enable_segmentation_rendering()
            ids = reference.render()
            reference.disable_segmentation_rendering()
            geoms = robot_geoms(sim.model)
            robot = (ids[..., 1] == mujoco.mjtObj.mjOBJ_GEOM) & geoms[np.maximum(ids[..., 0], 0)]
            assert np.array_equal(observed.robot_mask, robot)
    finally:
        colour.close()
        reference.close()
    assert rig._in_flat_thread(rig._get_flat).result().model.vis.quality.offsamples == 0


def test_pictures_for_people_are_multisampled_in_every_episode(sim) -> None:  # type: ignore[no-untyped-def]
    for seed in (0, 1):  # the second episode's rig adopts the first one's renderers
        sim.load_task("pick_and_lift", seed=seed)
        multisampled = copy.copy(sim.model)
        multisampled.vis.quality.offsamples = cameras.PICTURE_SAMPLES
        reference = mujoco.Renderer(multisampled, height=sim.height, width=sim.width)
        try:
            for camera in sim.cameras():
                reference.update_scene(sim.data, camera=camera)
                expected = reference.render()
                picture = sim.camera_rig.picture(camera, sim.data)
                assert np.array_equal(picture, expected)
                observed = sim.get_camera_observation(camera).rgb
                assert not np.array_equal(observed, picture)  # the observation's edges are hard
        finally:
            reference.close()


def test_points_are_the_per_pixel_formula_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    h, w = 37, 1000  # bands of rows that do not divide the image
    depth = rng.uniform(0.2, 3.0, (h, w)).astype(np.float32)
    depth[rng.random((h, w)) < 0.2] = 0.0
    K = np.array([[500.0, 0.0, (w - 1) / 2], [0.0, 510.0, (h - 1) / 2], [0.0, 0.0, 1.0]])
    c, s = np.cos(0.7), np.sin(0.7)
    T = np.eye(4)
    T[:3, :3] = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (0.4, -0.3, 1.2)
    z = depth.astype(np.float64)
    x = ((np.arange(w) - K[0, 2]) / K[0, 0])[None, :] * z
    y = ((np.arange(h) - K[1, 2]) / K[1, 1])[:, None] * z
    expected = np.stack(
        [x * T[i, 0] + y * T[i, 1] + z * T[i, 2] + T[i, 3] for i in range(3)], axis=-1
    ).astype(np.float32)
    expected[depth <= 0.0] = np.nan
    assert np.array_equal(depth_to_points(depth, K, T), expected, equal_nan=True)


def test_the_flat_pass_draws_in_the_rigs_own_thread_and_close_ends_it(sim) -> None:  # type: ignore[no-untyped-def]
    import threading

    rig = sim.camera_rig
    where: list[int] = []
    flat_pass = rig._flat_pass

    def recorded(*args):  # type: ignore[no-untyped-def]
        where.append(threading.get_ident())
        return flat_pass(*args)

    rig._flat_pass = recorded
    rig.forget()
    for camera in sim.cameras():
        sim.get_camera_observation(camera)
    assert len(where) == 3 and len(set(where)) == 1
    assert where[0] != threading.get_ident()  # drawn beside the colour pass, not after it
    thread = rig._flat_thread
    assert thread is not None
    rig.close()
    assert rig._flat_thread is None and rig._flat is None
    assert thread._shutdown


def _plain_digest(scn: mujoco.MjvScene) -> bytes:
    """Every field of every geom, light and camera, each value with its type and shape."""
    import hashlib

    out = hashlib.sha256()
    for items, count in ((scn.geoms, scn.ngeom), (scn.lights, scn.nlight), (scn.camera, 2)):
        out.update(repr(count).encode())
        for i in range(count):
            item = items[i]
            for name in sorted(n for n in dir(item) if not n.startswith("_")):
                value = getattr(item, name)
                if callable(value):
                    continue
                if isinstance(value, np.ndarray):
                    out.update(repr((name, value.dtype.str, value.shape)).encode())
                    out.update(np.ascontiguousarray(value).tobytes())
                else:
                    out.update(repr((name, value)).encode())
    for name in ("enabletransform", "translate", "rotate", "scale", "stereo", "framewidth"):
        out.update(repr((name, np.asarray(getattr(scn, name)).tolist())).encode())
    out.update(np.asarray(scn.framergb).tobytes() + np.asarray(scn.flags).tobytes())
    return out.digest()


def test_the_scene_digest_tells_scenes_apart_as_a_field_by_field_comparison_does(sim) -> None:  # type: ignore[no-untyped-def]
    from hammr.sim.render_digest import scene_digest

    renderer = mujoco.Renderer(sim.model, height=sim.height, width=sim.width)
    try:
        renderer.update_scene(sim.data, camera="front")
        scn = renderer.scene
        edits = [
            lambda: scn.geoms[3].rgba.__setitem__(0, 0.25),  # an array field
            lambda: setattr(scn.geoms[5], "matid", 2),  # a scalar field
            lambda: scn.geoms[scn.ngeom - 1].pos.__setitem__(2, 0.4),  # the last geom
            lambda: scn.lights[0].pos.__setitem__(1, 0.3),
            lambda: scn.camera[1].pos.__setitem__(0, 0.1),
            lambda: scn.flags.__setitem__(mujoco.mjtRndFlag.mjRND_SEGMENT, True),
            lambda: setattr(scn, "ngeom", scn.ngeom - 1),
        ]
        seen = {scene_digest(scn): _plain_digest(scn)}
        assert scene_digest(scn) in seen  # the same scene, the same digest
        for edit in edits:
            edit()
            fast, plain = scene_digest(scn), _plain_digest(scn)
            assert fast not in seen and plain not in seen.values()
            seen[fast] = plain
        scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
        renderer.update_scene(sim.data, camera="front")  # the scene as it was drawn
        assert scene_digest(renderer.scene) == next(iter(seen))
    finally:
        renderer.close()


def test_a_rig_dropped_without_close_releases_its_flat_pass_in_its_thread(sim, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import gc
    import sys

    failures: list[object] = []
    monkeypatch.setattr(sys, "unraisablehook", failures.append)
    rig = CameraRig(sim.model, sim.width, sim.height)
    rig.observe("front", sim.data)
    thread = rig._flat_thread
    assert thread is not None and rig._flat is not None
    del rig
    gc.collect()
    thread.shutdown(wait=True)  # the close it was given has run
    gc.collect()
    assert failures == []
