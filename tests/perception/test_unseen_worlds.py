"""Perception in worlds hammr's simulator never renders: other sizes, lights, views, the hand.

The scenes come from a small ray caster (tests/perception/synthetic.py), not from hammr.sim, so
nothing here can lean on the simulator's sizes, colours or lighting. They would fail if any of
those came back as constants in hammr.perception.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import ABOVE, FLOOR, FRONT, TABLE, Box, Camera, Light, Scene, render

from hammr.backend import GripperGeometry
from hammr.benchmarks.perception import LIGHTS
from hammr.colors import COLORS
from hammr.errors import PerceptionError
from hammr.perception import ToolPose, detect_objects_3d, fit_support_plane
from hammr.perception.colors import estimate_lighting, name_color, srgb_to_lab


def _one(obs, phrase: str, **kwargs):  # type: ignore[no-untyped-def]
    found = detect_objects_3d(obs, phrase, **kwargs)
    return found[0]


def test_cubes_of_4_and_6_cm_are_found_with_their_sizes() -> None:
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.45, 0.10, 0.02), (0.04, 0.04, 0.04), COLORS["red"], yaw=0.3),
            Box((0.50, -0.12, 0.03), (0.06, 0.06, 0.06), COLORS["blue"], yaw=-0.2),
        ]
    )
    obs = [render(scene, FRONT), render(scene, ABOVE)]
    small, big = _one(obs, "red cube"), _one(obs, "blue cube")
    np.testing.assert_allclose(small.position, (0.45, 0.10, 0.02), atol=0.003)
    np.testing.assert_allclose(big.position, (0.50, -0.12, 0.03), atol=0.003)
    np.testing.assert_allclose(small.size, 0.04, atol=0.004)
    np.testing.assert_allclose(big.size, 0.06, atol=0.004)


def test_a_floor_far_below_is_not_the_support_plane() -> None:
    # a small table in a wide view that mostly sees the floor 0.8 m below it
    table = type(TABLE)(0.0, (0.25, 0.65, -0.2, 0.2), TABLE.color)
    scene = Scene(
        [
            table,
            FLOOR,
            Box((0.45, 0.0, 0.025), (0.05, 0.05, 0.05), COLORS["green"]),
            Box((1.1, 0.6, -0.775), (0.05, 0.05, 0.05), COLORS["yellow"]),  # on the floor
        ]
    )
    wide = Camera("wide", (1.2, 0.0, 0.8), (0.45, 0.0, -0.3), fovy_deg=75.0, width=640, height=480)
    obs = render(scene, wide)
    assert fit_support_plane(obs).z == pytest.approx(0.0, abs=0.003)
    found = _one([obs], "green cube")
    np.testing.assert_allclose(found.position, (0.45, 0.0, 0.025), atol=0.004)
    with pytest.raises(PerceptionError):
        detect_objects_3d([obs], "yellow cube")  # nothing on the floor is in the workspace


_PALETTE = ("red", "green", "blue", "yellow", "white", "orange")


def _palette_scene(light: Light) -> Scene:
    parts: list = [TABLE, FLOOR]
    for i, name in enumerate(_PALETTE):
        x, y = 0.35 + 0.14 * (i % 3), -0.14 + 0.28 * (i // 3)
        parts.append(Box((x, y, 0.025), (0.05, 0.05, 0.05), COLORS[name], yaw=0.1 * i))
    return Scene(parts, light)


@pytest.mark.parametrize(
    "light",
    [
        Light(color=(1.0, 0.78, 0.55)),  # warm, about 3000 K against a white light
        Light(color=(0.72, 0.86, 1.0)),  # cool
        Light(color=(0.9, 0.9, 0.9), diffuse=0.35, ambient=0.2),  # dim
    ],
    ids=["warm", "cool", "dim"],
)
def test_a_scene_under_another_light_is_named_right(light: Light) -> None:
    obs = [render(_palette_scene(light), ABOVE)]
    for i, name in enumerate(_PALETTE):
        x, y = 0.35 + 0.14 * (i % 3), -0.14 + 0.28 * (i // 3)
        found = _one(obs, f"{name} cube")
        assert found.color == name
        np.testing.assert_allclose(found.position[:2], (x, y), atol=0.004)


def test_the_other_renderers_red_is_red_and_its_green_not_teal() -> None:
    # a gamma-encoding renderer with ambient light: nominal colours as it shows them
    nominal = {n: np.clip(np.asarray(COLORS[n]) * 0.85 + 0.01, 0.0, 1.0) for n in COLORS}
    seen = {n: srgb_to_lab(LIGHTS["renderer"](c)) for n, c in nominal.items()}
    np.testing.assert_allclose(seen["red"], (45.0, 50.0, 21.0), atol=4.0)  # as measured there
    assert name_color(seen["red"])[0] != "red"  # named in isolation, the red is lost
    scene = [seen[n] for n in ("red", "green", "blue")]
    light = estimate_lighting(scene)
    assert name_color(seen["red"], lighting=light)[0] == "red"
    assert name_color(seen["green"], lighting=light)[0] == "green"
    assert name_color(np.array([45.0, 50.0, 21.0]), lighting=light)[0] == "red"


def _hand_scene() -> tuple[Scene, ToolPose]:
    """A red cube in the hand: the fingers touch its two sides, the palm is above it."""
    cube = Box((0.45, 0.0, 0.025), (0.05, 0.05, 0.05), COLORS["red"], yaw=0.0)
    grey = (0.9, 0.9, 0.9)
    palm = Box((0.45, 0.0, 0.14), (0.05, 0.2, 0.04), grey, robot=True)
    fingers = [
        Box((0.45, y, 0.075), (0.02, 0.012, 0.09), grey, robot=True)
        for y in (0.031, -0.031)  # inner faces on the cube's faces at y = +-0.025
    ]
    scene = Scene([TABLE, FLOOR, cube, palm, *fingers])
    gripper = GripperGeometry(
        max_opening=0.1,
        finger_width=0.02,
        finger_depth=0.012,
        tip_offset=0.01,
        hand_half_length=0.1,
        hand_half_width=0.025,
        hand_clearance=0.09,
    )
    # tool z (approach) pointing down, x (finger opening) along base y
    rotation = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    tool = ToolPose(np.array([0.45, 0.0, 0.03]), rotation, opening=0.05, gripper=gripper)
    return scene, tool


@pytest.mark.parametrize("use_mask", [True, False], ids=["robot-mask", "tool-pose"])
def test_an_object_touching_the_hand_is_still_found(use_mask: bool) -> None:
    scene, tool = _hand_scene()
    obs = [render(scene, FRONT, mask=use_mask), render(scene, ABOVE, mask=use_mask)]
    assert tool.contains(np.array([[0.45, 0.031, 0.06], [0.45, 0.0, 0.125]])).all()  # the hand
    assert not tool.contains(np.array([[0.45, 0.0, 0.05], [0.47, 0.015, 0.04]])).any()  # cube
    found = _one(obs, "red cube", tool=None if use_mask else tool)
    np.testing.assert_allclose(found.position, (0.45, 0.0, 0.025), atol=0.004)
    assert found.top_z == pytest.approx(0.05, abs=0.003)
    assert found.color == "red"
