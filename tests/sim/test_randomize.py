"""Domain randomisation: reproducible from the seed, within its ranges, seen in the compiled
model and the images, reported by ground truth and never by TaskInfo."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammr.colors import COLORS
from hammr.errors import InvalidInputError
from hammr.sim import scene
from hammr.sim.backend import MujocoBackend
from hammr.sim.cameras import CameraRig
from hammr.sim.randomize import DEFAULT_RANGES, Randomizer, color_temperature_rgb
from hammr.sim.tasks import TASKS, get_task

W, H = 160, 120
R = DEFAULT_RANGES


@pytest.fixture(scope="module")
def sim() -> MujocoBackend:
    backend = MujocoBackend(width=W, height=H, randomize=True)
    yield backend
    backend.close()


def test_nominal_randomizer_returns_nominal_values() -> None:
    nominal = Randomizer(None)
    assert not nominal.active
    assert nominal.scale() == 1.0 and nominal.cube_size(0.05) == 0.05
    assert nominal.rgb("olive") == COLORS["olive"]
    assert nominal.scene_look() is scene.NOMINAL_LOOK


def test_color_temperature_is_white_at_6500_and_warm_below() -> None:
    assert color_temperature_rgb(6500.0) == pytest.approx((1.0, 1.0, 1.0))
    warm, cool = color_temperature_rgb(4000.0), color_temperature_rgb(8000.0)
    assert warm[0] > warm[1] > warm[2]
    assert cool[2] > cool[0]


@pytest.mark.parametrize("name", list(TASKS))
def test_same_seed_same_randomised_episode(sim: MujocoBackend, name: str) -> None:
    sim.load_task(name, seed=21, randomize=True)
    a = sim.ground_truth()
    rgb_a = sim.get_camera_observation("front").rgb
    sim.load_task(name, seed=21, randomize=True)
    b = sim.ground_truth()
    rgb_b = sim.get_camera_observation("front").rgb
    assert a.look == b.look and a.randomized and b.randomized
    assert {k: (o.size, o.rgb) for k, o in a.objects.items()} == {
        k: (o.size, o.rgb) for k, o in b.objects.items()
    }
    np.testing.assert_array_equal(rgb_a, rgb_b)  # noise included
    sim.load_task(name, seed=22, randomize=True)
    c = sim.ground_truth()
    assert c.look != a.look


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def test_randomised_values_within_ranges_and_in_the_compiled_model(sim: MujocoBackend) -> None:
    nominal = scene.NOMINAL_LOOK
    edges, diameters = set(), []
    for seed in range(8):
        sim.load_task("pick_and_lift", seed=seed, randomize=True)
        truth, model = sim.ground_truth(), sim.model
        look = truth.look
        # cubes: one edge in 4-6 cm per episode, the compiled geoms carry it
        cubes = [o for o in truth.objects.values() if o.kind == "cube"]
        (edge,) = {o.size[0] for o in cubes}
        assert R.cube_size[0] <= edge <= R.cube_size[1]
        edges.add(round(edge, 6))
        half = model.geom_size[model.geom("block0_geom").id]
        np.testing.assert_allclose(half, [edge / 2] * 3)
        zone = truth.objects["zone"].size[0]
        assert 0.08 * 0.8 <= zone <= 0.08 * 1.2
        diameters.append(zone)
        # colour shades around the named colours, in the compiled geoms
        for role, obj in truth.objects.items():
            if obj.color is None:
                continue
            base = np.array(COLORS[obj.color])
            rgb = np.array(obj.rgb)
            low = base * R.shade_brightness[0] - R.shade_offset - 1e-9
            high = base * R.shade_brightness[1] + R.shade_offset + 1e-9
            assert np.all(rgb >= np.clip(low, 0, 1)) and np.all(rgb <= np.clip(high, 0, 1)), role
        np.testing.assert_allclose(
            model.geom_rgba[model.geom("block0_geom").id][:3], truth.objects["target"].rgb
        )
        # lights: intensity and colour temperature scale the nominal, direction tilts
        for light, ref in zip(look.lights, nominal.lights, strict=True):
            factor = np.array(light.diffuse) / np.array(ref.diffuse)
            assert R.light_intensity[0] - 1e-9 <= factor.max() <= R.light_intensity[1] + 1e-9
            tilt = _angle_deg(np.array(light.direction), np.array(ref.direction))
            assert tilt <= R.light_tilt_deg + 1e-6
            lid = model.light(light.name).id
            np.testing.assert_allclose(model.light_diffuse[lid], light.diffuse, rtol=1e-6)
        # cameras: a few cm, a few degrees, a few degrees of field of view
        for cam, ref in zip(look.cameras, nominal.cameras, strict=True):
            shift = np.abs(np.array(cam.position) - np.array(ref.position))
            assert shift.max() <= R.camera_shift + 1e-9
            turn = _angle_deg(np.array(cam.rotation)[:, 2], np.array(ref.rotation)[:, 2])
            assert turn <= R.camera_turn_deg + 1e-6
            assert abs(cam.fovy - ref.fovy) <= R.fov_deg + 1e-9
            cid = model.camera(cam.name).id
            assert model.cam_fovy[cid] == pytest.approx(cam.fovy)
            np.testing.assert_allclose(model.cam_pos[cid], cam.position, atol=1e-9)
        assert R.rgb_noise[0] <= look.rgb_noise <= R.rgb_noise[1]
        assert R.depth_noise[0] <= look.depth_noise <= R.depth_noise[1]
        table = model.geom_rgba[model.geom(scene.TABLE_GEOM).id][:3]
        np.testing.assert_allclose(table, look.table_rgb, rtol=1e-6)
        assert R.table_brightness[0] <= table[0] <= R.table_brightness[1]
    assert len(edges) == 8 and np.ptp(diameters) > 0.005  # they do vary


@pytest.mark.parametrize("name", list(TASKS))
def test_task_info_is_nominal_whatever_the_world(sim: MujocoBackend, name: str) -> None:
    nominal = sim.load_task(name, seed=5, randomize=False)
    randomised = sim.load_task(name, seed=5, randomize=True)
    assert nominal.objects == randomised.objects == get_task(name).objects(nominal.variation)
    assert nominal.objects, "every task describes its objects"
    truth = sim.ground_truth()
    sizes = {d.size for d in randomised.objects}
    actual = {o.size for o in truth.objects.values()}
    assert not sizes & actual  # the randomised actual sizes are never what TaskInfo says
    vocabulary = set(COLORS)
    for description in randomised.objects:
        assert description.color is None or description.color in vocabulary
        assert description.count >= 1 and description.kind


def test_task_info_says_five_centimetre_cubes() -> None:
    objects = get_task("pick_and_lift").objects(0)
    assert objects[0].name == "red cube" and objects[0].size == (0.05, 0.05, 0.05)
    stack = get_task("stack_blocks").objects(7)
    assert [(d.kind, d.count) for d in stack] == [("cube", 4), ("cube", 4), ("plate", 1)]


def test_nominal_is_the_default_and_randomize_is_an_option() -> None:
    backend = MujocoBackend(width=W, height=H, render=False)
    backend.load_task("reach_target", seed=3)
    truth = backend.ground_truth()
    assert not truth.randomized and truth.look == scene.NOMINAL_LOOK
    assert {o.size for o in truth.objects.values()} == {(0.05, 0.05, 0.05)}
    backend.load_task("reach_target", seed=3, randomize=True)
    assert backend.ground_truth().randomized
    with pytest.raises(InvalidInputError):
        backend.load_task("reach_target", seed=4, randomize="yes")  # type: ignore[arg-type]
    assert backend.ground_truth().seed == 3  # the episode before is kept
    with pytest.raises(InvalidInputError):
        MujocoBackend(render=False, randomize=1)  # type: ignore[arg-type]


def test_randomised_positions_follow_the_seed(sim: MujocoBackend) -> None:
    """Positions come from the layout generator: a randomised episode whose sizes still fit
    keeps the nominal episode's layout yaw and button spot."""
    sim.load_task("push_button", seed=9, randomize=False)
    nominal = sim.ground_truth().info["layout_yaw"]
    sim.load_task("push_button", seed=9, randomize=True)
    assert sim.ground_truth().info["layout_yaw"] == nominal


def test_rgb_and_depth_noise_follow_the_look(sim: MujocoBackend) -> None:
    sim.load_task("stack_blocks", seed=2, randomize=True)
    look = sim.ground_truth().look
    assert look.rgb_noise > 0.5 and look.depth_noise > 0.0
    obs = sim.get_camera_observation("overhead")
    clean = sim.camera_rig.observe("overhead", sim.data)
    diff = obs.rgb.astype(float) - clean.rgb.astype(float)
    inner = (clean.rgb > 10).all(axis=-1) & (clean.rgb < 245).all(axis=-1)
    assert np.std(diff[inner]) == pytest.approx(look.rgb_noise, rel=0.15)
    valid = clean.depth > 0
    relative = obs.depth[valid] / clean.depth[valid] - 1.0
    assert np.std(relative) == pytest.approx(look.depth_noise, rel=0.15)
    assert obs.robot_mask is not None and obs.robot_mask.any()


def test_floor_is_seen_below_the_table_in_the_front_view() -> None:
    backend = MujocoBackend(width=W, height=H)
    backend.load_task("reach_target", seed=0)
    obs = backend.get_camera_observation("front")
    z = obs.points[obs.valid][:, 2]
    floor = np.abs(z + scene.TABLE_HEIGHT) < 0.01  # base frame: the floor is TABLE_HEIGHT down
    assert floor.mean() > 0.05
    backend.close()


def test_randomised_worlds_share_one_renderer() -> None:
    """Looks are values of the model (colours, lights, cameras), never new textures, so the
    renderer built for one episode draws the next: the image equals a fresh renderer's."""
    backend = MujocoBackend(width=64, height=48, randomize=True)
    try:
        backend.load_task("stack_blocks", seed=1)
        backend.get_camera_observation("front")
        first = backend.camera_rig._renderer
        backend.load_task("stack_blocks", seed=2)
        assert backend.camera_rig._renderer is first
        reused = backend.camera_rig.rgb("front", backend.data)
        fresh = CameraRig(backend.model, 64, 48)
        try:
            np.testing.assert_array_equal(reused, fresh.rgb("front", backend.data))
        finally:
            fresh.close()
    finally:
        backend.close()
