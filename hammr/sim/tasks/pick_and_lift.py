"""PickAndLift: pick up the block of the named colour and lift it into the target zone.

Layout (layout frame at the workspace centre, randomly yawed): a target cube and two
distractor cubes (0.05, 0.125 kg) placed in a 0.43 x 0.565 boundary, at least 0.1 apart, each
with a random yaw; a lift zone whose centre floats 0.248 above the table over a point sampled
in the same boundary, shown as a translucent, non-collidable sphere of diameter 0.08.

Variations: 20, the target's colour; the distractors get two other distinct colours.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the arm's workspace holds the target's centre with the column ``reach.WORK_COLUMN`` above it
(grasp, approach and lift) and the zone's centre with the column down to 0.198 above the
table (where the block is held); the distractors may lie anywhere.

Randomised world: one cube edge in 4-6 cm for all three cubes (mass keeps the density), the
zone's diameter about +-20 %, shades of the named colours.

Success (RLBench's): the target is held by the gripper (both fingers touch it with the gripper
closed: a contact check, for scoring only) AND its centre lies inside the lift-target sphere
(within the zone's actual radius of its centre).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.colors import COLOR_NAMES
from hammr.sim.parts import Body, Geom
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.scripted import SLOW_SPEED, ScriptedRun, cube_yaws, pick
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
from hammr.sim.tasks.reach import column, robot_obstacle, sample_reachable

__all__ = ["PickAndLift"]


class PickAndLift(Task):
    """Lift the block of the variation's colour into the lift zone and hold it there."""

    name: ClassVar[str] = "pick_and_lift"
    aliases: ClassVar[tuple[str, ...]] = ("PickAndLift",)
    num_variations: ClassVar[int] = len(COLOR_NAMES)

    BOUNDARY: ClassVar[Boundary] = Boundary((0.0, 0.0), (0.43, 0.565))
    MIN_DISTANCE: ClassVar[float] = 0.1
    ZONE_DIAMETER: ClassVar[float] = 0.08
    ZONE_CENTRE_HEIGHT: ClassVar[float] = 0.248
    """Height of the zone centre above the table, metres."""
    ZONE_WORK_DEPTH: ClassVar[float] = 0.05
    """How far below the zone centre the arm must reach with the block (the work column),
    metres (RLBench's zone reached 0.198-0.248 above the table)."""
    ZONE_RGBA: ClassVar[tuple[float, float, float, float]] = (1.0, 1.0, 1.0, 0.3)

    def parameters(self, variation: int) -> dict[str, object]:
        return {"color": COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        return (
            f"pick up the {color} block and lift it up to the target",
            f"grasp the {color} block and lift it to the target",
            f"lift the {color} block up to the target",
            f"pick up the {color} cube and raise it into the target zone",
            f"take the {color} block and hold it up at the target",
        )

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        cube = (CUBE_SIZE,) * 3
        return (
            ObjectDescription(f"{color} cube", "cube", color, cube),
            ObjectDescription("cube", "cube", None, cube, count=2),
            ObjectDescription("lift target", "zone", None, (self.ZONE_DIAMETER,) * 3),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, color, look))

    def _draw(self, rng: np.random.Generator, color: str, look: Randomizer) -> Layout:
        """One candidate layout; its work points are the target's and the zone's columns."""
        colors = [color, *other_colors(rng, color, 2)]
        frame = layout_frame(random_yaw(rng))
        edge = look.cube_size(CUBE_SIZE)
        zone_diameter = self.ZONE_DIAMETER * look.scale()
        spots = place_objects(
            rng,
            [(edge, edge)] * 3,
            [self.BOUNDARY],
            min_distance=self.MIN_DISTANCE,
            obstacles=[robot_obstacle(frame)],
        )
        (zone_spot,) = place_objects(
            rng,
            [(zone_diameter, zone_diameter)],
            [self.BOUNDARY],
            min_distance=0.0,
            rotate=False,
        )
        bodies = []
        objects: dict[str, SceneObject] = {}
        roles = ("target", "distractor0", "distractor1")
        for i, (role, c, spot) in enumerate(zip(roles, colors, spots, strict=True)):
            body = f"block{i}"
            pos = frame.to_world(spot.x, spot.y, edge / 2.0)
            rgba = look.rgba(c)
            bodies.append(cube_body(body, pos, frame.world_yaw(spot.yaw), rgba, edge))
            objects[role] = SceneObject(body, "cube", c, (edge,) * 3, rgb=rgba[:3])
        zone = frame.to_world(zone_spot.x, zone_spot.y, self.ZONE_CENTRE_HEIGHT)
        radius = zone_diameter / 2.0
        marker = Geom("lift_zone_geom", "sphere", (radius, 0.0, 0.0), self.ZONE_RGBA, collide=False)
        bodies.append(Body("lift_zone", zone, geoms=(marker,)))
        objects["zone"] = SceneObject("lift_zone", "zone", None, (zone_diameter,) * 3)
        target = frame.to_world(spots[0].x, spots[0].y, edge / 2.0)
        depth = self.ZONE_WORK_DEPTH
        zone_low = frame.to_world(zone_spot.x, zone_spot.y, self.ZONE_CENTRE_HEIGHT - depth)
        points = (*column(target), *column(zone_low, depth))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "zone_centre": zone,
            "zone_radius": radius,
            "work_points": points,
        }
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def success(self, world: World, layout: Layout) -> bool:
        body = layout.objects["target"].body
        if not world.is_held(body):
            return False
        block = world.body_position(body)
        zone = world.body_position(layout.objects["zone"].body)
        return math.dist(block, zone) <= float(layout.info["zone_radius"])  # type: ignore[arg-type]

    def solve(self, run: ScriptedRun) -> None:
        """Pick the target block and carry it into the lift-target sphere."""
        target = run.truth().objects["target"]
        if not pick(run, "target", cube_yaws(target.yaw), 0.0):
            return
        truth = run.truth()
        zone = truth.objects["zone"].position  # the lift-target sphere's centre
        offset = truth.objects["target"].position - run.tool()
        run.travel(zone - offset, speed=SLOW_SPEED)
        run.wait(0.3)


register(PickAndLift())
