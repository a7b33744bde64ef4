"""A task of a user's own, as source text: the planning module of ``hover_over``, and its
installation as a package outside hammr (a dist-info folder declaring entry points).

Tests that register a task from outside the package (tests/agents/test_task_plugin.py,
tests/evaluation/test_task_plugin_evaluated.py) write these files into a temporary folder; the
module uses only the public extension API (``hammr.tasks``) and the parser's machinery
(``hammr.language.rules``).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

__all__ = ["HOVER_PLANNING", "install_dist_info", "write_hover_task"]

HOVER_PLANNING = '''
"""hover_over: hold the tool above a coloured block (the planning side of a user's own task)."""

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


def write_hover_task(folder: Path, module: str) -> None:
    """Write the planning module of ``hover_over`` as ``folder/<module>.py``."""
    (folder / f"{module}.py").write_text(textwrap.dedent(HOVER_PLANNING))


def install_dist_info(folder: Path, dist: str, entry_points: str) -> None:
    """Declare the distribution ``dist`` (version 0.1) in ``folder``, as an installed package
    is, with ``entry_points`` as its ``entry_points.txt``."""
    info = folder / f"{dist.replace('-', '_')}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(entry_points)
