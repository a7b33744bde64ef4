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

Randomised world: the bin's size varies by about +-20 % (walls keep their thickness), the
rubbish's and the tomatoes' by about +-10 % (the rubbish's core must still fit the open hand),
colours are shades of the nominal ones.

Success: the rubbish's centre lies inside the bin (within its inner walls, between its floor
and its rim).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.angles import wrap_angle
from hammr.backend import ObjectDescription
from hammr.sim.parts import Body, Geom, Joint
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.scripted import SLOW_SPEED, ScriptedRun, pick
from hammr.sim.tasks import register
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import check_variation, layout_frame, vec3
from hammr.sim.tasks.placement import LayoutFrame, random_yaw, yaw_quat
from hammr.sim.tasks.reach import column, sample_reachable

__all__ = ["PutRubbishInBin"]

_BIN_RGB = (0.20, 0.22, 0.26)
_STEM_RGB = (0.15, 0.45, 0.10)
Size = tuple[float, float, float]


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

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        check_variation(self.name, variation, self.num_variations)
        return (
            ObjectDescription("rubbish", "item", "silver", self.RUBBISH_SIZE),
            ObjectDescription("bin", "container", None, self.BIN_SIZE),
            ObjectDescription("tomato", "item", "red", self.TOMATO_SIZE, count=2),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        check_variation(self.name, variation, self.num_variations)
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, look))

    def _draw(self, rng: np.random.Generator, look: Randomizer) -> Layout:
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

        spread = look.ranges.item_spread
        bin_size = _scaled(self.BIN_SIZE, look.scale())
        rubbish_k = look.scale(spread)
        rubbish_size = _scaled(self.RUBBISH_SIZE, rubbish_k)
        tomato_sizes = [_scaled(self.TOMATO_SIZE, look.scale(spread)) for _ in range(2)]
        bin_rgba = look.rgba(_BIN_RGB)
        silver = look.rgba("silver")
        stem = look.rgba(_STEM_RGB)
        tomato_rgba = [look.rgba("red") for _ in range(2)]

        bin_pos = frame.to_world(*self.BIN_SPOT, bin_size[2] / 2.0)
        bodies = [self._bin(bin_pos, frame.world_yaw(0.0), bin_size, bin_rgba)]
        rubbish_pos = frame.to_world(*spots[0], rubbish_size[2] / 2.0)
        bodies.append(self._rubbish(rubbish_pos, yaws[0], rubbish_k, silver))
        for i in (1, 2):
            size = tomato_sizes[i - 1]
            pos = frame.to_world(*spots[i], size[2] / 2.0)
            bodies.append(
                self._tomato(f"tomato{i - 1}", pos, yaws[i], size, tomato_rgba[i - 1], stem)
            )
        objects = {
            "rubbish": SceneObject("rubbish", "rubbish", "silver", rubbish_size, rgb=silver[:3]),
            "bin": SceneObject("bin", "bin", None, bin_size, rgb=bin_rgba[:3]),
            "tomato0": SceneObject(
                "tomato0", "tomato", "red", tomato_sizes[0], rgb=tomato_rgba[0][:3]
            ),
            "tomato1": SceneObject(
                "tomato1", "tomato", "red", tomato_sizes[1], rgb=tomato_rgba[1][:3]
            ),
        }
        inner = bin_size[0] / 2.0 - self.BIN_WALL
        lift = self.CARRY_HEIGHT - rubbish_size[2] / 2.0
        points = [
            p
            for spot in self.ITEM_SPOTS
            for p in column(frame.to_world(*spot, rubbish_size[2] / 2.0), lift)
        ]
        points.append(frame.to_world(*self.BIN_SPOT, self.CARRY_HEIGHT))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "swap": swap,
            "bin_inner_half": inner,
            "bin_floor": -bin_size[2] / 2.0 + self.BIN_WALL,
            "bin_rim": bin_size[2] / 2.0,
            "rubbish_grasp_axis": "y",
            "carry_height": self.CARRY_HEIGHT,
            "work_points": tuple(points),
        }
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def _bin(
        self,
        pos: tuple[float, float, float],
        yaw: float,
        size: Size,
        rgba: tuple[float, float, float, float],
    ) -> Body:
        sx, sy, sz = (v / 2.0 for v in size)
        w = self.BIN_WALL / 2.0
        walls = [
            ("floor", (0.0, 0.0, -sz + w), (sx, sy, w)),
            ("wall_px", (sx - w, 0.0, 0.0), (w, sy, sz)),
            ("wall_nx", (-sx + w, 0.0, 0.0), (w, sy, sz)),
            ("wall_py", (0.0, sy - w, 0.0), (sx, w, sz)),
            ("wall_ny", (0.0, -sy + w, 0.0), (sx, w, sz)),
        ]
        geoms = tuple(Geom(f"bin_{n}", "box", s, rgba, pos=p) for n, p, s in walls)
        return Body("bin", vec3(pos), yaw_quat(yaw), geoms=geoms)

    def _rubbish(
        self,
        pos: tuple[float, float, float],
        yaw: float,
        k: float,
        rgba: tuple[float, float, float, float],
    ) -> Body:
        hz = self.RUBBISH_SIZE[2] / 2.0
        # Core (grasped across its local y), lobes reaching the bounding box's x and y ends,
        # and two small tilted crumples on top for the look; all scaled by k.
        parts: list[tuple[str, str, Size, tuple[float, float, float, float], Size, float, bool]]
        parts = [
            ("core", "box", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.028, 0.026, hz), 0.02, True),
            (
                "lobe0",
                "ellipsoid",
                (0.03, 0.016, -0.003),
                (1.0, 0.0, 0.0, 0.0),
                (0.017, 0.0275, 0.0135),
                0.004,
                True,
            ),
            (
                "lobe1",
                "ellipsoid",
                (-0.03, -0.016, -0.003),
                (1.0, 0.0, 0.0, 0.0),
                (0.017, 0.0275, 0.0135),
                0.004,
                True,
            ),
            (
                "crumple0",
                "ellipsoid",
                (0.008, 0.006, 0.0095),
                _unit((0.97, 0.1, 0.12, 0.2)),
                (0.016, 0.012, 0.006),
                0.001,
                False,
            ),
            (
                "crumple1",
                "ellipsoid",
                (-0.01, -0.008, 0.0095),
                _unit((0.96, -0.12, 0.1, -0.24)),
                (0.014, 0.011, 0.006),
                0.001,
                False,
            ),
        ]
        geoms = tuple(
            Geom(
                f"rubbish_{n}",
                kind,  # type: ignore[arg-type]
                _scaled(size, k),
                rgba,
                pos=_scaled(p, k),
                quat=q,
                mass=mass,
                collide=collide,
            )
            for n, kind, p, q, size, mass, collide in parts
        )
        return Body(
            "rubbish", vec3(pos), yaw_quat(yaw), joints=(Joint("rubbish_free"),), geoms=geoms
        )

    def _tomato(
        self,
        name: str,
        pos: tuple[float, float, float],
        yaw: float,
        size: Size,
        rgba: tuple[float, float, float, float],
        stem: tuple[float, float, float, float],
    ) -> Body:
        r = size[0] / 2.0
        h = size[2] / 2.0
        # The visible ellipsoid collides, so what cameras see is what the hand can touch; a
        # flat-bottomed cylinder (group 3, not rendered) inside its lower part keeps it upright.
        low = 0.5 * h  # half-height of the cylinder, which spans the lower half of the tomato
        geoms = (
            Geom(
                f"{name}_col",
                "cylinder",
                (r * 0.8, low, 0.0),
                (1.0, 0.0, 0.0, 0.0),
                pos=(0.0, 0.0, low - h),
                mass=self.TOMATO_MASS,
                group=3,
            ),
            Geom(f"{name}_flesh", "ellipsoid", (r, r, h), rgba, mass=0.0001),
            Geom(
                f"{name}_stem",
                "cylinder",
                (0.005, 0.004, 0.0),
                stem,
                pos=(0.0, 0.0, h - 0.004),
                mass=0.0001,
                collide=False,
            ),
        )
        return Body(name, vec3(pos), yaw_quat(yaw), joints=(Joint(f"{name}_free"),), geoms=geoms)

    def success(self, world: World, layout: Layout) -> bool:
        rubbish = world.body_position(layout.objects["rubbish"].body)
        bin_body = layout.objects["bin"].body
        local = world.body_rotation(bin_body).T @ (rubbish - world.body_position(bin_body))
        inner = float(layout.info["bin_inner_half"])  # type: ignore[arg-type]
        floor = float(layout.info["bin_floor"])  # type: ignore[arg-type]
        rim = float(layout.info["bin_rim"])  # type: ignore[arg-type]
        return bool(abs(local[0]) < inner and abs(local[1]) < inner and floor < local[2] < rim)

    def solve(self, run: ScriptedRun) -> None:
        """Pick the rubbish across its narrow core, carry it over the bin high enough, drop it."""
        truth = run.truth()
        rubbish = truth.objects["rubbish"]
        carry = float(truth.info["carry_height"])  # type: ignore[arg-type]
        yaws = [wrap_angle(rubbish.yaw + math.pi / 2.0)]  # close across the paper's narrow core
        if not pick(run, "rubbish", yaws, 0.0):
            return
        bin_pos = run.truth().objects["bin"].position
        tool = run.tool()
        run.move(np.array([tool[0], tool[1], carry]), speed=SLOW_SPEED)
        run.travel(np.array([bin_pos[0], bin_pos[1], carry]), speed=SLOW_SPEED)
        run.grip("open")
        run.wait(0.6)


def _scaled(values: tuple[float, float, float], k: float) -> Size:
    return (values[0] * k, values[1] * k, values[2] * k)


def _unit(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    n = float(np.linalg.norm(q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


register(PutRubbishInBin())
