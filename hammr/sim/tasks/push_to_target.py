"""PushToTarget: push the block of one colour along the table onto the flat target of another
(RLBench's slide_block_to_color_target).

Layout (layout frame at the workspace centre, randomly yawed): four flat target squares of
side 0.06 (about the block's size), 1 mm thick and not collidable, in four distinct colours,
the named target and three distractors, placed as RLBench spawns its targets: anywhere in the
0.43 x 0.565 workspace boundary around the centre, at least 0.12 apart and clear of the robot's
pedestal. The block (a 0.05 cube, 0.125 kg, random yaw) stands 0.10-0.25 from the named
target's centre in a random direction, inside the same boundary, off every target square and
at least 0.10 from each distractor's centre.

Variations: 42 = 7 target colours x the 6 other colours of the block: variation ``v`` has the
target ``COLOURS[v // 6]`` and the block the ``v % 6``-th of the others. The distractor
targets take three of the remaining colours.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the arm reaches, with the tool pointing straight down (``hammr.sim.workspace.DEFAULT_WORKSPACE``)
and within the tilted reach, the column above where the tool comes down behind the block and
the points of the push along the line to the target.

Randomised world: one cube edge in 4-6 cm, the targets' side about +-20 %, shades of the named
colours.

Success (RLBench's): the block's centre lies inside the named target square (within its half
side, in the square's frame) and the block rests on the table (its centre within 1 cm of its
resting height, not held).

The scripted oracle (:meth:`PushToTarget.solve`) reads the ground truth and pushes as the
plan does: down behind the block on the side away from the target with the fingers closed,
along the line, then up.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.sim.parts import Body, Geom
from hammr.sim.randomize import NOMINAL, Randomizer
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.scripted import SLOW_SPEED, ScriptedRun
from hammr.sim.tasks import register
from hammr.sim.tasks.base import Layout, SceneObject, Task, World
from hammr.sim.tasks.common import CUBE_SIZE, check_variation, cube_body, layout_frame
from hammr.sim.tasks.placement import Boundary, Placement, place_objects, random_yaw, yaw_quat
from hammr.sim.tasks.reach import column, robot_obstacle, sample_reachable, to_base
from hammr.sim.workspace import DEFAULT_WORKSPACE

__all__ = ["COLOURS", "PushToTarget"]

COLOURS: tuple[str, ...] = ("red", "green", "blue", "yellow", "cyan", "magenta", "orange")
"""The colours of the targets and the block: well apart in hue, so a flat square on the table
and a cube are named apart under the randomised lights."""

_SQUARE = "target square"


class PushToTarget(Task):
    """Push the block of the variation's colour onto the target square of its colour."""

    name: ClassVar[str] = "push_to_target"
    aliases: ClassVar[tuple[str, ...]] = ("SlideBlockToColorTarget",)
    num_variations: ClassVar[int] = len(COLOURS) * (len(COLOURS) - 1)
    in_view: ClassVar[tuple[str, ...]] = ("block", "target")

    BOUNDARY: ClassVar[Boundary] = Boundary((0.0, 0.0), (0.43, 0.565))
    TARGET_SIZE: ClassVar[float] = 0.06
    TARGET_THICKNESS: ClassVar[float] = 0.001
    NUM_DISTRACTORS: ClassVar[int] = 3
    TARGET_SPACING: ClassVar[float] = 0.12
    """Least distance between two targets' centres, metres."""
    DISTANCE: ClassVar[tuple[float, float]] = (0.10, 0.25)
    """Range of the block's distance from the named target's centre, metres."""
    CLEAR_OF_DISTRACTORS: ClassVar[float] = 0.10
    """Least distance of the block's centre from a distractor target's centre, metres."""
    BEHIND: ClassVar[float] = 0.07
    """Distance behind the block's centre where the tool comes down (its half side, the closed
    fingers and a standoff), metres: the start of the work points."""
    RESTING: ClassVar[float] = 0.01
    """How far the block's centre may be from its resting height and still be on the table, m."""

    def _split(self, variation: int) -> tuple[str, str]:
        """``(target colour, block colour)`` of ``variation``."""
        v = check_variation(self.name, variation, self.num_variations)
        target = COLOURS[v // (len(COLOURS) - 1)]
        others = [c for c in COLOURS if c != target]
        return target, others[v % (len(COLOURS) - 1)]

    def parameters(self, variation: int) -> dict[str, object]:
        target, block = self._split(variation)
        return {"color": block, "destination": f"{target} {_SQUARE}"}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        target, block = self._split(variation)
        return (
            f"push the {block} block to the {target} target",
            f"slide the {block} cube onto the {target} target",
            f"shove the {block} block over to the {target} target",
            f"push the {block} block onto the {target} target square",
            f"slide the {block} block to the {target} target",
        )

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        target, block = self._split(variation)
        square = (self.TARGET_SIZE, self.TARGET_SIZE, self.TARGET_THICKNESS)
        return (
            ObjectDescription(f"{block} cube", "cube", block, (CUBE_SIZE,) * 3),
            ObjectDescription(f"{target} {_SQUARE}", "plate", target, square),
            ObjectDescription(_SQUARE, "plate", None, square, count=self.NUM_DISTRACTORS),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        target, block = self._split(variation)
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, target, block, look))

    def _draw(self, rng: np.random.Generator, target: str, block: str, look: Randomizer) -> Layout:
        """One candidate layout; its work points are the push's (see the module docstring).
        A candidate the tool cannot work pointing straight down lists a point out of reach."""
        spare = [c for c in COLOURS if c not in (target, block)]
        picks = rng.choice(len(spare), size=self.NUM_DISTRACTORS, replace=False)
        colours = [target, *(spare[int(i)] for i in picks)]
        frame = layout_frame(random_yaw(rng))
        edge = look.cube_size(CUBE_SIZE)
        side = self.TARGET_SIZE * look.scale()
        spots = place_objects(
            rng,
            [(side, side)] * len(colours),
            [self.BOUNDARY],
            min_distance=self.TARGET_SPACING,
            obstacles=[robot_obstacle(frame)],
        )
        block_xy = self._block_spot(rng, spots, side, edge)
        bodies: list[Body] = []
        objects: dict[str, SceneObject] = {}
        half_t = self.TARGET_THICKNESS / 2.0
        for i, (spot, colour) in enumerate(zip(spots, colours, strict=True)):
            role = "target" if i == 0 else f"distractor{i - 1}"
            body = f"push_target{i}"
            rgba = look.rgba(colour)
            geom = Geom(f"{body}_geom", "box", (side / 2, side / 2, half_t), rgba, collide=False)
            pos = frame.to_world(spot.x, spot.y, half_t)
            bodies.append(Body(body, pos, yaw_quat(frame.world_yaw(spot.yaw)), geoms=(geom,)))
            objects[role] = SceneObject(
                body, "plate", colour, (side, side, self.TARGET_THICKNESS), rgb=rgba[:3]
            )
        rgba = look.rgba(block)
        block_pos = frame.to_world(block_xy[0], block_xy[1], edge / 2.0)
        bodies.append(cube_body("push_block", block_pos, random_yaw(rng), rgba, edge))
        objects["block"] = SceneObject("push_block", "cube", block, (edge,) * 3, rgb=rgba[:3])
        target_pos = frame.to_world(spots[0].x, spots[0].y, edge / 2.0)
        points = _push_points(block_pos, target_pos, self.BEHIND)
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "target_half": side / 2.0,
            "resting_height": edge / 2.0,
            "work_points": tuple(points),
        }
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def _block_spot(
        self,
        rng: np.random.Generator,
        spots: list[Placement],
        side: float,
        edge: float,
    ) -> tuple[float, float]:
        """The block's centre in the layout frame: 0.10-0.25 m from the named target, inside
        the boundary, off every square and clear of the distractors (drawn from ``rng``; the
        last draw is kept when none fits, and the reachability rule rejects the layout)."""
        cx, cy = self.BOUNDARY.centre
        hx, hy = self.BOUNDARY.size[0] / 2 - edge, self.BOUNDARY.size[1] / 2 - edge
        x = y = 0.0
        for _ in range(200):
            distance = float(rng.uniform(*self.DISTANCE))
            angle = float(rng.uniform(-math.pi, math.pi))
            x = spots[0].x + distance * math.cos(angle)
            y = spots[0].y + distance * math.sin(angle)
            if abs(x - cx) > hx or abs(y - cy) > hy:
                continue
            near = [math.hypot(x - s.x, y - s.y) for s in spots[1:]]
            if all(d >= self.CLEAR_OF_DISTRACTORS for d in near) and all(
                d >= side / 2 + edge for d in near
            ):
                return x, y
        return x, y

    def solve(self, run: ScriptedRun) -> None:
        """Close the hand, come down behind the block on the side away from the target with
        the fingers across the line, push it along the line in 2.5 cm moves until its centre
        is 5 mm past the target's, draw back 1.5 cm and rise (ground truth, base frame)."""
        truth = run.truth()
        block, square = truth.objects["block"], truth.objects["target"]
        b, t = np.asarray(block.position, float), np.asarray(square.position, float)
        u = (t - b)[:2] / float(np.linalg.norm((t - b)[:2]))
        heading = math.atan2(float(u[1]), float(u[0]))
        yaw = math.remainder(heading + math.pi / 2.0, 2.0 * math.pi)  # fingers side by side
        turned = block.yaw - heading
        corner = 0.5 * float(block.size[0]) * (abs(math.cos(turned)) + abs(math.sin(turned)))
        fingers = run.backend.gripper.finger_width / 2.0
        z = float(square.position[2]) + float(square.size[2]) / 2.0 + 0.02 + TIP_OFFSET
        start = b[:2] - (corner + fingers + 0.03) * u
        end = t[:2] + (0.005 - 0.5 * float(block.size[0]) - fingers) * u
        run.grip("close")
        run.move(np.array([*start, float(b[2]) + float(block.size[2]) / 2 + 0.10]), yaw=yaw)
        run.move(np.array([*start, z]), yaw=yaw, speed=SLOW_SPEED)
        pieces = max(1, math.ceil(float(np.linalg.norm(end - start)) / 0.025))
        for i in range(1, pieces + 1):  # short moves: a long contact move stalls as blocked
            run.move(np.array([*(start + (end - start) * i / pieces), z]), yaw=yaw, speed=0.05)
        back = end - 0.015 * u  # clear of the block before rising
        run.move(np.array([*back, z]), yaw=yaw, speed=0.05)
        run.move(np.array([*back, z + 0.10]), yaw=yaw, speed=SLOW_SPEED)

    def success(self, world: World, layout: Layout) -> bool:
        square = layout.objects["target"].body
        block = layout.objects["block"].body
        local = world.body_rotation(square).T @ (
            world.body_position(block) - world.body_position(square)
        )
        half = float(layout.info["target_half"])  # type: ignore[arg-type]
        rest = float(layout.info["resting_height"])  # type: ignore[arg-type]
        on_table = abs(float(local[2]) + self.TARGET_THICKNESS / 2 - rest) <= self.RESTING
        inside = abs(float(local[0])) <= half and abs(float(local[1])) <= half
        return inside and on_table and not world.is_held(block)


def _push_points(
    block: tuple[float, float, float] | np.ndarray,
    target: tuple[float, float, float] | np.ndarray,
    behind: float,
) -> list[tuple[float, float, float]]:
    """World points the tool works at: the column above the point ``behind`` m behind the
    block (away from the target), then every 2.5 cm of the line to the target, at the block's
    centre height. A point the tool cannot reach pointing straight down is replaced by one far
    out of every reach, so the layout is drawn again."""
    b, t = np.asarray(block, dtype=float), np.asarray(target, dtype=float)
    u = (t - b) / max(float(np.linalg.norm((t - b)[:2])), 1e-9)
    u[2] = 0.0
    start = b - behind * u
    steps = max(1, int(np.ceil(float(np.linalg.norm((t - start)[:2])) / 0.025)))
    line = [tuple(start + (t - start) * i / steps) for i in range(steps + 1)]
    points = [*column(start), *(tuple(float(v) for v in p) for p in line)]
    out = []
    for p in points:
        if DEFAULT_WORKSPACE.contains(to_base(p)):
            out.append((float(p[0]), float(p[1]), float(p[2])))
        else:
            out.append((1e3, 1e3, 1e3))
    return out


register(PushToTarget())
