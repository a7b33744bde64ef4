"""StackBlocks: stack N blocks of the named colour on the green target plane.

Layout (layout frame at the workspace centre, randomly yawed): a flat 0.075 x 0.075 light-green
target plane at the centre; 4 target cubes of the variation's colour and 4 distractor cubes of
one other colour (all 0.05, 0.125 kg) placed around it in RLBench's four boundaries: two
0.6 x 0.36 strips centred at y = +-0.225 and two 0.1 x 0.25 strips centred at x = +-0.175,
at least 0.1 apart, each with a random yaw.

Variations: 60 = 20 colours x {2, 3, 4} blocks to stack: variation ``v`` uses colour
``COLOR_NAMES[v // 3]`` and ``2 + v % 3`` blocks.

Reachability (``hammr.sim.tasks.reach``): a layout is resampled from the same generator until
the arm reaches the column above the plane from the lowest block's centre up to
``reach.WORK_COLUMN`` above the N-th block's, and at least N of the four target blocks' centres
with the column ``reach.WORK_COLUMN`` above each (grasp, approach, lift); the other target
blocks and the distractors may lie anywhere.

Randomised world: one cube edge in 4-6 cm for all eight cubes, the plane's side about +-20 %,
shades of the named colours.

Success: at least N target blocks have their centres in the column above the plane (within
its half width, in the plane's frame) AND the gripper holds nothing.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from hammr.backend import ObjectDescription
from hammr.colors import COLOR_NAMES
from hammr.errors import WorkspaceError
from hammr.sim.parts import Body, Geom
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
from hammr.sim.tasks.placement import Boundary, Placement, place_objects, random_yaw, yaw_quat
from hammr.sim.tasks.reach import WORK_COLUMN, column, robot_obstacle, sample_reachable

__all__ = ["StackBlocks"]

_COUNTS: tuple[int, ...] = (2, 3, 4)


class StackBlocks(Task):
    """Stack N blocks of the variation's colour on the target plane, then let go."""

    name: ClassVar[str] = "stack_blocks"
    aliases: ClassVar[tuple[str, ...]] = ("StackBlocks",)
    num_variations: ClassVar[int] = len(COLOR_NAMES) * len(_COUNTS)

    BOUNDARIES: ClassVar[tuple[Boundary, ...]] = (
        Boundary((0.0, 0.225), (0.6, 0.36)),
        Boundary((0.0, -0.225), (0.6, 0.36)),
        Boundary((0.175, 0.0), (0.1, 0.25)),
        Boundary((-0.175, 0.0), (0.1, 0.25)),
    )
    MIN_DISTANCE: ClassVar[float] = 0.1
    PLANE_SIZE: ClassVar[float] = 0.075
    PLANE_THICKNESS: ClassVar[float] = 0.001
    PLANE_RGB: ClassVar[tuple[float, float, float]] = (0.5, 1.0, 0.5)
    COLUMN_HEIGHT: ClassVar[float] = 0.5
    """Height of the success column above the table, metres."""
    NUM_TARGETS: ClassVar[int] = 4
    NUM_DISTRACTORS: ClassVar[int] = 4

    def _split(self, variation: int) -> tuple[str, int]:
        v = check_variation(self.name, variation, self.num_variations)
        return COLOR_NAMES[v // len(_COUNTS)], _COUNTS[v % len(_COUNTS)]

    def parameters(self, variation: int) -> dict[str, object]:
        color, count = self._split(variation)
        return {"color": color, "num_blocks": count}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        color, n = self._split(variation)
        return (
            f"stack {n} {color} blocks",
            f"place {n} of the {color} cubes on top of each other",
            f"pick up and set down {n} {color} blocks on top of each other",
            f"build a tower out of {n} {color} cubes",
            f"arrange {n} {color} blocks in a vertical stack on the green target",
            f"set {n} {color} cubes on top of each other",
        )

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        color, _ = self._split(variation)
        cube = (CUBE_SIZE,) * 3
        plane = (self.PLANE_SIZE, self.PLANE_SIZE, self.PLANE_THICKNESS)
        return (
            ObjectDescription(f"{color} cube", "cube", color, cube, count=self.NUM_TARGETS),
            ObjectDescription("cube", "cube", None, cube, count=self.NUM_DISTRACTORS),
            ObjectDescription("green target", "plate", None, plane),
        )

    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        color, count = self._split(variation)
        look = randomizer or NOMINAL
        return sample_reachable(self.name, lambda: self._draw(rng, color, count, look))

    def _draw(self, rng: np.random.Generator, color: str, count: int, look: Randomizer) -> Layout:
        """One candidate layout; its work points are the targets' and the stack's columns."""
        (distractor_color,) = other_colors(rng, color, 1)
        frame = layout_frame(random_yaw(rng))
        edge = look.cube_size(CUBE_SIZE)
        plane_size = self.PLANE_SIZE * look.scale()
        plane = Placement(0.0, 0.0, 0.0, (plane_size, plane_size))
        total = self.NUM_TARGETS + self.NUM_DISTRACTORS
        spots = place_objects(
            rng,
            [(edge, edge)] * total,
            self.BOUNDARIES,
            min_distance=self.MIN_DISTANCE,
            obstacles=[plane, robot_obstacle(frame)],
        )
        half = plane_size / 2.0
        plane_pos = frame.to_world(0.0, 0.0, self.PLANE_THICKNESS / 2.0)
        plane_rgba = look.rgba(self.PLANE_RGB)
        plane_geom = Geom(
            "stack_plane_geom",
            "box",
            (half, half, self.PLANE_THICKNESS / 2.0),
            plane_rgba,
            collide=False,
        )
        bodies = [Body("stack_plane", plane_pos, yaw_quat(frame.yaw), geoms=(plane_geom,))]
        objects: dict[str, SceneObject] = {
            "plane": SceneObject(
                "stack_plane",
                "plate",
                None,
                (plane_size, plane_size, self.PLANE_THICKNESS),
                rgb=plane_rgba[:3],
            )
        }
        stack_base = frame.to_world(0.0, 0.0, edge / 2.0)
        points = column(stack_base, edge * (count - 1) + WORK_COLUMN)
        options: list[tuple[tuple[float, float, float], ...]] = []
        for i, spot in enumerate(spots):
            is_target = i < self.NUM_TARGETS
            role = f"target{i}" if is_target else f"distractor{i - self.NUM_TARGETS}"
            body = f"stack_block{i}"
            c = color if is_target else distractor_color
            pos = frame.to_world(spot.x, spot.y, edge / 2.0)
            rgba = look.rgba(c)
            bodies.append(cube_body(body, pos, frame.world_yaw(spot.yaw), rgba, edge))
            objects[role] = SceneObject(body, "cube", c, (edge,) * 3, rgb=rgba[:3])
            if is_target:
                options.append(tuple(column(pos)))
        info = {
            "layout_origin": frame.origin,
            "layout_yaw": frame.yaw,
            "num_blocks": count,
            "plane_half": half,
            "column_height": self.COLUMN_HEIGHT,
            "targets": tuple(f"target{i}" for i in range(self.NUM_TARGETS)),
            "work_points": tuple(points),
            "work_options": (count, tuple(options)),
        }
        return Layout(bodies=tuple(bodies), objects=objects, info=info)

    def stacked(self, world: World, layout: Layout) -> int:
        """How many target blocks have their centres in the column above the plane."""
        plane = layout.objects["plane"].body
        rotation = world.body_rotation(plane)
        origin = world.body_position(plane)
        half = float(layout.info["plane_half"])  # type: ignore[arg-type]
        count = 0
        for role in layout.info["targets"]:  # type: ignore[attr-defined]
            local = rotation.T @ (world.body_position(layout.objects[role].body) - origin)
            height = float(local[2])
            if (
                abs(local[0]) <= half
                and abs(local[1]) <= half
                and 0.0 < height < self.COLUMN_HEIGHT
            ):
                count += 1
        return count

    def success(self, world: World, layout: Layout) -> bool:
        needed = int(layout.info["num_blocks"])  # type: ignore[call-overload]
        return self.stacked(world, layout) >= needed and not world.holding_anything()

    def solve(self, run: ScriptedRun) -> None:
        """Stack the needed number of target blocks on the plane, nearest the plane first.

        Each block goes on the *measured* top of the stack (the last placed block's pose as it
        settled) with its measured offset in the hand, released from a drop height that grows
        with every placed block; a block out of reach or fallen off is passed over.
        """
        truth = run.truth()
        needed = int(truth.info["num_blocks"])  # type: ignore[call-overload]
        plane = truth.objects["plane"]
        # Nearest the plane first: the shortest carries.
        targets = sorted(
            truth.info["targets"],  # type: ignore[call-overload]
            key=lambda r: float(np.linalg.norm(truth.objects[r].position[:2] - plane.position[:2])),
        )
        base_xy = plane.position[:2].copy()
        base_yaw = plane.yaw
        top = 0.0  # height of the stack's top face above the table
        placed = 0
        for role in targets:
            if placed == needed:
                break
            block = run.truth().objects[role]
            clear_z = top + TIP_OFFSET + STACK_CLEARANCE if placed else 0.0
            try:
                picked = pick(run, role, cube_yaws(block.yaw), 0.0, clear_z=clear_z)
            except WorkspaceError as exc:  # out of reach: try another target block
                run.notes.append(f"{role}: {exc}")
                picked = False
            if not picked:
                run.grip("open")
                continue
            settled = put_held_on(run, role, base_xy, base_yaw, top, 0.004 + 0.003 * placed)
            half_plane = float(run.truth().info["plane_half"])  # type: ignore[arg-type]
            if float(np.linalg.norm(settled.position[:2] - plane.position[:2])) > half_plane:
                run.notes.append(f"{role} fell off the stack")
                continue
            placed += 1
            top = float(settled.position[2] + 0.5 * settled.size[2])
            base_xy = settled.position[:2].copy()
            base_yaw = settled.yaw
        run.wait(0.3)


register(StackBlocks())
