"""A task of one's own, from a package outside hammr, is evaluated on the simulator.

The package below declares its two modules, the planning task (``hammr.tasks``) and its
simulated twin of the same name (``hammr.sim_tasks``), as entry points, as a user's installed
package would; nothing in hammr is edited or imported by it beyond the public extension API.
A fresh interpreter runs ``python -m hammr.evaluation --tasks hover_over``: every episode is
planned, approved, sensed, perceived, executed and scored by the twin's success check, and the
twin's oracle solves the same episodes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

PLANNING = '''
"""hover_over: hold the tool above a coloured block (the planning side)."""

from hammr.language.rules import GRASPABLE, TaskSpec, _colour_of, _of_kind, _span
from hammr.plan import Category, Primitive, RiskLevel
from hammr.tasks import ParameterSpec, PlanningTask, raw_step
from hammr.tasks.shared import length


class HoverOver(PlanningTask):
    name = "hover_over"
    category = Category("hover")
    summary = "hover over a coloured block ('hover over the red block')"
    examples = ("hover over the red block",)
    parameters = (
        ParameterSpec(
            "approach_height", 0.12, 0.08, 0.20,
            "Height of the tool centre above the block's centre.", ("hover height",),
        ),
    )
    verbs = frozenset({"hover", "hold"})
    roles = frozenset({"to", "of", "particle"})
    object_kinds = GRASPABLE

    def claims(self, w):
        return any(m.kind in GRASPABLE for m in w.mentions) and "hover" in w.toks

    def read(self, w):
        block = _of_kind(w, set(GRASPABLE))[0]
        colour = _colour_of(w, block, "block")
        spec = TaskSpec(category=self.category, color=colour, objects=(f"{colour} cube",))
        return spec, _span(block)

    def steps(self, spec):
        return [raw_step(Primitive.APPROACH_ABOVE, spec.objects[0], ("approach_height",))]

    def reason(self, spec, step, parameters, holding):
        return (
            f"Hold the tool centre {length(parameters, 'approach_height')} above the "
            f"{spec.objects[0]}'s centre, clear of it."
        )

    def risk(self, spec):
        return RiskLevel.LOW, "No object is grasped or moved: the tool only hovers."

    def goal_problem(self, spec, state):
        obj = spec.objects[0]
        return None if state.pose == ("above", obj) else f"the plan must end above the {obj}"

    def describe(self, plan):
        return f"hover over the {plan.objects[0]}"

    def asks(self, parameters):
        return ((f"{parameters.get('color', '')} cube", "target"),)
'''

SIMULATED = '''
"""hover_over on hammr's simulator: a 5 cm block on the table, the tool held above it."""

import math

from hammr.backend import ObjectDescription
from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.tasks import Layout, SceneObject, Task
from hammr.sim.tasks.common import cube_body, shade

COLOURS = ("red", "blue")


class HoverOverSim(Task):
    name = "hover_over"
    num_variations = len(COLOURS)
    in_view = ("target",)

    def parameters(self, variation):
        return {"color": COLOURS[variation]}

    def descriptions(self, variation):
        return (f"hover over the {COLOURS[variation]} block",)

    def objects(self, variation):
        colour = COLOURS[variation]
        return (ObjectDescription(f"{colour} cube", "cube", colour, (0.05, 0.05, 0.05)),)

    def sample(self, rng, variation, randomizer=None):
        colour = COLOURS[variation]
        x, y, z = (float(v) for v in WORKSPACE_CENTRE)
        at = (x + rng.uniform(-0.08, 0.08), y + rng.uniform(-0.15, 0.15), z + 0.025)
        block = cube_body("block", at, rng.uniform(-math.pi, math.pi), shade(randomizer, colour))
        target = SceneObject("block", "cube", colour, (0.05, 0.05, 0.05))
        return Layout(bodies=(block,), objects={"target": target})

    def success(self, world, layout):
        tool, block = world.tool_position(), world.body_position("block")
        above = float(tool[2] - block[2])
        return math.hypot(*(tool[:2] - block[:2])) < 0.02 and 0.08 <= above <= 0.2

    def solve(self, run):
        block = run.truth().objects["target"].position
        run.travel(block + [0.0, 0.0, 0.12])
'''

EVALUATE = [sys.executable, "-m", "hammr.evaluation", "--tasks", "hover_over", "--episodes", "2"]

ORACLE = """
from hammr.sim.oracle import run_oracle
outcomes = run_oracle(["hover_over"], 2, 5)["hover_over"]
print([o.success for o in outcomes])
"""


def _package(folder: Path) -> dict[str, str]:
    """``my_cell``, installed beside hammr as a dist-info on the path, declaring both twins."""
    (folder / "my_cell_tasks.py").write_text(textwrap.dedent(PLANNING))
    (folder / "my_cell_sim.py").write_text(textwrap.dedent(SIMULATED))
    dist = folder / "my_cell-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-cell\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[hammr.tasks]\nhover_over = my_cell_tasks:HoverOver\n\n"
        "[hammr.sim_tasks]\nhover_over = my_cell_sim:HoverOverSim\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(folder), env.get("PYTHONPATH", "")])
    return env


def test_a_task_from_another_package_is_evaluated_and_solved(tmp_path: Path) -> None:
    env = _package(tmp_path)
    out_json = tmp_path / "hover.json"
    evaluated = subprocess.run(
        [*EVALUATE, "--seed", "5", "--json", str(out_json), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert evaluated.returncode == 0, evaluated.stderr
    episodes = json.loads(out_json.read_text())["episodes"]
    assert [e["task"] for e in episodes] == ["hover_over", "hover_over"]
    assert [e["command"] for e in episodes] == [
        "hover over the red block",
        "hover over the blue block",
    ]
    assert all(e["executed"] and e["solved"] for e in episodes), episodes
    assert all(e["risk"] == "LOW" for e in episodes)
    oracle = subprocess.run(
        [sys.executable, "-c", ORACLE], capture_output=True, text=True, env=env, timeout=300
    )
    assert oracle.returncode == 0, oracle.stderr
    assert oracle.stdout.strip() == "[True, True]"
