"""CIELAB conversion, naming the 20 RLBench colours as the scene renders them, matching."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.colors import COLOR_NAMES, COLORS
from hammr.errors import InvalidInputError
from hammr.perception.color_detector import describe_regions, frame_lighting, plane_lab
from hammr.perception.colors import (
    Lighting,
    estimate_lighting,
    match_color,
    name_color,
    plausible_lightings,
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


# CIELAB of the lit top faces measured in one randomised scene of hammr's simulator (front
# camera, a warm light): four violet blocks, four magenta ones, a warm grey table.
_VIOLETS = [(19.5, 49.8, -50.4), (22.0, 50.6, -48.1), (17.7, 48.1, -51.7), (20.6, 48.9, -50.3)]
_MAGENTAS = [(33.3, 61.1, -29.6), (30.1, 58.4, -31.3), (33.4, 61.7, -27.0), (33.0, 61.0, -24.8)]
_WARM_TABLE = (37.6, 7.0, 13.0)


def test_colours_the_task_names_steer_the_fitted_light() -> None:
    # violet + magenta under a warm light look like purple + rose under a cool one: the fit
    # alone cannot tell; four blocks the task calls violet (and a muted table) can
    scene = _VIOLETS + _MAGENTAS
    light = estimate_lighting(scene, surfaces=[_WARM_TABLE], prefer=["violet"] * 4)
    assert {name_color(v, lighting=light)[0] for v in _VIOLETS} == {"violet"}
    assert {name_color(m, lighting=light)[0] for m in _MAGENTAS} == {"magenta"}
    found = match_color("violet", scene, lighting=light, prefer=["violet"])
    assert sorted(i for i, _ in found) == [0, 1, 2, 3]
    assert match_color("purple", scene, lighting=light, prefer=["violet"]) == []
    assert match_color("rose", scene, lighting=light, prefer=["violet"]) == []


def test_alike_objects_share_one_name() -> None:
    # one magenta block, shaded a little differently, is nearer violet than its twins are;
    # it still takes the name of the group it looks like
    light = Lighting(gain=(0.69, 0.59, 0.51))
    scene = _VIOLETS + _MAGENTAS
    magenta = match_color("magenta", scene, lighting=light, prefer=["violet"])
    assert sorted(i for i, _ in magenta) == [4, 5, 6, 7]
    violet = match_color("violet", scene, lighting=light, prefer=["violet"])
    assert sorted(i for i, _ in violet) == [0, 1, 2, 3]


def test_an_absent_colour_is_not_answered_by_a_near_one() -> None:
    # white blocks under a warm light, silver a near second: asked for silver (absent) while
    # the task names only black blocks, the white ones are not taken for it
    light = Lighting(gain=(1.127, 0.835, 0.619))
    whites = [(80.0, 9.0, 30.0), (80.8, 12.1, 31.2), (77.9, 7.4, 32.3)]
    blacks = [(2.6, 0.2, 3.9), (0.8, -1.6, 1.1)]
    assert match_color("silver", whites + blacks, lighting=light, prefer=["black"]) == []
    # with nothing known about the scene, the near tie still answers (recall first)
    assert match_color("silver", whites + blacks, lighting=light) != []
    # and a colour the task names is found under the same light
    assert sorted(i for i, _ in match_color("white", whites + blacks, lighting=light)) == [0, 1, 2]


def test_a_known_colour_seen_darker_is_found_by_its_lightness_family() -> None:
    # another renderer's textured red block (CIELAB measured there) under a white light, on a
    # bright white table: its look is a dark red, nearer maroon than red
    red_seen, green_seen = (45.1, 50.4, 21.3), (57.6, -28.3, 20.7)
    light = Lighting()  # white, as that world's bright white table says
    assert name_color(red_seen, lighting=light)[0] == "maroon"
    scene, task = [red_seen, green_seen], ["red", "green"]
    assert [i for i, _ in match_color("red", scene, lighting=light, prefer=task)] == [0]
    assert [i for i, _ in match_color("green", scene, lighting=light, prefer=task)] == [1]
    # maroon and teal themselves are absent: the task names red and green
    assert match_color("maroon", scene, lighting=light, prefer=task) == []
    assert match_color("teal", scene, lighting=light, prefer=task) == []
    # where the scene also shows a real maroon beside the red, the family gives nothing away
    maroon = tuple(reference_lab("maroon", light))
    both = [maroon, (60.0, 70.0, 55.0)]
    assert [i for i, _ in match_color("red", both, lighting=light, prefer=["red"])] == [1]


def test_a_clear_colour_is_not_claimed_by_a_known_one_out_of_view() -> None:
    # the task's green block is hidden in this frame; the lime one beside it is clearly lime
    light = Lighting(gain=(0.83, 0.83, 0.83))
    lime, violet = reference_lab("lime", light), reference_lab("violet", light)
    assert match_color("green", [violet, lime], lighting=light, prefer=["green"]) == []
    # (a loosely fitting look of green's family or hue is claimed: see the test above)


def test_the_closest_tie_stands_for_a_known_colour() -> None:
    # measured in hammr's randomised world: the task's silver block between gray and silver,
    # a white block a little farther from silver; the silver one is the task's
    light = Lighting(gain=(0.579, 0.498, 0.429), encoding="srgb")
    rose, silver, white = (41.6, 66.9, 12.8), (62.8, -1.7, 3.3), (76.3, -1.0, 9.0)
    found = match_color("silver", [rose, silver, white], lighting=light, prefer=["silver"])
    assert [i for i, _ in found] == [1]


# measured in hammr's randomised world (StackBlocks, overhead camera): the task's black blocks
# and four navy distractors on a muted table; black says nothing about the light's intensity
_BLACKS = [(1.6, 0.5, 0.8), (1.5, -0.1, 0.5)]
_NAVIES = [(18.7, 51.1, -72.0), (14.6, 40.8, -59.8), (15.7, 48.2, -67.1), (14.5, 47.4, -65.5)]
_TABLE = (43.4, -2.7, 7.1)


def test_plausible_lights_start_with_the_fitted_one() -> None:
    scene = _BLACKS + _NAVIES
    lights = plausible_lightings(scene, surfaces=[_TABLE], prefer=["black"] * 4)
    assert lights[0] == estimate_lighting(scene, surfaces=[_TABLE], prefer=["black"] * 4)
    assert plausible_lightings(scene, surfaces=[_TABLE], margin=0.0) == (
        estimate_lighting(scene, surfaces=[_TABLE]),
    )
    assert len(plausible_lightings(scene, limit=3, margin=1e3)) == 3
    with pytest.raises(InvalidInputError):
        plausible_lightings(scene, margin=-1.0)


def test_an_unknown_colour_must_hold_under_every_plausible_light() -> None:
    # a dim warm light shows the navy blocks as blue, a neutral one as navy, and the frame
    # fits both about as well: neither colour, which the task does not name, is answered
    scene, task = _BLACKS + _NAVIES, ["black"] * 4
    lights = plausible_lightings(scene, surfaces=[_TABLE], prefer=task)
    names = {name_color(_NAVIES[2], lighting=light)[0] for light in lights}
    assert {"navy", "blue"} <= names

    def match(color: str) -> list[int]:
        found = match_color(color, scene, lighting=lights[0], prefer=task, alternatives=lights[1:])
        return sorted(i for i, _ in found)

    assert match("blue") == []
    assert match("navy") == []
    # the task's own colour is still found, and without alternatives the best light decides
    assert match("black") == [0, 1]
    assert len(match_color("blue", scene, lighting=lights[0], prefer=task)) == 4


def test_an_unknown_colour_the_light_leaves_certain_is_answered() -> None:
    # the same scene seen by the front camera under the nominal light: black blocks at black,
    # the navy ones clearly darker than any blue the fit allows
    blacks, navies = [(0.0, 0.0, 0.0)] * 4, [(8.8, 40.7, -55.4)] * 4
    table, task = (47.3, 2.6, 11.5), ["black"] * 4
    lights = plausible_lightings(blacks + navies, surfaces=[table], prefer=task)

    def match(color: str) -> list[int]:
        found = match_color(
            color, blacks + navies, lighting=lights[0], prefer=task, alternatives=lights[1:]
        )
        return sorted(i for i, _ in found)

    assert match("navy") == [4, 5, 6, 7]
    assert match("blue") == []


def test_a_grey_under_a_warm_light_is_not_claimed_by_a_hue() -> None:
    # measured in hammr's randomised world (PickAndLift, overhead camera, the task's red block
    # out of view): a silver block under a warm dim light looks orange-tinted grey; its hue is
    # the light's, not red's, so the red the task names does not claim it
    light = Lighting(gain=(0.487, 0.419, 0.361), encoding="srgb")
    silver, magenta = (45.1, 8.9, 11.1), (41.1, 68.6, -9.9)
    assert match_color("red", [silver, magenta], lighting=light, prefer=["red"]) == []
    # a red block seen darker under the same light is still the task's red
    dark_red = tuple(reference_lab("maroon", light) + np.array([10.0, 6.0, 4.0]))
    found = match_color("red", [silver, magenta, dark_red], lighting=light, prefer=["red"])
    assert [i for i, _ in found] == [2]
