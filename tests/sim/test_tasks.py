"""The five tasks: registry, variations, reproducible layouts, placement rules, success checks.

Success checks run against a compiled scene whose object poses are set directly; the tool
position and what is held are set by the test (no controller involved).
"""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from hammr.colors import COLOR_NAMES
from hammr.errors import InvalidInputError
from hammr.sim import scene
from hammr.sim.randomize import Randomizer
from hammr.sim.tasks import TASKS, Layout, get_task, task_names
from hammr.sim.tasks.common import CUBE_SIZE
from hammr.sim.tasks.pick_and_lift import PickAndLift
from hammr.sim.tasks.placement import (
    Boundary,
    Placement,
    footprints_overlap,
    place_objects,
    sample_points,
)
from hammr.sim.tasks.push_button import COLORS as BUTTON_COLORS
from hammr.sim.tasks.reach_target import ReachTarget
from hammr.sim.tasks.stack_blocks import StackBlocks
from hammr.sim.world import SimWorld


class SceneWorld:
    """A :class:`hammr.sim.tasks.World` over a compiled scene, with poses set by hand."""

    def __init__(self, layout: Layout) -> None:
        self.model = scene.build_model(layout)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.tool = np.zeros(3)
        self.held: set[str] = set()

    @property
    def table_height(self) -> float:
        return scene.TABLE_HEIGHT

    def set_body(self, body: str, position, yaw: float = 0.0) -> None:
        joint = int(self.model.body(body).jntadr[0])
        adr = int(self.model.jnt_qposadr[joint])
        self.data.qpos[adr : adr + 3] = position
        self.data.qpos[adr + 3 : adr + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        mujoco.mj_forward(self.model, self.data)

    def set_joint(self, joint: str, value: float) -> None:
        self.data.qpos[int(self.model.jnt_qposadr[self.model.joint(joint).id])] = value
        mujoco.mj_forward(self.model, self.data)

    def body_position(self, body: str) -> np.ndarray:
        return self.data.xpos[self.model.body(body).id].copy()

    def body_rotation(self, body: str) -> np.ndarray:
        return self.data.xmat[self.model.body(body).id].reshape(3, 3).copy()

    def joint_position(self, joint: str) -> float:
        return float(self.data.qpos[int(self.model.jnt_qposadr[self.model.joint(joint).id])])

    def tool_position(self) -> np.ndarray:
        return self.tool.copy()

    def is_held(self, body: str) -> bool:
        return body in self.held

    def holding_anything(self) -> bool:
        return bool(self.held)


def _layout(name: str, seed: int = 0, variation: int = 0) -> Layout:
    return get_task(name).sample(np.random.default_rng(seed), variation)


def _to_layout_frame(layout: Layout, p: np.ndarray) -> tuple[float, float]:
    ox, oy, _ = layout.info["layout_origin"]
    yaw = float(layout.info["layout_yaw"])
    dx, dy = p[0] - ox, p[1] - oy
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * dx + s * dy, -s * dx + c * dy)


def _body_yaw(xml_world: SceneWorld, body: str) -> float:
    r = xml_world.body_rotation(body)
    return math.atan2(r[1, 0], r[0, 0])


# --- registry and variations -------------------------------------------------------------


def test_registry_names_and_aliases() -> None:
    assert task_names() == (
        "reach_target",
        "push_button",
        "pick_and_lift",
        "put_rubbish_in_bin",
        "stack_blocks",
        "place_on",
        "push_to_target",
    )
    for alias, name in [
        ("ReachTarget", "reach_target"),
        ("PushButton", "push_button"),
        ("PickAndLift", "pick_and_lift"),
        ("PutRubbishInBin", "put_rubbish_in_bin"),
        ("StackBlocks", "stack_blocks"),
        ("PlaceOn", "place_on"),
        ("SlideBlockToColorTarget", "push_to_target"),
    ]:
        assert get_task(alias) is TASKS[name]
        assert get_task(name) is TASKS[name]


@pytest.mark.parametrize("bad", ["pick_up", "pickandlift", "", "PICK_AND_LIFT", None, 3])
def test_unknown_task_raises_with_valid_names(bad: object) -> None:
    with pytest.raises(InvalidInputError) as err:
        get_task(bad)  # type: ignore[arg-type]
    for name in TASKS:
        assert name in str(err.value)


def test_variation_counts_and_parameters() -> None:
    counts = {name: task.num_variations for name, task in TASKS.items()}
    assert counts == {
        "reach_target": 20,
        "push_button": 18,
        "pick_and_lift": 20,
        "put_rubbish_in_bin": 1,
        "stack_blocks": 60,
        "place_on": 380,
        "push_to_target": 42,
    }
    assert "red" not in BUTTON_COLORS and "lime" not in BUTTON_COLORS
    assert len(set(BUTTON_COLORS)) == 18
    stack = get_task("stack_blocks")
    assert stack.parameters(0) == {"color": "red", "num_blocks": 2}
    assert stack.parameters(4) == {"color": "maroon", "num_blocks": 3}
    assert stack.parameters(59) == {"color": "white", "num_blocks": 4}
    assert get_task("pick_and_lift").parameters(5) == {"color": COLOR_NAMES[5]}


@pytest.mark.parametrize("name", list(TASKS))
def test_descriptions_name_the_variation(name: str) -> None:
    task = get_task(name)
    for v in range(task.num_variations):
        phrasings = task.descriptions(v)
        assert len(phrasings) >= 3 and len(set(phrasings)) == len(phrasings)
        color = task.parameters(v).get("color")
        if color is not None:
            assert all(str(color) in p for p in phrasings)
    assert "stack 3 green blocks" in get_task("stack_blocks").descriptions(10)
    assert get_task("pick_and_lift").descriptions(0)[0] == (
        "pick up the red block and lift it up to the target"
    )


@pytest.mark.parametrize("name", list(TASKS))
@pytest.mark.parametrize("bad", [-1, "num", 1.0, True, None])
def test_bad_variation_raises(name: str, bad: object) -> None:
    task = get_task(name)
    for call in (task.parameters, task.descriptions):
        with pytest.raises(InvalidInputError):
            call(bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        task.sample(np.random.default_rng(0), bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="variations 0"):
        task.sample(np.random.default_rng(0), task.num_variations)


# --- reproducibility -----------------------------------------------------------------------


@pytest.mark.parametrize("name", list(TASKS))
def test_same_seed_same_layout_other_seed_other_layout(name: str) -> None:
    task = get_task(name)
    v = task.num_variations - 1
    a = task.sample(np.random.default_rng(7), v)
    b = task.sample(np.random.default_rng(7), v)
    c = task.sample(np.random.default_rng(8), v)
    assert a.bodies == b.bodies and a.objects == b.objects
    assert a.bodies != c.bodies


@pytest.mark.parametrize("name", list(TASKS))
def test_every_layout_compiles_and_objects_exist(name: str) -> None:
    task = get_task(name)
    for v in {0, task.num_variations // 2, task.num_variations - 1}:
        layout = task.sample(np.random.default_rng(v), v)
        world = SceneWorld(layout)
        for obj in layout.objects.values():
            assert world.model.body(obj.body) is not None
            assert len(obj.size) == 3 and min(obj.size) > 0


# --- placement -----------------------------------------------------------------------------


def test_footprints_overlap() -> None:
    a = Placement(0.0, 0.0, 0.0, (0.05, 0.05))
    assert footprints_overlap(a, Placement(0.04, 0.0, 0.0, (0.05, 0.05)))
    assert not footprints_overlap(a, Placement(0.06, 0.0, 0.0, (0.05, 0.05)))
    # Turned 45 degrees, a cube reaches 0.0354 from its centre along x.
    assert footprints_overlap(a, Placement(0.059, 0.0, math.pi / 4, (0.05, 0.05)))
    assert not footprints_overlap(a, Placement(0.062, 0.0, math.pi / 4, (0.05, 0.05)))


def test_place_objects_respects_boundaries_and_distances() -> None:
    boundaries = [Boundary((0.0, 0.2), (0.3, 0.1)), Boundary((0.0, -0.2), (0.3, 0.1))]
    obstacle = Placement(0.0, 0.0, 0.0, (0.1, 0.1))
    hits = [0, 0]
    for seed in range(200):
        spots = place_objects(
            np.random.default_rng(seed),
            [(0.05, 0.03)] * 4,
            boundaries,
            min_distance=0.06,
            obstacles=[obstacle],
        )
        for s in spots:
            inside = [b.contains(s) for b in boundaries]
            assert any(inside)
            hits[inside.index(True)] += 1
        for a, b in itertools.combinations([*spots, obstacle], 2):
            assert a.distance_to(b) >= 0.06
            assert not footprints_overlap(a, b)
    assert min(hits) > 200  # both strips are used
    yaws = [
        s.yaw
        for s in place_objects(
            np.random.default_rng(1), [(0.05, 0.05)] * 4, boundaries, min_distance=0.0
        )
    ]
    assert len(set(yaws)) == 4 and all(-math.pi <= y < math.pi for y in yaws)


def test_place_objects_gives_up_with_a_clear_error() -> None:
    with pytest.raises(InvalidInputError, match="Could not place"):
        place_objects(
            np.random.default_rng(0),
            [(0.05, 0.05)] * 5,
            [Boundary((0.0, 0.0), (0.2, 0.2))],
            min_distance=0.15,
            max_resamples=5,
        )
    with pytest.raises(InvalidInputError):
        place_objects(np.random.default_rng(0), [(0.05, 0.05)], [], min_distance=0.1)
    with pytest.raises(InvalidInputError):
        place_objects(
            np.random.default_rng(0), [(0.05, -1.0)], [Boundary((0, 0), (1, 1))], min_distance=0
        )
    with pytest.raises(InvalidInputError):
        Boundary((0.0, 0.0), (0.0, 0.1))
    with pytest.raises(InvalidInputError):
        sample_points(np.random.default_rng(0), [0, 0], [1], 2, min_distance=0.1)


def test_reach_target_spheres_in_box_and_apart() -> None:
    task = ReachTarget()
    centre = np.asarray(scene.WORKSPACE_CENTRE)
    for seed in range(150):
        layout = task.sample(np.random.default_rng(seed), seed % 20)
        world = SceneWorld(layout) if seed < 3 else None
        centres = []
        for obj in layout.objects.values():
            p = _sphere_centre(layout, obj.body) - centre
            assert np.all(p >= np.array(task.LOW) - 1e-9) and np.all(
                p <= np.array(task.HIGH) + 1e-9
            )
            centres.append(p)
            if world is not None:
                np.testing.assert_allclose(world.body_position(obj.body) - centre, p, atol=1e-6)
        for a, b in itertools.combinations(centres, 2):
            assert np.linalg.norm(a - b) >= task.MIN_DISTANCE
        colors = [o.color for o in layout.objects.values()]
        assert colors[0] == COLOR_NAMES[seed % 20] and len(set(colors)) == 3


def _sphere_centre(layout: Layout, body: str) -> np.ndarray:
    (found,) = [b for b in layout.bodies if b.name == body]
    return np.array(found.pos)


def test_pick_and_lift_placement_rules() -> None:
    task = PickAndLift()
    half = np.array(task.BOUNDARY.size) / 2
    yaws = set()
    for seed in range(60):
        layout = task.sample(np.random.default_rng(seed), seed % 20)
        world = SceneWorld(layout)
        blocks = [layout.objects[r].body for r in ("target", "distractor0", "distractor1")]
        local = [np.array(_to_layout_frame(layout, world.body_position(b))) for b in blocks]
        for b, p in zip(blocks, local, strict=True):
            yaw = _body_yaw(world, b) - float(layout.info["layout_yaw"])
            spot = Placement(float(p[0]), float(p[1]), yaw, (CUBE_SIZE, CUBE_SIZE))
            assert task.BOUNDARY.contains(spot, tolerance=1e-6)
            assert world.body_position(b)[2] == pytest.approx(scene.TABLE_HEIGHT + 0.025)
        for a, b in itertools.combinations(local, 2):
            assert np.linalg.norm(a - b) >= task.MIN_DISTANCE - 1e-9
        zone = world.body_position("lift_zone")
        assert zone[2] - scene.TABLE_HEIGHT == pytest.approx(0.248)
        assert np.all(np.abs(_to_layout_frame(layout, zone)) <= half - 0.04 + 1e-9)
        yaws.add(round(float(layout.info["layout_yaw"]), 6))
        colors = [layout.objects[r].color for r in ("target", "distractor0", "distractor1")]
        assert colors[0] == COLOR_NAMES[seed % 20] and len(set(colors)) == 3
    assert len(yaws) == 60


def test_stack_blocks_placement_rules() -> None:
    task = StackBlocks()
    for seed in range(40):
        layout = task.sample(np.random.default_rng(seed), seed % 60)
        world = SceneWorld(layout)
        plane = Placement(0.0, 0.0, 0.0, (task.PLANE_SIZE, task.PLANE_SIZE))
        spots = []
        for role in [f"target{i}" for i in range(4)] + [f"distractor{i}" for i in range(4)]:
            body = layout.objects[role].body
            x, y = _to_layout_frame(layout, world.body_position(body))
            yaw = _body_yaw(world, body) - float(layout.info["layout_yaw"])
            spot = Placement(x, y, yaw, (CUBE_SIZE, CUBE_SIZE))
            assert any(b.contains(spot, tolerance=1e-6) for b in task.BOUNDARIES)
            spots.append(spot)
        for a, b in itertools.combinations([*spots, plane], 2):
            assert a.distance_to(b) >= task.MIN_DISTANCE - 1e-9
            assert not footprints_overlap(a, b)
        targets = {layout.objects[f"target{i}"].color for i in range(4)}
        distractors = {layout.objects[f"distractor{i}"].color for i in range(4)}
        assert targets == {task.parameters(seed % 60)["color"]}
        assert len(distractors) == 1 and distractors != targets


def test_rubbish_swaps_among_three_cases() -> None:
    task = get_task("put_rubbish_in_bin")
    seen = set()
    for seed in range(30):
        layout = task.sample(np.random.default_rng(seed), 0)
        world = SceneWorld(layout)
        spots = {
            role: _to_layout_frame(layout, world.body_position(role))
            for role in ("rubbish", "tomato0", "tomato1")
        }
        np.testing.assert_allclose(sorted(spots.values()), sorted(task.ITEM_SPOTS), atol=1e-5)
        seen.add(int(layout.info["swap"]))
        case = int(layout.info["swap"])
        expected = list(task.ITEM_SPOTS)
        if case:
            expected[0], expected[case] = expected[case], expected[0]
        assert spots["rubbish"] == pytest.approx(expected[0], abs=1e-5)
    assert seen == {0, 1, 2}


# --- physics at rest -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["push_button", "pick_and_lift", "put_rubbish_in_bin", "stack_blocks"]
)
def test_objects_rest_still_on_the_table(name: str) -> None:
    layout = _layout(name, seed=3, variation=0)
    world = SceneWorld(layout)
    bodies = [o.body for o in layout.objects.values()]
    before = {b: world.body_position(b) for b in bodies}
    for _ in range(400):  # 0.8 s; the arm holds still at its initial posture
        world.data.qvel[:] = np.where(_arm_mask(world), 0.0, world.data.qvel)
        mujoco.mj_step(world.model, world.data)
    for b in bodies:
        assert np.linalg.norm(world.body_position(b) - before[b]) < 2e-3, b
    if name == "push_button":
        assert abs(world.joint_position("button_joint")) < 5e-4


def _arm_mask(world: SceneWorld) -> np.ndarray:
    mask = np.zeros(world.model.nv, dtype=bool)
    for j in range(world.model.njnt):
        if world.model.joint(j).name.startswith("panda_"):
            mask[int(world.model.jnt_dofadr[j])] = True
    return mask


# --- success checks: solved states and near misses -----------------------------------------------


@pytest.mark.parametrize("randomized", [False, True])
def test_reach_target_success_is_the_tcp_inside_the_target_sphere(randomized: bool) -> None:
    look = Randomizer(np.random.default_rng(11)) if randomized else None
    layout = get_task("reach_target").sample(np.random.default_rng(1), 3, look)
    world = SceneWorld(layout)
    task = get_task("reach_target")
    target = world.body_position(layout.objects["target"].body)
    radius = layout.objects["target"].size[0] / 2.0
    assert radius == pytest.approx(
        float(world.model.geom_size[world.model.geom("target_sphere_geom").id][0])
    )
    if randomized:
        assert radius != pytest.approx(ReachTarget.DIAMETER / 2.0)
    for direction in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.6, -0.8]), np.array([0, 0, 1.0])):
        world.tool = target + direction * (radius - 1e-4)
        assert task.success(world, layout)
        world.tool = target + direction * (radius + 1e-4)
        assert not task.success(world, layout)
    # the old cylinder's corner (0.03 radially, 0.03 below) is outside RLBench's sphere
    world.tool = target + np.array([0.03, 0.0, -0.03])
    assert not task.success(world, layout)
    world.tool = world.body_position(layout.objects["distractor0"].body)
    assert not task.success(world, layout)


def test_push_button_success_and_near_miss() -> None:
    layout = _layout("push_button", seed=2, variation=4)
    world = SceneWorld(layout)
    task = get_task("push_button")
    assert not task.success(world, layout)
    world.set_joint("button_joint", -0.0025)
    assert not task.success(world, layout)
    world.set_joint("button_joint", -0.0035)
    assert task.success(world, layout)
    world.set_joint("button_joint", -0.007)
    assert task.success(world, layout)


@pytest.mark.parametrize("randomized", [False, True])
def test_pick_and_lift_success_is_held_and_inside_the_lift_sphere(randomized: bool) -> None:
    look = Randomizer(np.random.default_rng(12)) if randomized else None
    layout = get_task("pick_and_lift").sample(np.random.default_rng(4), 0, look)
    world = SceneWorld(layout)
    task = get_task("pick_and_lift")
    target = layout.objects["target"].body
    zone = world.body_position("lift_zone")
    radius = layout.objects["zone"].size[0] / 2.0
    assert radius == pytest.approx(
        float(world.model.geom_size[world.model.geom("lift_zone_geom").id][0])
    )
    inside = zone - np.array([0.0, 0.0, radius - 1e-4])
    world.set_body(target, inside)
    assert not task.success(world, layout)  # in the zone but not held
    world.held = {target}
    assert task.success(world, layout)
    for direction in (
        np.array([0.0, 0.0, -1.0]),
        np.array([0.8, 0.0, 0.6]),
        np.array([0, -1.0, 0]),
    ):
        world.set_body(target, zone + direction * (radius - 1e-4))
        assert task.success(world, layout)
        world.set_body(target, zone + direction * (radius + 1e-4))
        assert not task.success(world, layout)
    # below the sphere though above RLBench's old lower bound of the region
    world.set_body(target, zone - np.array([0.75, 0.0, 0.75]) * radius)
    assert not task.success(world, layout)
    distractor = layout.objects["distractor0"].body
    world.set_body(target, world.body_position(target) - np.array([0, 0, 0.2]))
    world.set_body(distractor, zone)
    world.held = {distractor}
    assert not task.success(world, layout)


def test_put_rubbish_in_bin_success_and_near_misses() -> None:
    layout = _layout("put_rubbish_in_bin", seed=5)
    world = SceneWorld(layout)
    task = get_task("put_rubbish_in_bin")
    assert not task.success(world, layout)
    bin_pos = world.body_position("bin")
    rot = world.body_rotation("bin")
    floor = float(layout.info["bin_floor"])
    inner = float(layout.info["bin_inner_half"])
    world.set_body("rubbish", bin_pos + rot @ np.array([0.03, -0.04, floor + 0.02]))
    assert task.success(world, layout)
    world.set_body("rubbish", bin_pos + rot @ np.array([inner + 0.01, 0.0, floor + 0.02]))
    assert not task.success(world, layout)
    world.set_body("rubbish", bin_pos + rot @ np.array([0.0, 0.0, 0.11]))  # above the rim
    assert not task.success(world, layout)
    world.set_body("rubbish", bin_pos + rot @ np.array([0.0, 0.0, floor + 0.02]))
    world.set_body("tomato0", bin_pos + rot @ np.array([0.0, 0.05, floor + 0.04]))
    assert task.success(world, layout)


def test_stack_blocks_success_and_near_misses() -> None:
    task = get_task("stack_blocks")
    layout = _layout("stack_blocks", seed=6, variation=1)  # 3 red blocks
    world = SceneWorld(layout)
    plane = world.body_position("stack_plane")
    rot = world.body_rotation("stack_plane")
    bodies = [layout.objects[f"target{i}"].body for i in range(4)]
    yaw = _body_yaw(world, "stack_plane")

    def put(body: str, level: int, dx: float = 0.0) -> None:
        offset = rot @ np.array([dx, 0.0, 0.025 + 0.05 * level])
        world.set_body(body, plane + offset, yaw)

    put(bodies[0], 0)
    put(bodies[1], 1, 0.004)
    assert not task.success(world, layout)  # two of three
    put(layout.objects["distractor0"].body, 2)
    assert not task.success(world, layout)  # a distractor does not count
    put(bodies[2], 3)
    assert task.success(world, layout)
    world.held = {bodies[2]}
    assert not task.success(world, layout)  # still holding
    world.held = set()
    put(bodies[2], 3, 0.04)  # just off the column
    assert not task.success(world, layout)
    assert task.stacked(world, layout) == 2


# --- reachability: the rejection rule --------------------------------------------------------


# --- the world view ------------------------------------------------------------------------------


def test_sim_world_joint_position_reads_slides_and_refuses_free_joints() -> None:
    layout = _layout("push_button", seed=2, variation=0)
    model = scene.build_model(layout)
    data = mujoco.MjData(model)
    data.qpos[model.joint("button_joint").qposadr[0]] = -0.004
    mujoco.mj_forward(model, data)
    world = SimWorld(model, data)
    assert world.joint_position("button_joint") == pytest.approx(-0.004)
    assert world.joint_position("panda_joint4") == pytest.approx(
        float(data.qpos[model.joint("panda_joint4").qposadr[0]])
    )
    with pytest.raises(InvalidInputError, match="1-DoF"):
        SimWorld(*_model_data(_layout("pick_and_lift"))).joint_position("block0_free")
    with pytest.raises(InvalidInputError, match="no joint"):
        world.joint_position("no_such_joint")


def _model_data(layout: Layout) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = scene.build_model(layout)
    return model, mujoco.MjData(model)
