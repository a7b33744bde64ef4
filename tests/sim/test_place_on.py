"""PlaceOn: every colour pair a variation, RLBench-like layouts, and the resting-on check."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hammr.colors import COLOR_NAMES
from hammr.planner import Planner
from hammr.sim import scene
from hammr.sim.randomize import Randomizer
from hammr.sim.tasks import Layout, get_task
from hammr.sim.tasks.place_on import PlaceOn
from hammr.sim.tasks.reach import to_base, work_points
from hammr.sim.workspace import DEFAULT_WORKSPACE

TASK = get_task("place_on")


class _World:
    """A task World over a compiled scene, with block poses set by hand."""

    def __init__(self, layout: Layout) -> None:
        self.model = scene.build_model(layout)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.held: set[str] = set()

    @property
    def table_height(self) -> float:
        return scene.TABLE_HEIGHT

    def set_body(self, body: str, position, yaw: float = 0.0) -> None:
        adr = int(self.model.jnt_qposadr[int(self.model.body(body).jntadr[0])])
        self.data.qpos[adr : adr + 3] = position
        self.data.qpos[adr + 3 : adr + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        mujoco.mj_forward(self.model, self.data)

    def body_position(self, body: str) -> np.ndarray:
        return self.data.xpos[self.model.body(body).id].copy()

    def body_rotation(self, body: str) -> np.ndarray:
        return self.data.xmat[self.model.body(body).id].reshape(3, 3).copy()

    def joint_position(self, joint: str) -> float:
        raise NotImplementedError

    def tool_position(self) -> np.ndarray:
        return np.zeros(3)

    def is_held(self, body: str) -> bool:
        return body in self.held

    def holding_anything(self) -> bool:
        return bool(self.held)


def test_every_ordered_colour_pair_is_one_variation() -> None:
    assert isinstance(TASK, PlaceOn)
    pairs = [TASK.parameters(v) for v in range(TASK.num_variations)]
    assert len(pairs) == 20 * 19
    seen = {(p["color"], p["destination"]) for p in pairs}
    assert len(seen) == 380
    assert all(p["destination"] != f"{p['color']} cube" for p in pairs)
    assert {p["color"] for p in pairs} == set(COLOR_NAMES)
    assert TASK.parameters(0) == {"color": "red", "destination": "maroon cube"}
    assert TASK.parameters(1) == {"color": "maroon", "destination": "red cube"}
    assert TASK.parameters(379) == {"color": "white", "destination": "black cube"}
    assert {p["color"] for p in pairs[:20]} == set(COLOR_NAMES)  # each colour in turn


def test_nominal_objects_name_both_blocks_and_the_distractors() -> None:
    names = [(o.name, o.kind, o.color, o.count) for o in TASK.objects(21)]
    a, b = TASK.parameters(21)["color"], str(TASK.parameters(21)["destination"]).split()[0]
    assert names == [
        (f"{a} cube", "cube", a, 1),
        (f"{b} cube", "cube", b, 1),
        ("cube", "cube", None, 2),
    ]


@pytest.mark.parametrize("variation", [0, 57, 200, 379])
def test_every_description_plans_this_variation(variation: int) -> None:
    params = TASK.parameters(variation)
    for text in TASK.descriptions(variation):
        plan = Planner().plan(text)
        assert (plan.task, plan.color, plan.destination) == (
            "place_on",
            params["color"],
            params["destination"],
        ), text


@pytest.mark.parametrize("seed", range(6))
def test_layouts_four_distinct_colours_apart_and_reachable_pointing_down(seed: int) -> None:
    variation = seed * 61 % 380
    layout = TASK.sample(np.random.default_rng(seed), variation)
    objects = layout.objects
    assert set(objects) == {"object", "destination", "distractor0", "distractor1"}
    colours = [o.color for o in objects.values()]
    assert len(set(colours)) == 4
    assert objects["object"].color == TASK.parameters(variation)["color"]
    world = _World(layout)
    centres = [world.body_position(o.body) for o in objects.values()]
    for i, p in enumerate(centres):
        for q in centres[i + 1 :]:
            assert math.dist(p[:2], q[:2]) >= PlaceOn.MIN_DISTANCE - 1e-9
    assert all(DEFAULT_WORKSPACE.contains(to_base(p)) for p in work_points(layout))


def test_same_seed_same_layout_randomised_edges_shared() -> None:
    one = TASK.sample(np.random.default_rng(4), 10)
    two = TASK.sample(np.random.default_rng(4), 10)
    assert one.objects == two.objects and one.info["edge"] == two.info["edge"]
    shaded = TASK.sample(np.random.default_rng(4), 10, Randomizer(np.random.default_rng(9)))
    edges = {o.size for o in shaded.objects.values()}
    assert len(edges) == 1 and 0.04 <= shaded.info["edge"] <= 0.06


def test_success_is_resting_on_the_other_block_with_nothing_held() -> None:
    layout = TASK.sample(np.random.default_rng(2), 33)
    world = _World(layout)
    top = layout.objects["object"].body
    below = layout.objects["destination"].body
    edge = float(layout.info["edge"])
    base = world.body_position(below)
    assert not TASK.success(world, layout)  # as laid out: side by side
    world.set_body(top, base + np.array([0.01, -0.01, edge]))
    assert TASK.success(world, layout)
    world.held = {top}
    assert not TASK.success(world, layout)  # still in the gripper
    world.held = set()
    world.set_body(top, base + np.array([edge * 0.6, 0.0, edge]))
    assert not TASK.success(world, layout)  # overhanging: not resting on it
    world.set_body(top, base + np.array([0.0, 0.0, 2.0 * edge]))
    assert not TASK.success(world, layout)  # floating above
    distractor = layout.objects["distractor0"].body
    world.set_body(top, base + np.array([0.0, 0.0, edge]))
    world.set_body(distractor, base + np.array([0.0, 0.0, edge]))
    world.set_body(top, world.body_position(distractor) + np.array([0.0, 0.0, edge]))
    assert not TASK.success(world, layout)  # on a distractor stacked on the block
