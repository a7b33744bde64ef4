"""A task from outside hammr: registered from a module of its own, it plans, is approved and runs.

The module below is written to a temporary folder that is no part of the package, as a user's
own package would be; it uses only the public extension API (``hammr.tasks``) and the parser's
machinery (``hammr.language.rules``). Registered once, it plans through the rule-based parser,
its plan passes the approval gate's derivation (which rebuilds it from the registry), and the
Motion agent executes it on a scripted backend. A second test installs it as an entry point
(``hammr.tasks``) and finds it from a fresh interpreter with no import of its own.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fake_backend import FakeBackend
from plugin_package import install_dist_info, write_hover_task

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import always_approve, request_approval
from hammr.approval.derive import derive
from hammr.errors import InvalidInputError, PlanningError
from hammr.perception.ground import Object3D
from hammr.plan import Category, RiskLevel
from hammr.planner import Planner
from hammr.tasks import registry


def _fresh_python(folder: Path, code: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter that finds ``folder`` and hammr, and nothing else."""
    root = Path(__file__).resolve().parents[2]
    env = {"PYTHONPATH": f"{folder}:{root}", "PATH": "/usr/bin:/bin"}
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.fixture
def hover(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    write_hover_task(tmp_path, "hover_task")
    (tmp_path / "hover_register.py").write_text(
        "from hammr.tasks import register\nfrom hover_task import HoverOver\n"
        "register(HoverOver())\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    import hover_register  # noqa: F401  (registers the task, as a user's package would)

    try:
        yield
    finally:
        registry.unregister("hover_over")
        for name in ("hover_register", "hover_task"):
            sys.modules.pop(name, None)


def red_cube() -> Object3D:
    return Object3D(
        "red cube",
        np.array([0.5, -0.1, 0.025]),
        0.05,
        0.3,
        np.array([0.05, 0.05, 0.05]),
        0.9,
        "red",
        ("front",),
        "cube",
    )


def test_a_task_registered_from_outside_plans_is_approved_and_runs(hover: None) -> None:
    planner = Planner()
    plan = planner.plan("hover over the red block")
    assert (plan.task, plan.category, plan.risk) == ("hover_over", "hover", RiskLevel.LOW)
    assert plan.category == Category("hover") and plan.parameters["approach_height"].value == 0.12
    assert derive(plan).digest == plan.digest  # the gate rebuilds it from the registry
    edited = planner.edit(plan, "set hover height to 15 cm")
    assert edited.value("approach_height") == 0.15
    backend = FakeBackend()
    approved = request_approval(edited, always_approve)
    scene = SceneEstimate({"red cube": (red_cube(),)})
    result = MotionAgent(backend).execute(approved, scene)
    assert result.success
    moves = [c[1] for c in backend.calls if c[0] == "move"]
    assert moves[-1][0] == pytest.approx((0.5, -0.1, 0.025 + 0.15))
    with pytest.raises(PlanningError, match="hover over a coloured block"):
        planner.plan("frobnicate the widget")  # a refusal lists what the registry supports


def test_the_built_in_tasks_plan_as_before_beside_it(hover: None) -> None:
    plan = Planner().plan("pick up the red block and lift it up to the target")
    assert plan.task == "pick_and_lift"


def test_a_task_of_a_taken_name_or_kind_is_refused(hover: None) -> None:
    from hover_task import HoverOver

    with pytest.raises(InvalidInputError, match="registered already"):
        registry.register(HoverOver())
    with pytest.raises(InvalidInputError, match="PlanningTask instance"):
        registry.register("hover_over")  # type: ignore[arg-type]


def test_an_unregistered_task_is_refused_in_a_plan(hover: None) -> None:
    plan = Planner().plan("hover over the red block")
    registry.unregister("hover_over")
    try:
        with pytest.raises(ValueError, match="hover"):
            type(plan).model_validate_json(plan.model_dump_json())
    finally:
        from hover_task import HoverOver

        registry.register(HoverOver())


def test_an_installed_entry_point_is_found_in_a_fresh_interpreter(tmp_path: Path) -> None:
    write_hover_task(tmp_path, "hover_task")
    install_dist_info(tmp_path, "hover-task", "[hammr.tasks]\nhover_over = hover_task:HoverOver\n")
    code = (
        "from hammr.planner import Planner; from hammr.tasks import registry; "
        "p = Planner().plan('hover over the blue block'); "
        "print(p.task, p.objects[0], [t.name for t in registry.all_tasks()][-1])"
    )
    out = _fresh_python(tmp_path, code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["hover_over", "blue", "cube", "hover_over"]


def test_the_walkthrough_in_docs_tasks_md_plans(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    docs = Path(__file__).resolve().parents[2] / "docs" / "tasks.md"
    blocks = docs.read_text().split("```python\n")[1:]
    module = next(b.split("```")[0] for b in blocks if "class HoverOver" in b)
    (tmp_path / "walkthrough_task.py").write_text(module)
    monkeypatch.syspath_prepend(str(tmp_path))
    import walkthrough_task  # noqa: F401  (registers itself, as the page says)

    try:
        plan = Planner().plan("hover over the red block")
        assert (plan.task, plan.objects, plan.risk) == ("hover_over", ("red cube",), RiskLevel.LOW)
        assert derive(plan).digest == plan.digest
    finally:
        registry.unregister("hover_over")
        sys.modules.pop("walkthrough_task", None)


def test_a_language_model_is_offered_the_registered_task(hover: None) -> None:
    from hammr.llm.prompts import _command_messages
    from hammr.llm.schemas import CommandReply

    schema = CommandReply.model_json_schema()["properties"]["category"]
    assert "hover" in next(b["enum"] for b in schema["anyOf"] if b.get("type") == "string")
    assert '"hover" (hover over a coloured block' in _command_messages("x")[0]["content"]
    reply = {"category": "hover", "color": "red", "count": 1, "objects": ["red cube"]}
    assert CommandReply.model_validate({**reply, "destination": None}).category == "hover"


def test_a_broken_entry_point_is_a_typed_error_at_every_question(tmp_path: Path) -> None:
    install_dist_info(tmp_path, "broken-task", "[hammr.tasks]\nbroken = no_such_module:Task\n")
    code = (
        "from hammr.errors import InvalidInputError\n"
        "from hammr.planner import Planner\n"
        "for _ in range(2):\n"
        "    try:\n"
        "        Planner().plan('reach the red target')\n"
        "    except InvalidInputError as exc:\n"
        "        print(str(exc).splitlines()[0][:60])\n"
    )
    out = _fresh_python(tmp_path, code)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) == 2 and all("task plug-in 'broken'" in line for line in lines)
