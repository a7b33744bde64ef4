"""ReachTarget: bring the gripper to the sphere of the named colour.

Layout (world frame, around the workspace centre on the table top): a target sphere and two
distractor spheres, diameter 0.05, not collidable, floating at centres uniform in
x +-0.225, y +-0.325, z 0.025-0.475 above the table, at least 0.2 apart. The layout is not yawed.

Variations: 20, the target's colour (``hammr.colors.COLOR_NAMES[variation]``); the
distractors get two other distinct colours.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the target's centre lies inside the arm's workspace; the distractors may lie anywhere.

Success: the tool centre point within 0.05 of the target centre horizontally and within
0.04 vertically.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.colors import COLOR_NAMES
from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import NO_CONTACT, check_variation, fmt, other_colors, rgba
from hammr.sim.tasks.placement import sample_points
from hammr.sim.tasks.reach import sample_reachable

__all__ = ["ReachTarget"]


class ReachTarget(Task):
    """Reach the sphere of the variation's colour among three floating spheres."""

    name: ClassVar[str] = "reach_target"
    aliases: ClassVar[tuple[str, ...]] = ("ReachTarget",)
    num_variations: ClassVar[int] = len(COLOR_NAMES)

    DIAMETER: ClassVar[float] = 0.05
    """Sphere diameter, metres."""
    LOW: ClassVar[tuple[float, float, float]] = (-0.225, -0.325, 0.025)
    HIGH: ClassVar[tuple[float, float, float]] = (0.225, 0.325, 0.475)
    """Sampling box of the sphere centres relative to the workspace centre, metres."""
    MIN_DISTANCE: ClassVar[float] = 0.2
    RADIAL_TOLERANCE: ClassVar[float] = 0.05
    VERTICAL_TOLERANCE: ClassVar[float] = 0.04

    def parameters(self, variation: int) -> dict[str, object]:
        v = check_variation(self.name, variation, self.num_variations)
        return {"color": COLOR_NAMES[v]}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        return (
            f"reach the {color} target",
            f"reach the {color} sphere",
            f"touch the {color} ball with the gripper",
            f"move the gripper to the {color} ball",
            f"go to the {color} target",
        )

    def sample(self, rng: np.random.Generator, variation: int) -> Layout:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        return sample_reachable(self.name, lambda: self._draw(rng, color))

    def _draw(self, rng: np.random.Generator, color: str) -> Layout:
        """One candidate layout; its work point is the target's centre (world frame)."""
        colors = [color, *other_colors(rng, color, 2)]
        centres = sample_points(rng, self.LOW, self.HIGH, 3, min_distance=self.MIN_DISTANCE)
        origin = np.asarray(WORKSPACE_CENTRE, dtype=np.float64)
        roles = ("target", "distractor0", "distractor1")
        bodies = ("target_sphere", "distractor_sphere0", "distractor_sphere1")
        radius = self.DIAMETER / 2.0
        xml = []
        objects = {}
        for role, body, c, centre in zip(roles, bodies, colors, centres, strict=True):
            pos = origin + centre
            xml.append(
                f'<body name="{body}" pos="{fmt(pos)}">'
                f'<geom name="{body}_geom" type="sphere" size="{radius:.6f}" '
                f'rgba="{rgba(c)}" {NO_CONTACT}/></body>'
            )
            objects[role] = SceneObject(body, "sphere", c, (self.DIAMETER,) * 3)
        target = tuple(float(v) for v in origin + centres[0])
        info = {"target_body": bodies[0], "work_points": (target,)}
        return Layout(xml="".join(xml), objects=objects, info=info)

    def success(self, world: World, layout: Layout) -> bool:
        target = world.body_position(layout.objects["target"].body)
        tool = world.tool_position()
        radial = math.hypot(float(tool[0] - target[0]), float(tool[1] - target[1]))
        vertical = abs(float(tool[2] - target[2]))
        return radial <= self.RADIAL_TOLERANCE and vertical <= self.VERTICAL_TOLERANCE
