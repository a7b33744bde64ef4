"""ProtocolView (a ForwardingBackend): every protocol member forwarded unchanged, no other."""

from __future__ import annotations

from typing import Any

import pytest

from hammr.backend_compat import REQUIRED_V2
from hammr.backend_view import ForwardingBackend, ProtocolView


class Recorder:
    """Records every method call it gets and answers with the method's name."""

    protocol_version = 2
    gripper = object()
    capabilities = object()
    ground_truth = "the answer"

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []

    def cameras(self) -> list[str]:
        return ["front"]

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> str:
            self.calls.append((name, args, kwargs))
            return name

        return call


def test_every_protocol_member_is_forwarded_unchanged() -> None:
    robot = Recorder()
    view = ProtocolView(robot)
    assert view.protocol_version == 2
    assert view.gripper is robot.gripper and view.capabilities is robot.capabilities
    assert view.cameras() == ("front",)
    assert view.get_state() == "get_state"  # answers come back unchanged
    robot.calls.clear()
    view.task_variations("t")
    view.load_task("t", seed=1, variation=2)
    view.get_camera_observation("front")
    view.move_to_position((0.1, 0.2, 0.3), yaw=0.5, speed=0.1, approach=(0.0, 0.0, -1.0))
    view.reachable((0.1, 0.2, 0.3), yaw=0.5)
    view.control_gripper("open")
    view.get_state()
    view.stop()
    assert robot.calls == [
        ("task_variations", ("t",), {}),
        ("load_task", ("t",), {"seed": 1, "variation": 2}),
        ("get_camera_observation", ("front",), {}),
        (
            "move_to_position",
            ((0.1, 0.2, 0.3),),
            {"yaw": 0.5, "speed": 0.1, "approach": (0.0, 0.0, -1.0)},
        ),
        ("reachable", ((0.1, 0.2, 0.3),), {"yaw": 0.5, "approach": None}),
        ("control_gripper", ("open",), {}),
        ("get_state", (), {}),
        ("stop", (), {}),
    ]
    assert all(hasattr(view, name) for name in REQUIRED_V2)
    assert not hasattr(view, "ground_truth") and not hasattr(view, "calls")


def test_a_forwarding_backend_names_where_it_forwards() -> None:
    with pytest.raises(NotImplementedError):
        ForwardingBackend().get_state()
