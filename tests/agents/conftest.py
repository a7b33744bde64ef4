"""Agent tests: a FakeBackend's world holds what the test says it holds.

A FakeBackend's cameras show black frames, so a MotionAgent's own look before it moves
(:mod:`hammr.agents.motion.look`) would find nothing. Where a test gives the agent no perception
of its own, the agent's look through a FakeBackend finds the backend's ``world``, and when the
test set none, the scene the execution is handed: the world is as the test lays it out. A test of
the look itself sets ``world`` or passes ``perception=``.
"""

from __future__ import annotations

import pytest
from fake_backend import FakeBackend, Sees

from hammr.agents import MotionAgent, PerceptionAgent
from hammr.agents.motion.look import Eyes


@pytest.fixture(autouse=True)
def _fake_world_is_as_laid_out(monkeypatch: pytest.MonkeyPatch) -> None:
    original = MotionAgent.execute

    def execute(self, approved, scene, **options):  # type: ignore[no-untyped-def]
        eyes = self._eyes
        if isinstance(self._backend, FakeBackend) and type(eyes.perception) is PerceptionAgent:
            world = self._backend.world if self._backend.world is not None else scene
            self._eyes = Eyes(eyes.sensing, Sees(world), eyes.backend)
            try:
                return original(self, approved, scene, **options)
            finally:
                self._eyes = eyes
        return original(self, approved, scene, **options)

    monkeypatch.setattr(MotionAgent, "execute", execute)
