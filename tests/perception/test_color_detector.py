"""The colour detector's forms: what makes a region a cube, a button, a sphere, seen from anywhere.

Scenes from the small ray caster (tests/perception/synthetic.py), sizes of no simulated task.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from synthetic import ABOVE, FLOOR, FRONT, TABLE, Box, Camera, Scene, Sphere, render

from hammr.backend import ObjectDescription
from hammr.colors import COLORS
from hammr.errors import PerceptionError
from hammr.perception import detect_objects_3d
from hammr.perception.color_detector import describe_regions, kind_score
from hammr.perception.plane import fit_support_plane

STEEP = Camera("steep", (0.47, 0.02, 0.9), (0.45, 0.0, 0.0), fovy_deg=40.0)


def _regions(scene: Scene, cam: Camera):  # type: ignore[no-untyped-def]
    obs = render(scene, cam)
    return describe_regions(obs, plane=fit_support_plane(obs))


def _at(regions, xy: tuple[float, float]):  # type: ignore[no-untyped-def]
    return min(regions, key=lambda r: float(np.linalg.norm(np.median(r.points[:, :2], 0) - xy)))


def test_a_thin_wall_is_no_cube_and_a_block_is() -> None:
    # a 7 cm long, 8 mm thick wall as tall as a block: flat-topped and upright, but not square
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.42, 0.12, 0.02), (0.07, 0.008, 0.04), COLORS["gray"]),
            Box((0.48, -0.1, 0.02), (0.04, 0.04, 0.04), COLORS["gray"], yaw=0.4),
        ]
    )
    for cam in (FRONT, ABOVE):
        regions = _regions(scene, cam)
        assert kind_score(_at(regions, (0.42, 0.12)), "cube") < 0.3
        assert kind_score(_at(regions, (0.48, -0.1)), "cube") > 0.8


def test_two_blocks_of_one_colour_stacked_are_a_cube_candidate() -> None:
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.45, 0.0, 0.02), (0.04, 0.04, 0.04), COLORS["orange"]),
            Box((0.45, 0.0, 0.06), (0.04, 0.04, 0.04), COLORS["orange"]),
        ]
    )
    region = _at(_regions(scene, FRONT), (0.45, 0.0))
    assert region.height == pytest.approx(0.08, abs=0.004)
    assert kind_score(region, "cube") > 0.8
    tall = Scene([TABLE, FLOOR, Box((0.45, 0.0, 0.05), (0.04, 0.04, 0.1), COLORS["orange"])])
    assert kind_score(_at(_regions(tall, FRONT), (0.45, 0.0)), "cube") < 0.3  # 2.5 : 1


def _button() -> Scene:
    base = Box((0.45, 0.0, 0.01), (0.07, 0.07, 0.02), COLORS["white"])
    cap = Box((0.45, 0.0, 0.03), (0.035, 0.035, 0.02), COLORS["red"])
    return Scene([TABLE, FLOOR, base, cap])


def test_a_button_seen_only_from_straight_above_is_found() -> None:
    # from above neither the base's nor the cap's sides show: where either stands cannot be
    # seen, which must not count against a button
    obs = render(_button(), STEEP)
    hint = ObjectDescription("white button", "button", "white", (0.07, 0.07, 0.04))
    found = detect_objects_3d([obs], "white button", objects=(hint,))
    np.testing.assert_allclose(found[0].position[:2], (0.45, 0.0), atol=0.004)
    # with nothing known about the task, too
    assert detect_objects_3d([obs], "white button")
    with pytest.raises(PerceptionError):
        detect_objects_3d([obs], "silver button", objects=(hint,))  # absent: the task says white


def test_a_cube_seen_from_above_is_no_sphere() -> None:
    # a block's top seen from above fits a large sphere cap well; its flat top tells it apart
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.42, 0.1, 0.025), (0.05, 0.05, 0.05), COLORS["blue"]),
            Sphere((0.48, -0.1, 0.03), 0.03, COLORS["blue"]),
        ]
    )
    regions = _regions(scene, STEEP)
    assert kind_score(_at(regions, (0.42, 0.1)), "sphere") < 0.3
    assert kind_score(_at(regions, (0.48, -0.1)), "sphere") > 0.5


def _with_depth_noise(obs, fraction: float, rng: np.random.Generator):  # type: ignore[no-untyped-def]
    """``obs`` with Gaussian depth noise of ``fraction`` of the range, its points moved along
    their rays to match (as a noisy depth camera measures them)."""
    scale = 1.0 + fraction * rng.standard_normal(obs.depth.shape)
    cam = np.asarray(obs.T_base_camera, dtype=np.float64)[:3, 3]
    points = cam + (np.asarray(obs.points, dtype=np.float64) - cam) * scale[..., None]
    return replace(
        obs,
        depth=(obs.depth * scale).astype(np.float32),
        points=points.astype(np.float32),
    )


def test_a_cube_seen_from_far_under_depth_noise_is_no_two_level_object() -> None:
    # from 1.5 m up with 0.3 % depth noise (4.5 mm) the lower tail of a block's top face is no
    # second, lower level: every block, its sides in view or not, stays a cube
    high = Camera(
        "high", (0.3, 0.0, 1.5), (0.30001, 0.0, 0.0), fovy_deg=45.0, width=640, height=480
    )
    spots = [(0.15, -0.15), (0.45, 0.15), (0.15, 0.15), (0.45, -0.15), (0.3, 0.0)]
    blocks = [Box((x, y, 0.025), (0.05, 0.05, 0.05), COLORS["maroon"]) for x, y in spots]
    clean = render(Scene([TABLE, FLOOR, *blocks]), high)
    for seed in range(6):
        obs = _with_depth_noise(clean, 0.003, np.random.default_rng(seed))
        regions = describe_regions(obs, plane=fit_support_plane(obs))
        for xy in spots:
            region = _at(regions, xy)
            assert np.linalg.norm(np.median(region.points[:, :2], 0) - xy) < 0.01
            assert kind_score(region, "cube") > 0.8, (seed, xy)


def test_a_sphere_in_front_of_the_arm_is_still_a_sphere() -> None:
    # the robot's mask, grown to cover its own outline, eats the rim of a small sphere seen
    # against the arm: less of its width shows, and that alone does not make it no sphere
    arm = Box((0.25, 0.0, 0.3), (0.05, 0.3, 0.3), (0.9, 0.9, 0.9), robot=True)
    ball = Sphere((0.45, 0.0, 0.3), 0.02, COLORS["olive"])
    obs = render(Scene([TABLE, FLOOR, arm, ball]), FRONT)
    found = detect_objects_3d([obs], "olive sphere")
    assert len(found) == 1
    np.testing.assert_allclose(found[0].position, ball.centre, atol=0.004)
    # the same sphere with nothing behind it is found as before
    alone = render(Scene([TABLE, FLOOR, ball]), FRONT)
    assert len(detect_objects_3d([alone], "olive sphere")) == 1


def _bin(centre: tuple[float, float], side: float, height: float, wall: float) -> list[Box]:
    """An open box: four walls of one colour round a floor, on the table."""
    x, y = centre
    c, h = COLORS["olive"], height / 2
    off = side / 2 - wall / 2
    return [
        Box((x, y, wall / 2), (side, side, wall), c),
        Box((x + off, y, h), (wall, side, height), c),
        Box((x - off, y, h), (wall, side, height), c),
        Box((x, y + off, h), (side, wall, height), c),
        Box((x, y - off, h), (side, wall, height), c),
    ]


def test_blocks_seen_from_low_down_under_depth_noise_are_solid_and_a_bin_stays_hollow() -> None:
    # from 2.3 m away, 27 deg down, 0.3 % depth noise moves points 6 mm sideways (one sigma):
    # the low side faces' points spread into a block's footprint, which must not make it
    # hollow; a bin seen under the same noise from higher up is still one
    low = Camera("low", (2.4, 0.0, 1.2), (0.4, 0.0, 0.0), fovy_deg=40.0, width=640, height=480)
    high = Camera("high", (1.6, 0.0, 1.6), (0.4, 0.0, 0.0), fovy_deg=40.0, width=640, height=480)
    spots = [(0.25, -0.2), (0.55, 0.2), (0.3, 0.2), (0.6, -0.15)]
    blocks = [Box((x, y, 0.0225), (0.045, 0.045, 0.045), COLORS["maroon"]) for x, y in spots]
    seen = render(Scene([TABLE, FLOOR, *blocks]), low)
    bin_seen = render(Scene([TABLE, FLOOR, *_bin((0.4, 0.0), 0.18, 0.16, 0.01)]), high)
    cubes = []
    for seed in range(8):
        rng = np.random.default_rng(seed)
        obs = _with_depth_noise(seen, 0.003, rng)
        regions = describe_regions(obs, plane=fit_support_plane(obs))
        for xy in spots:
            assert kind_score(_at(regions, xy), "bin") < 0.2, (seed, xy)
            cubes.append(kind_score(_at(regions, xy), "cube") > 0.5)
        obs = _with_depth_noise(bin_seen, 0.003, rng)
        regions = describe_regions(obs, plane=fit_support_plane(obs))
        assert kind_score(_at(regions, (0.4, 0.0)), "bin") > 0.8, seed
    # other noise effects (a footprint cut short, a noisy top taken for two levels) remain
    assert np.mean(cubes) >= 0.9
