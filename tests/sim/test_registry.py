"""The simulator's task registry: open to other packages by register() and by entry point."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.sim.scripted import ScriptedRun
from hammr.sim.tasks import TASKS, Layout, Task, TaskRegistry, World, task_names

CUBE_TASK = '''
"""A task of one's own, outside hammr: lift a 5 cm cube 10 cm."""

from __future__ import annotations

import math

import numpy as np

from hammr.sim.scene import WORKSPACE_CENTRE
from hammr.sim.scripted import cube_yaws, pick
from hammr.sim.tasks import Layout, SceneObject, Task
from hammr.sim.tasks.common import cube_body


class LiftCube(Task):
    name = "lift_cube"
    aliases = ("LiftCube",)
    num_variations = 1

    def parameters(self, variation):
        return {"color": "red"}

    def descriptions(self, variation):
        return ("lift the red cube",)

    def sample(self, rng, variation, randomizer=None):
        x, y, z = (float(v) for v in WORKSPACE_CENTRE)
        at = (x + rng.uniform(-0.05, 0.05), y + rng.uniform(-0.1, 0.1), z + 0.025)
        cube = cube_body("cube", at, rng.uniform(-math.pi, math.pi), (1.0, 0.0, 0.0, 1.0), 0.05)
        target = SceneObject("cube", "cube", "red", (0.05, 0.05, 0.05))
        return Layout(bodies=(cube,), objects={"target": target})

    def success(self, world, layout):
        lifted = world.body_position("cube")[2] > world.table_height + 0.08
        return world.is_held("cube") and lifted

    def solve(self, run):
        if pick(run, "target", cube_yaws(run.truth().objects["target"].yaw), 0.0):
            tool = run.tool()
            run.move(np.array([tool[0], tool[1], tool[2] + 0.1]))
'''

RUN = """
import json
from hammr.sim import MujocoBackend
from hammr.sim.oracle import run_episode
from hammr.sim.tasks import get_task, task_names
names = task_names()
outcome = run_episode(MujocoBackend(render=False), "LiftCube", variation=0, seed=3)
print(json.dumps({"names": names, "task": outcome.task, "success": outcome.success,
                  "notes": outcome.notes, "same": get_task("lift_cube") is get_task("LiftCube")}))
"""


def _plugin(tmp_path: Path, entry: str, source: str = CUBE_TASK) -> dict[str, str]:
    """A package ``my_cell`` beside hammr, declaring ``entry`` in ``hammr.sim_tasks``."""
    (tmp_path / "my_cell.py").write_text(textwrap.dedent(source))
    dist = tmp_path / "my_cell-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-cell\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[hammr.sim_tasks]\n{entry}\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    return env


def _run(env: dict[str, str], code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )


def test_a_task_from_another_package_is_found_loaded_solved_and_scored(tmp_path: Path) -> None:
    env = _plugin(tmp_path, "lift_cube = my_cell:LiftCube")
    out = _run(env, RUN)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    built_in = len(task_names())
    assert result["names"][:built_in] == list(task_names())
    assert result["names"][built_in:] == ["lift_cube"]
    assert result["task"] == "lift_cube" and result["same"]
    assert result["success"], result["notes"]


@pytest.mark.parametrize(
    ("entry", "says"),
    [
        ("lift_cube = my_cell:Missing", "does not load: AttributeError"),
        ("lift_cube = my_cell:math", "not a hammr.sim.tasks.Task subclass"),
        ("cube = my_cell:LiftCube", "name the entry point after its task"),
    ],
)
def test_a_broken_entry_point_is_named_at_every_lookup(
    tmp_path: Path, entry: str, says: str
) -> None:
    env = _plugin(tmp_path, entry)
    code = (
        "from hammr.errors import InvalidInputError\n"
        "from hammr.sim.tasks import get_task\n"
        "for _ in range(2):\n"
        "    try:\n"
        "        get_task('reach_target')\n"
        "    except InvalidInputError as exc:\n"
        "        print(exc)\n"
    )
    out = _run(env, code)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 2 and all(says in line and "my-cell" in line for line in lines)


def test_a_lookup_while_another_thread_discovers_waits_for_the_plugins(tmp_path: Path) -> None:
    slow = CUBE_TASK + "\nimport time\n\ntime.sleep(1.0)  # a plugin that takes a while to import\n"
    env = _plugin(tmp_path, "lift_cube = my_cell:LiftCube", slow)
    code = (
        "import threading\n"
        "from hammr.sim.tasks import get_task\n"
        "found = []\n"
        "def look():\n"
        "    found.append(get_task('lift_cube').name)\n"
        "threads = [threading.Thread(target=look) for _ in range(3)]\n"
        "for t in threads: t.start()\n"
        "for t in threads: t.join()\n"
        "print(found)\n"
    )
    out = _run(env, code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "['lift_cube', 'lift_cube', 'lift_cube']", out.stderr


class _Dot(Task):
    name = "dot"
    aliases = ("Dot",)
    num_variations = 2

    def parameters(self, variation: int) -> dict[str, object]:
        return {}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        return ("touch the dot",)

    def sample(self, rng: np.random.Generator, variation: int, randomizer: object = None) -> Layout:
        return Layout()

    def success(self, world: World, layout: Layout) -> bool:
        return math.isfinite(float(world.tool_position()[0]))

    def solve(self, run: ScriptedRun) -> None:
        run.wait(0.1)


def test_register_adds_a_task_by_name_and_alias_in_order() -> None:
    registry = TaskRegistry(group=None)
    first = _Dot()
    assert registry.register(first) is first
    assert registry.lookup("dot") is first and registry.lookup("Dot") is first
    assert registry.register(_Dot) is _Dot  # the same class again changes nothing
    assert registry.lookup("dot") is first and registry.names() == ("dot",)
    assert dict(registry) == {"dot": first} and len(registry) == 1


def test_register_refuses_what_is_no_task_or_takes_a_name() -> None:
    registry = TaskRegistry(group=None)
    registry.register(_Dot())
    other = type("OtherDot", (_Dot,), {"aliases": ()})
    clash = type("Clash", (_Dot,), {"name": "clash", "aliases": ("Dot",)})
    spaced = type("Spaced", (_Dot,), {"name": "Push It", "aliases": ()})
    empty = type("Empty", (_Dot,), {"name": "empty", "aliases": (), "num_variations": 0})
    for bad, says in [
        (other(), "taken by _Dot"),
        (clash(), "the name 'Dot' is taken"),
        (spaced(), "snake_case"),
        (empty(), "num_variations of at least 1"),
        (object(), "Task subclass or instance"),
    ]:
        with pytest.raises(InvalidInputError, match=says):
            registry.register(bad)  # type: ignore[type-var]
    assert registry.names() == ("dot",)
    with pytest.raises(InvalidInputError, match="valid tasks are: dot \\(Dot\\)"):
        registry.lookup("fly")


def test_each_built_in_task_holds_its_own_oracle() -> None:
    assert task_names() == (
        "reach_target",
        "push_button",
        "pick_and_lift",
        "put_rubbish_in_bin",
        "stack_blocks",
        "place_on",
        "push_to_target",
    )
    for task in TASKS.values():
        assert type(task).solve.__module__ == type(task).__module__
