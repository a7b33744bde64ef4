"""CIELAB conversion, naming the 20 RLBench colours as the scene renders them, matching."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.colors import COLOR_NAMES, COLORS
from hammr.errors import InvalidInputError
from hammr.perception.color_detector import describe_regions, frame_lighting, plane_lab
from hammr.perception.colors import (
    Lighting,
    match_color,
    name_color,
    reference_lab,
    region_lab,
    srgb_to_lab,
)
from hammr.perception.plane import fit_support_plane


def test_lab_of_known_colours() -> None:
    np.testing.assert_allclose(
        srgb_to_lab(np.array([255, 255, 255], np.uint8)), [100, 0, 0], atol=0.05
    )
    np.testing.assert_allclose(srgb_to_lab(np.array([0, 0, 0], np.uint8)), [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(srgb_to_lab([1.0, 0.0, 0.0]), [53.24, 80.09, 67.20], atol=0.05)


def test_float_colours_outside_unit_range_raise() -> None:
    with pytest.raises(InvalidInputError):
        srgb_to_lab([1.5, 0.0, 0.0])


@pytest.mark.parametrize("color", COLOR_NAMES)
def test_every_reference_names_itself(color: str) -> None:
    assert name_color(reference_lab(color))[0] == color


def test_region_lab_uses_the_brightest_pixels() -> None:
    rgb = np.zeros((10, 10, 3), np.uint8)
    rgb[:3] = (200, 0, 0)  # lit top face
    rgb[3:] = (90, 0, 0)  # shaded sides
    lab = region_lab(rgb, np.ones((10, 10), bool))
    np.testing.assert_allclose(lab, srgb_to_lab(np.array([200, 0, 0], np.uint8)), atol=1e-6)
    with pytest.raises(InvalidInputError):
        region_lab(rgb, np.zeros((10, 10), bool))


def test_match_is_relative_to_the_scene() -> None:
    # a white object rendered dim enough to be named silver, among coloured objects: it is
    # still the scene's best "white"; with a real silver object beside it, the brighter comes first
    light = Lighting(gain=(0.85, 0.85, 0.85), offset=0.01)
    dim_white = srgb_to_lab(light.rendered((0.82, 0.82, 0.82)))
    red = reference_lab("red", light)
    assert name_color(dim_white, lighting=light)[0] == "silver"
    assert [i for i, _ in match_color("white", [red, dim_white], lighting=light)] == [1]
    silver = reference_lab("silver", light)
    assert match_color("white", [silver, dim_white, red], lighting=light)[0][0] == 1
    twin = dim_white + np.array([1.0, 0.0, 0.0])  # the same colour, lit a little differently
    assert sorted(i for i, _ in match_color("white", [dim_white, red, twin], lighting=light)) == [
        0,
        2,
    ]
    assert match_color("blue", [red, silver], lighting=light) == []
    # close in hue, clearly another colour
    assert match_color("maroon", [red, silver], lighting=light) == []
    with pytest.raises(InvalidInputError):
        match_color("chartreuse", [red])


@pytest.mark.parametrize("variation", range(len(COLOR_NAMES)))
def test_each_colour_rendered_in_the_scene_is_named(backend, observe, variation: int) -> None:  # type: ignore[no-untyped-def]
    color = COLOR_NAMES[variation]
    obs = observe("pick_and_lift", 7 + variation, variation, ("front", "wrist"))
    truth = backend.ground_truth().objects["target"]  # only to pick the region to check
    assert truth.color == color and COLORS[color]
    named = []
    for o in obs:
        plane = fit_support_plane(o)
        regions = describe_regions(o, plane=plane)
        light = frame_lighting(regions, plane_lab(o, plane))  # from this frame, no calibration
        dist = [np.linalg.norm(np.median(r.points, axis=0) - truth.position) for r in regions]
        if regions and min(dist) < 0.03:
            named.append(name_color(regions[int(np.argmin(dist))].lab, lighting=light)[0])
    assert named, "the target block should be visible to the front or wrist camera"
    assert named == [color] * len(named)
