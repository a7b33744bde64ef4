"""Who may import what (docs/architecture.md): checked on the source, module by module."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hammr"
MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


def imported(path: Path) -> set[str]:
    """Every module name an import statement in ``path`` names (at any depth, lazy included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def rel(path: Path) -> str:
    return path.relative_to(PACKAGE.parent).as_posix()


def uses(names: set[str], root: str) -> bool:
    return any(n == root or n.startswith(root + ".") for n in names)


@pytest.mark.parametrize("path", MODULES, ids=rel)
def test_rooms(path: Path) -> None:
    name, names = rel(path), imported(path)
    in_sim = name.startswith("hammr/sim/")
    if not in_sim:
        assert not uses(names, "mujoco") and not uses(names, "mink"), "only hammr.sim runs MuJoCo"
    if name != "hammr/llm/transport.py":
        assert not uses(names, "litellm"), "only hammr/llm/transport.py imports litellm"
    if name not in ("hammr/perception/grounding_dino.py", "hammr/benchmarks/perception.py"):
        assert not uses(names, "torch") and not uses(names, "transformers"), (
            "only the GroundingDINO detector imports torch or transformers"
        )
    if name.startswith(("hammr/agents/", "hammr/perception/")):
        assert not uses(names, "hammr.sim"), "agents and perception speak only the protocol"
    planning = (
        "plan",
        "category",
        "language",
        "tasks",
        "templates",
        "planner",
        "approval",
        "audit",
        "llm",
    )
    if name.removesuffix(".py").split("/")[1] in planning:
        for room in ("hammr.backend", "hammr.sim", "hammr.agents", "hammr.pipeline"):
            assert not uses(names, room), "the planning side sees no robot"


def test_every_public_name_resolves() -> None:
    import hammr

    missing = [name for name in hammr.__all__ if getattr(hammr, name, None) is None]
    assert not missing


def test_planning_loads_neither_the_simulator_nor_litellm() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from hammr import Planner, run; Planner().plan('stack 2 red blocks'); "
        "print(sorted(m for m in ('mujoco', 'mink', 'litellm', 'torch') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
