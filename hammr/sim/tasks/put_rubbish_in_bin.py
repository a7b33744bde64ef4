"""PutRubbishInBin: put the crumpled paper into the bin, leaving the tomatoes.

Layout (layout frame at a random point near the workspace centre, randomly yawed): a fixed
open bin of 0.20 x 0.20 x 0.19 on one side; on the other, three spots for the rubbish (silver
crumpled paper, bounding box 0.094 x 0.087 x 0.035) and two red tomatoes (0.065 wide, 0.075
tall). As in RLBench, each episode the rubbish swaps its spot with one of the tomatoes or with
neither (three cases); every item also gets a random yaw.

The paper is a compact core (0.056 x 0.052 x 0.035) with two flat lobes at diagonally opposite
ends; across the core's width (its local y) it fits between the open fingers.

Variations: 1.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the arm's workspace holds, at all three item spots (the rubbish may stand on any), the column
from the rubbish's centre up to ``CARRY_HEIGHT`` (grasp, approach, lift), and the point
``CARRY_HEIGHT`` above the bin's centre (where the rubbish is let go).

Success: the rubbish's centre lies inside the bin (within its inner walls, between its floor
and its rim).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import (
    CONTACT,
    NO_CONTACT,
    check_variation,
    fmt,
    layout_frame,
    rgba,
    yaw_quat_str,
)
from hammr.sim.tasks.placement import LayoutFrame, random_yaw
from hammr.sim.tasks.reach import column, sample_reachable

__all__ = ["PutRubbishInBin"]

_BIN_RGBA = "0.20 0.22 0.26 1"
_STEM_RGBA = "0.15 0.45 0.10 1"


class PutRubbishInBin(Task):
    """Pick up the rubbish and drop it into the bin."""

    name: ClassVar[str] = "put_rubbish_in_bin"
    aliases: ClassVar[tuple[str, ...]] = ("PutRubbishInBin",)
    num_variations: ClassVar[int] = 1

    ORIGIN_JITTER: ClassVar[tuple[float, float]] = (0.05, 0.05)
    """Half ranges of the layout origin's random offset from the workspace centre (x, y), m."""
    BIN_SPOT: ClassVar[tuple[float, float]] = (0.0, 0.12)
    ITEM_SPOTS: ClassVar[tuple[tuple[float, float], ...]] = (
        (-0.1, -0.1),
        (0.0, -0.13),
        (0.1, -0.1),
    )
    """Layout-frame spots of the bin and of rubbish, tomato0, tomato1 before the swap, m."""
    BIN_SIZE: ClassVar[tuple[float, float, float]] = (0.2, 0.2, 0.19)
    BIN_WALL: ClassVar[float] = 0.006
    RUBBISH_SIZE: ClassVar[tuple[float, float, float]] = (0.094, 0.087, 0.035)
    RUBBISH_MASS: ClassVar[float] = 0.03
    TOMATO_SIZE: ClassVar[tuple[float, float, float]] = (0.065, 0.065, 0.075)
    TOMATO_MASS: ClassVar[float] = 0.1
    CARRY_HEIGHT: ClassVar[float] = 0.30
    """Height above the table of the tool carrying the rubbish over the bin's rim, metres."""

    def parameters(self, variation: int) -> dict[str, object]:
        check_variation(self.name, variation, self.num_variations)
        return {}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        check_variation(self.name, variation, self.num_variations)
        return (
            "put rubbish in bin",
            "put the rubbish in the bin",
            "drop the rubbish into the bin",
            "pick up the rubbish and leave it in the trash can",
            "throw away the trash, leaving it in the bin",
            "remove the rubbish from the table and put it in the bin",
        )

    def sample(self, rng: np.random.Generator, variation: int) -> Layout:
        check_variation(self.name, variation, self.num_variations)
        return sample_reachable(self.name, lambda: self._draw(rng))

    def _draw(self, rng: np.random.Generator) -> Layout:
        """One candidate layout; its work points are the spots' columns and the drop point."""
        base = layout_frame(random_yaw(rng))
        jx, jy = self.ORIGIN_JITTER
        ox, oy, oz = base.to_world(float(rng.uniform(-jx, jx)), float(rng.uniform(-jy, jy)), 0.0)
        frame = LayoutFrame((ox, oy, oz), base.yaw)
        swap = int(rng.integers(3))  # 0: none, 1: rubbish <-> tomato0, 2: rubbish <-> tomato1
        spots = list(self.ITEM_SPOTS)
        if swap:
            spots[0], spots[swap] = spots[swap], spots[0]
        yaws = [frame.world_yaw(random_yaw(rng)) for _ in range(3)]

        bin_pos = frame.to_world(*self.BIN_SPOT, self.BIN_SIZE[2] / 2.0)
        xml = [self._bin_xml(bin_pos, frame.world_yaw(0.0))]
        rubbish_pos = frame.to_world(*spots[0], self.RUBBISH_SIZE[2] / 2.0)
        xml.append(self._rubbish_xml(rubbish_pos, yaws[0]))
        for i in (1, 2):
            pos = frame.to_world(*spots[i], self.TOMATO_SIZE[2] / 2.0)
            xml.append(self._tomato_xml(f"tomato{i - 1}", pos, yaws[i]))
        objects = {
            "rubbish": SceneObject("rubbish", "rubbish", "silver", self.RUBBISH_SIZE),
            "bin": SceneObject("bin", "bin", None, self.BIN_SIZE),
            "tomato0": SceneObject("tomato0", "tomato", "red", self.TOMATO_SIZE),
            "tomato1": SceneObject("tomato1", "tomato", "red", self.TOMATO_SIZE),
        }
        inner = self.BIN_SIZE[0] / 2.0 - self.BIN_WALL
        lift = self.CARRY_HEIGHT - self.RUBBISH_SIZE[2] / 2.0
        points = [
            p
            for spot in self.ITEM_SPOTS
            for p in column(frame.to_world(*spot, self.RUBBISH_SIZE[2] / 2.0), lift)
        ]
        points.append(frame.to_world(*self.BIN_SPOT, self.CARRY_HEIGHT))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "swap": swap,
            "bin_inner_half": inner,
            "bin_floor": -self.BIN_SIZE[2] / 2.0 + self.BIN_WALL,
            "bin_rim": self.BIN_SIZE[2] / 2.0,
            "rubbish_grasp_axis": "y",
            "carry_height": self.CARRY_HEIGHT,
            "work_points": tuple(points),
        }
        return Layout(xml="".join(xml), objects=objects, info=info)

    def _bin_xml(self, pos: tuple[float, float, float], yaw: float) -> str:
        sx, sy, sz = (v / 2.0 for v in self.BIN_SIZE)
        w = self.BIN_WALL / 2.0
        walls = [
            ("floor", (0.0, 0.0, -sz + w), (sx, sy, w)),
            ("wall_px", (sx - w, 0.0, 0.0), (w, sy, sz)),
            ("wall_nx", (-sx + w, 0.0, 0.0), (w, sy, sz)),
            ("wall_py", (0.0, sy - w, 0.0), (sx, w, sz)),
            ("wall_ny", (0.0, -sy + w, 0.0), (sx, w, sz)),
        ]
        geoms = "".join(
            f'<geom name="bin_{n}" type="box" pos="{fmt(p)}" size="{fmt(s)}" '
            f'rgba="{_BIN_RGBA}" {CONTACT}/>'
            for n, p, s in walls
        )
        return f'<body name="bin" pos="{fmt(pos)}" quat="{yaw_quat_str(yaw)}">{geoms}</body>'

    def _rubbish_xml(self, pos: tuple[float, float, float], yaw: float) -> str:
        hz = self.RUBBISH_SIZE[2] / 2.0
        silver = rgba("silver")
        # Core (grasped across its local y), lobes reaching the bounding box's x and y ends,
        # and two small tilted crumples on top for the look.
        parts = [
            ("core", "box", (0.0, 0.0, 0.0), "1 0 0 0", (0.028, 0.026, hz), 0.02, True),
            (
                "lobe0",
                "ellipsoid",
                (0.03, 0.016, -0.003),
                "1 0 0 0",
                (0.017, 0.0275, 0.0135),
                0.004,
                True,
            ),
            (
                "lobe1",
                "ellipsoid",
                (-0.03, -0.016, -0.003),
                "1 0 0 0",
                (0.017, 0.0275, 0.0135),
                0.004,
                True,
            ),
            (
                "crumple0",
                "ellipsoid",
                (0.008, 0.006, 0.0095),
                "0.97 0.1 0.12 0.2",
                (0.016, 0.012, 0.006),
                0.001,
                False,
            ),
            (
                "crumple1",
                "ellipsoid",
                (-0.01, -0.008, 0.0095),
                "0.96 -0.12 0.1 -0.24",
                (0.014, 0.011, 0.006),
                0.001,
                False,
            ),
        ]
        geoms = []
        for n, kind, p, q, s, mass, collide in parts:
            contact = CONTACT if collide else NO_CONTACT
            geoms.append(
                f'<geom name="rubbish_{n}" type="{kind}" pos="{fmt(p)}" quat="{q}" size="{fmt(s)}" '
                f'mass="{mass:.6f}" rgba="{silver}" {contact}/>'
            )
        return (
            f'<body name="rubbish" pos="{fmt(pos)}" quat="{yaw_quat_str(yaw)}">'
            f'<freejoint name="rubbish_free"/>{"".join(geoms)}</body>'
        )

    def _tomato_xml(self, name: str, pos: tuple[float, float, float], yaw: float) -> str:
        r = self.TOMATO_SIZE[0] / 2.0
        h = self.TOMATO_SIZE[2] / 2.0
        # The visible ellipsoid collides, so what cameras see is what the hand can touch; a
        # flat-bottomed cylinder (group 3, not rendered) inside its lower part keeps it upright.
        low = 0.5 * h  # half-height of the cylinder, which spans the lower half of the tomato
        return (
            f'<body name="{name}" pos="{fmt(pos)}" quat="{yaw_quat_str(yaw)}">'
            f'<freejoint name="{name}_free"/>'
            f'<geom name="{name}_col" type="cylinder" size="{r * 0.8:.6f} {low:.6f}" '
            f'pos="{fmt((0.0, 0.0, low - h))}" group="3" mass="{self.TOMATO_MASS:.6f}" '
            f'rgba="1 0 0 0" {CONTACT}/>'
            f'<geom name="{name}_flesh" type="ellipsoid" size="{fmt((r, r, h))}" mass="0.0001" '
            f'rgba="{rgba("red")}" {CONTACT}/>'
            f'<geom name="{name}_stem" type="cylinder" size="0.005 0.004" '
            f'pos="{fmt((0.0, 0.0, h - 0.004))}" mass="0.0001" rgba="{_STEM_RGBA}" {NO_CONTACT}/>'
            "</body>"
        )

    def success(self, world: World, layout: Layout) -> bool:
        rubbish = world.body_position(layout.objects["rubbish"].body)
        bin_body = layout.objects["bin"].body
        local = world.body_rotation(bin_body).T @ (rubbish - world.body_position(bin_body))
        inner = float(layout.info["bin_inner_half"])  # type: ignore[arg-type]
        floor = float(layout.info["bin_floor"])  # type: ignore[arg-type]
        rim = float(layout.info["bin_rim"])  # type: ignore[arg-type]
        return bool(abs(local[0]) < inner and abs(local[1]) < inner and floor < local[2] < rim)
