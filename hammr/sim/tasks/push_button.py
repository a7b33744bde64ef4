"""PushButton: press the button whose base has the named colour.

Layout (world frame): one button somewhere in the 0.43 x 0.565 workspace boundary around the
workspace centre, with a random yaw. Its base is a fixed 0.1 x 0.1 x 0.02 box in the
variation's colour; its cap is a red cylinder of diameter 0.056 on a vertical prismatic joint
(``button_joint``, metres, positive up) with a spring of 250 N/m, travel -0.007..+0.003. The
cap is gravity-compensated, so the spring rests at 0.

Variations: 18, the base colour: the 20 RLBench colours minus red and lime.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the column from the cap's top up to ``reach.WORK_COLUMN`` above it (where the tool presses and
approaches) lies inside the arm's workspace.

Randomised world: the whole button (base and cap) is scaled by about +-20 % (its travel and
spring are kept), its colours are shades of the named ones.

Success: the cap moved more than 0.003 from its start (along the base's up axis).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.colors import COLOR_NAMES
from hammr.sim.parts import Body, Geom, Joint
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.scripted import SLOW_SPEED, ScriptedRun
from hammr.sim.tasks import register
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import check_variation, layout_frame
from hammr.sim.tasks.placement import Boundary, place_objects, random_yaw, yaw_quat
from hammr.sim.tasks.reach import column, robot_obstacle, sample_reachable

__all__ = ["PushButton"]

COLORS: tuple[str, ...] = tuple(c for c in COLOR_NAMES if c not in ("red", "lime"))
"""Base colours, in RLBench order without red and lime (variation ``i`` uses ``COLORS[i]``)."""


class PushButton(Task):
    """Push the spring-loaded button with the variation's base colour."""

    name: ClassVar[str] = "push_button"
    aliases: ClassVar[tuple[str, ...]] = ("PushButton",)
    num_variations: ClassVar[int] = len(COLORS)

    BOUNDARY: ClassVar[Boundary] = Boundary((0.0, 0.0), (0.43, 0.565))
    BASE_SIZE: ClassVar[tuple[float, float, float]] = (0.1, 0.1, 0.02)
    CAP_DIAMETER: ClassVar[float] = 0.056
    CAP_HEIGHT: ClassVar[float] = 0.02
    CAP_GAP: ClassVar[float] = 0.008
    """Height of the cap's bottom above the base's top at rest, metres (exceeds the travel)."""
    STIFFNESS: ClassVar[float] = 250.0
    """Spring stiffness, N/m."""
    DAMPING: ClassVar[float] = 3.0
    """Joint damping, N s/m (about critical for the cap's mass)."""
    CAP_MASS: ClassVar[float] = 0.02
    TRAVEL: ClassVar[tuple[float, float]] = (-0.007, 0.003)
    THRESHOLD: ClassVar[float] = 0.003
    """Displacement that counts as pressed, metres."""

    def parameters(self, variation: int) -> dict[str, object]:
        return {"color": COLORS[check_variation(self.name, variation, self.num_variations)]}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        color = COLORS[check_variation(self.name, variation, self.num_variations)]
        return (
            f"push the {color} button",
            f"press the {color} button",
            f"push down the {color} button",
            f"press the button with the {color} base",
            f"press down on the {color} button",
        )

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        color = COLORS[check_variation(self.name, variation, self.num_variations)]
        height = self.BASE_SIZE[2] + self.CAP_GAP + self.CAP_HEIGHT
        return (
            ObjectDescription(f"{color} button", "button", color, (*self.BASE_SIZE[:2], height)),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        color = COLORS[check_variation(self.name, variation, self.num_variations)]
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, color, look))

    def _draw(self, rng: np.random.Generator, color: str, look: Randomizer) -> Layout:
        """One candidate layout; its work points are the column above the cap's top."""
        k = look.scale()
        base_size = (self.BASE_SIZE[0] * k, self.BASE_SIZE[1] * k, self.BASE_SIZE[2] * k)
        cap_diameter, cap_height = self.CAP_DIAMETER * k, self.CAP_HEIGHT * k
        frame = layout_frame(random_yaw(rng))
        (spot,) = place_objects(
            rng,
            [base_size[:2]],
            [self.BOUNDARY],
            min_distance=0.0,
            rotate=True,
            obstacles=[robot_obstacle(frame)],
        )
        bx, by, bz = base_size[0] / 2, base_size[1] / 2, base_size[2] / 2
        pos = frame.to_world(spot.x, spot.y, bz)
        yaw = frame.world_yaw(spot.yaw)
        cap_r, cap_h = cap_diameter / 2, cap_height / 2
        cap_z = bz + self.CAP_GAP + cap_h
        base_rgba = look.rgba(color)
        cap_rgba = look.rgba("red")
        cap = Body(
            "button_cap",
            (0.0, 0.0, cap_z),
            gravcomp=1.0,
            joints=(
                Joint(
                    "button_joint",
                    "slide",
                    range=self.TRAVEL,
                    stiffness=self.STIFFNESS,
                    damping=self.DAMPING,
                ),
            ),
            geoms=(
                Geom(
                    "button_cap_geom", "cylinder", (cap_r, cap_h, 0.0), cap_rgba, mass=self.CAP_MASS
                ),
            ),
        )
        button = Body(
            "button",
            pos,
            yaw_quat(yaw),
            geoms=(Geom("button_base_geom", "box", (bx, by, bz), base_rgba),),
            children=(cap,),
        )
        height = base_size[2] + self.CAP_GAP + cap_height
        cap_top = frame.to_world(spot.x, spot.y, height)
        objects = {
            "button": SceneObject("button", "button", color, base_size, rgb=base_rgba[:3]),
            "cap": SceneObject(
                "button_cap", "button", "red", (cap_diameter,) * 2 + (cap_height,), rgb=cap_rgba[:3]
            ),
        }
        return Layout(
            bodies=(button,),
            objects=objects,
            info={
                "layout_origin": frame.origin,
                "layout_yaw": frame.yaw,
                "joint": "button_joint",
                "start": 0.0,
                "cap_rest_offset": cap_z,
                "threshold": self.THRESHOLD,
                "cap_top_height": height,
                "work_points": tuple(column(cap_top)),
            },
            initial_joints={"button_joint": 0.0},
        )

    def success(self, world: World, layout: Layout) -> bool:
        # The cap's travel is measured from the poses of the two bodies (it equals the
        # joint's displacement), along the base's up axis.
        base = layout.objects["button"].body
        cap = layout.objects["cap"].body
        local = world.body_rotation(base).T @ (world.body_position(cap) - world.body_position(base))
        rest = float(layout.info["cap_rest_offset"])  # type: ignore[arg-type]
        return abs(float(local[2]) - rest) > self.THRESHOLD

    def solve(self, run: ScriptedRun) -> None:
        """Close the hand, come down on the cap from above until it is pressed, and rise."""
        cap = run.truth().objects["cap"]
        top = cap.position[2] + cap.size[2] / 2.0
        above = np.array([*cap.position[:2], top + TIP_OFFSET + 0.06])
        run.grip("close")
        run.travel(above)
        run.move(np.array([*cap.position[:2], top + TIP_OFFSET - 0.0055]), speed=SLOW_SPEED)
        run.wait(0.2)
        run.move(above, speed=SLOW_SPEED)


register(PushButton())
