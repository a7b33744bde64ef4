"""ReachTarget: bring the gripper to the sphere of the named colour.

Layout (world frame, around the workspace centre on the table top): a target sphere and two
distractor spheres, diameter 0.05, not collidable, floating at centres uniform in
x +-0.225, y +-0.325, z 0.025-0.475 above the table, at least 0.2 apart. The layout is not yawed.

Variations: 20, the target's colour (``hammr.colors.COLOR_NAMES[variation]``); the
distractors get two other distinct colours.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the target's centre lies inside the arm's workspace; the distractors may lie anywhere. A layout
whose target no camera sees at the start (hidden behind the arm at its home posture) is drawn
again too (``Task.in_view``).

Randomised world: the spheres' diameter varies by about +-20 % (one draw for all three) and
their colours are shades of the named ones.

Success (RLBench's): the tool centre point, the fingertip point between the pads, lies inside
the target sphere (within its actual radius of its centre).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.colors import COLOR_NAMES
from hammr.sim.parts import Body, Geom
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.scripted import ScriptedRun
from hammr.sim.tasks import register
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import check_variation, other_colors, vec3
from hammr.sim.tasks.placement import sample_points
from hammr.sim.tasks.reach import sample_reachable

__all__ = ["ReachTarget"]


class ReachTarget(Task):
    """Reach the sphere of the variation's colour among three floating spheres."""

    name: ClassVar[str] = "reach_target"
    aliases: ClassVar[tuple[str, ...]] = ("ReachTarget",)
    num_variations: ClassVar[int] = len(COLOR_NAMES)
    in_view: ClassVar[tuple[str, ...]] = ("target",)

    DIAMETER: ClassVar[float] = 0.05
    """Sphere diameter, metres."""
    LOW: ClassVar[tuple[float, float, float]] = (-0.225, -0.325, 0.025)
    HIGH: ClassVar[tuple[float, float, float]] = (0.225, 0.325, 0.475)
    """Sampling box of the sphere centres relative to the workspace centre, metres."""
    MIN_DISTANCE: ClassVar[float] = 0.2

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

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        size = (self.DIAMETER,) * 3
        return (
            ObjectDescription(f"{color} sphere", "sphere", color, size),
            ObjectDescription("sphere", "sphere", None, size, count=2),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        color = COLOR_NAMES[check_variation(self.name, variation, self.num_variations)]
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, color, look))

    def _draw(self, rng: np.random.Generator, color: str, look: Randomizer) -> Layout:
        """One candidate layout; its work point is the target's centre (world frame)."""
        colors = [color, *other_colors(rng, color, 2)]
        centres = sample_points(rng, self.LOW, self.HIGH, 3, min_distance=self.MIN_DISTANCE)
        origin = np.asarray(WORKSPACE_CENTRE, dtype=np.float64)
        roles = ("target", "distractor0", "distractor1")
        names = ("target_sphere", "distractor_sphere0", "distractor_sphere1")
        diameter = self.DIAMETER * look.scale()
        radius = diameter / 2.0
        bodies = []
        objects = {}
        for role, body, c, centre in zip(roles, names, colors, centres, strict=True):
            rgba = look.rgba(c)
            geom = Geom(f"{body}_geom", "sphere", (radius, 0.0, 0.0), rgba, collide=False)
            bodies.append(Body(body, vec3(origin + centre), geoms=(geom,)))
            objects[role] = SceneObject(body, "sphere", c, (diameter,) * 3, rgb=rgba[:3])
        target = vec3(origin + centres[0])
        info = {"target_body": names[0], "target_radius": radius, "work_points": (target,)}
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def success(self, world: World, layout: Layout) -> bool:
        target = world.body_position(layout.objects["target"].body)
        tool = world.tool_position()
        radius = float(layout.info["target_radius"])  # type: ignore[arg-type]
        return math.dist(tool, target) <= radius

    def solve(self, run: ScriptedRun) -> None:
        """Travel to the target's centre, the fingertips kept off the table."""
        goal = np.array(run.truth().objects["target"].position, float)
        goal[2] = max(goal[2], TIP_OFFSET + 0.02)
        run.travel(goal)


register(ReachTarget())
