"""Fixtures of the console tests: one small simulated console shared by a module's tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from hammr.console import Console
from hammr.console.server import build_console

WIDTH, HEIGHT = 320, 240
"""Camera images of the console tests, pixels (small: the tests run on 2 shared cores)."""


def make_console(folder: Path) -> Console:
    """A console on a new simulated robot, unpaced (tests must not wait for real time)."""
    return build_console(
        folder / "audit.jsonl",
        operator_name="alice",
        pace=None,
        fps=10.0,
        width=WIDTH,
        height=HEIGHT,
    )


@pytest.fixture(scope="module")
def console(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Console]:
    made = make_console(tmp_path_factory.mktemp("console"))
    yield made
    made.close()
