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

Success: the target is held by the gripper AND its centre lies inside the zone: within 0.04 of
the zone centre horizontally and 0.198-0.248 above the table.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.colors import COLOR_NAMES
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import (
    CUBE_SIZE,
    NO_CONTACT,
    check_variation,
    cube_body,
    fmt,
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
    ZONE_LOW: ClassVar[float] = 0.198
    ZONE_HIGH: ClassVar[float] = 0.248
    """Heights above the table between which the held block's centre must be, metres."""
    ZONE_RADIUS: ClassVar[float] = 0.04
    """Horizontal distance from the zone centre within which the block's centre must be."""
    ZONE_RGBA: ClassVar[str] = "1 1 1 0.3"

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

    def sample(self, rng: np.random.Generator, variation: int) -> Layout:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        return sample_reachable(self.name, lambda: self._draw(rng, color))

    def _draw(self, rng: np.random.Generator, color: str) -> Layout:
        """One candidate layout; its work points are the target's and the zone's columns."""
        colors = [color, *other_colors(rng, color, 2)]
        frame = layout_frame(random_yaw(rng))
        spots = place_objects(
            rng,
            [(CUBE_SIZE, CUBE_SIZE)] * 3,
            [self.BOUNDARY],
            min_distance=self.MIN_DISTANCE,
            obstacles=[robot_obstacle(frame)],
        )
        (zone_spot,) = place_objects(
            rng,
            [(self.ZONE_DIAMETER, self.ZONE_DIAMETER)],
            [self.BOUNDARY],
            min_distance=0.0,
            rotate=False,
        )
        xml = []
        objects: dict[str, SceneObject] = {}
        roles = ("target", "distractor0", "distractor1")
        for i, (role, c, spot) in enumerate(zip(roles, colors, spots, strict=True)):
            body = f"block{i}"
            pos = frame.to_world(spot.x, spot.y, CUBE_SIZE / 2.0)
            xml.append(cube_body(body, pos, frame.world_yaw(spot.yaw), c))
            objects[role] = SceneObject(body, "cube", c, (CUBE_SIZE,) * 3)
        zone = frame.to_world(zone_spot.x, zone_spot.y, self.ZONE_CENTRE_HEIGHT)
        xml.append(
            f'<body name="lift_zone" pos="{fmt(zone)}">'
            f'<geom name="lift_zone_geom" type="sphere" size="{self.ZONE_DIAMETER / 2:.6f}" '
            f'rgba="{self.ZONE_RGBA}" {NO_CONTACT}/></body>'
        )
        objects["zone"] = SceneObject("lift_zone", "zone", None, (self.ZONE_DIAMETER,) * 3)
        target = frame.to_world(spots[0].x, spots[0].y, CUBE_SIZE / 2.0)
        zone_low = frame.to_world(zone_spot.x, zone_spot.y, self.ZONE_LOW)
        points = (*column(target), *column(zone_low, self.ZONE_CENTRE_HEIGHT - self.ZONE_LOW))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "zone_centre": zone,
            "zone_low": self.ZONE_LOW,
            "zone_high": self.ZONE_HIGH,
            "zone_radius": self.ZONE_RADIUS,
            "work_points": points,
        }
        return Layout(xml="".join(xml), objects=objects, info=info)

    def success(self, world: World, layout: Layout) -> bool:
        body = layout.objects["target"].body
        if not world.is_held(body):
            return False
        block = world.body_position(body)
        zone = world.body_position(layout.objects["zone"].body)
        radial = math.hypot(float(block[0] - zone[0]), float(block[1] - zone[1]))
        height = float(block[2]) - world.table_height
        return radial <= self.ZONE_RADIUS and self.ZONE_LOW <= height <= self.ZONE_HIGH
