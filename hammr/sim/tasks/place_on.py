"""PlaceOn: put the block of one named colour on the block of another.

Layout (RLBench-like; layout frame at the workspace centre, randomly yawed): the block to place,
the block to place it on (another colour) and two distractor blocks of two further colours
(all 0.05, 0.125 kg), placed in a 0.43 x 0.565 boundary at least 0.1 apart, each with a random
yaw, clear of the robot's pedestal.

Variations: 380 = every ordered pair of distinct colours: variation ``v`` puts the block of
colour ``COLOR_NAMES[v % 20]`` on the ``(v // 20)``-th of the other 19 colours (in
``COLOR_NAMES`` order), so that consecutive variations change the block's colour.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the arm reaches the column ``reach.WORK_COLUMN`` above the block to place (grasp, approach and
lift) and the same column above the top of the block it goes on (carry and release); the
distractors may lie anywhere. Both columns must also lie where the tool reaches pointing
straight down (``hammr.sim.workspace.DEFAULT_WORKSPACE``): the grasp and the release on a
block come from above.

Randomised world: one cube edge in 4-6 cm for all four cubes (mass keeps the density), shades
of the named colours.

Success: the block rests on the other: its centre lies within half an edge of the lower block's
centre horizontally and one edge (+-25 %) above it, the lower block still stands on the table,
AND the gripper holds nothing.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.colors import COLOR_NAMES
from hammr.errors import InvalidInputError
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.scripted import STACK_CLEARANCE, ScriptedRun, cube_yaws, pick, put_held_on
from hammr.sim.tasks import register
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import (
    CUBE_SIZE,
    check_variation,
    cube_body,
    layout_frame,
    other_colors,
)
from hammr.sim.tasks.placement import Boundary, place_objects, random_yaw
from hammr.sim.tasks.reach import (
    MAX_RESAMPLES,
    column,
    robot_obstacle,
    sample_reachable,
    to_base,
    work_points,
)
from hammr.sim.workspace import DEFAULT_WORKSPACE

__all__ = ["PlaceOn"]

_OTHERS = len(COLOR_NAMES) - 1


class PlaceOn(Task):
    """Put the block of the variation's first colour on the block of its second colour."""

    name: ClassVar[str] = "place_on"
    aliases: ClassVar[tuple[str, ...]] = ("PlaceOn", "PutBlockOnBlock")
    num_variations: ClassVar[int] = len(COLOR_NAMES) * _OTHERS

    BOUNDARY: ClassVar[Boundary] = Boundary((0.0, 0.0), (0.43, 0.565))
    MIN_DISTANCE: ClassVar[float] = 0.1
    HEIGHT_TOLERANCE: ClassVar[float] = 0.25
    """How far (in edges) the placed block's centre may be from one edge above the other's."""
    STANDING_TOLERANCE: ClassVar[float] = 0.01
    """How far (m) the lower block's centre may be from half an edge above the table."""

    def _colours(self, variation: int) -> tuple[str, str]:
        v = check_variation(self.name, variation, self.num_variations)
        colour = COLOR_NAMES[v % len(COLOR_NAMES)]
        others = [c for c in COLOR_NAMES if c != colour]
        return colour, others[v // len(COLOR_NAMES)]

    def parameters(self, variation: int) -> dict[str, object]:
        colour, destination = self._colours(variation)
        return {"color": colour, "destination": f"{destination} cube"}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        a, b = self._colours(variation)
        return (
            f"put the {a} block on the {b} block",
            f"place the {a} block on top of the {b} block",
            f"stack the {a} block on the {b} block",
            f"set the {a} cube on the {b} cube",
            f"pick up the {a} block and put it on the {b} block",
            f"put the {a} cube on top of the {b} cube",
        )

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        a, b = self._colours(variation)
        cube = (CUBE_SIZE,) * 3
        return (
            ObjectDescription(f"{a} cube", "cube", a, cube),
            ObjectDescription(f"{b} cube", "cube", b, cube),
            ObjectDescription("cube", "cube", None, cube, count=2),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        colour, destination = self._colours(variation)
        look = randomizer or NOMINAL

        def draw() -> Layout:
            for _ in range(MAX_RESAMPLES):
                layout = self._draw(rng, colour, destination, look)
                if all(DEFAULT_WORKSPACE.contains(to_base(p)) for p in work_points(layout)):
                    return layout
            raise InvalidInputError(f"Task {self.name!r} found no layout the arm reaches.")

        return sample_reachable(self.name, draw)

    def _draw(
        self, rng: np.random.Generator, colour: str, destination: str, look: Randomizer
    ) -> Layout:
        """One candidate layout; its work points are the two blocks' columns."""
        distractors = other_colors(rng, colour, 3)
        distractors = [c for c in distractors if c != destination][:2]
        colours = [colour, destination, *distractors]
        frame = layout_frame(random_yaw(rng))
        edge = look.cube_size(CUBE_SIZE)
        spots = place_objects(
            rng,
            [(edge, edge)] * 4,
            [self.BOUNDARY],
            min_distance=self.MIN_DISTANCE,
            obstacles=[robot_obstacle(frame)],
        )
        bodies = []
        objects: dict[str, SceneObject] = {}
        roles = ("object", "destination", "distractor0", "distractor1")
        points: list[tuple[float, float, float]] = []
        for i, (role, c, spot) in enumerate(zip(roles, colours, spots, strict=True)):
            body = f"place_block{i}"
            pos = frame.to_world(spot.x, spot.y, edge / 2.0)
            rgba = look.rgba(c)
            bodies.append(cube_body(body, pos, frame.world_yaw(spot.yaw), rgba, edge))
            objects[role] = SceneObject(body, "cube", c, (edge,) * 3, rgb=rgba[:3])
            if role == "object":
                points += column(pos)
            elif role == "destination":
                points += column((pos[0], pos[1], pos[2] + edge))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "edge": edge,
            "work_points": tuple(points),
        }
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def resting_on(self, world: World, layout: Layout) -> bool:
        """Whether the block to place rests on the other, which stands on the table."""
        edge = float(layout.info["edge"])  # type: ignore[arg-type]
        top = world.body_position(layout.objects["object"].body)
        below = world.body_position(layout.objects["destination"].body)
        sideways = math.hypot(float(top[0] - below[0]), float(top[1] - below[1]))
        above = float(top[2] - below[2])
        standing = abs(float(below[2]) - world.table_height - edge / 2.0)
        return (
            sideways <= edge / 2.0
            and abs(above - edge) <= self.HEIGHT_TOLERANCE * edge
            and standing <= self.STANDING_TOLERANCE
        )

    def success(self, world: World, layout: Layout) -> bool:
        return self.resting_on(world, layout) and not world.holding_anything()

    def solve(self, run: ScriptedRun) -> None:
        """Pick the block, passing over the destination, and put it on the destination's top."""
        truth = run.truth()
        below = truth.objects["destination"]
        block = truth.objects["object"]
        top = float(below.position[2] + 0.5 * below.size[2])
        if not pick(
            run, "object", cube_yaws(block.yaw), 0.0, clear_z=top + TIP_OFFSET + STACK_CLEARANCE
        ):
            return
        put_held_on(run, "object", below.position[:2].copy(), below.yaw, top, 0.004)
        run.wait(0.3)


register(PlaceOn())
