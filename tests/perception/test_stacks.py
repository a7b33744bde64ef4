"""Same-colour blocks on one another are found as one block per layer (hammr.perception.stacks).

Scenes from the ray caster of tests/perception/synthetic.py: block sizes hammr's simulator
never uses (4 and 6 cm), so nothing here can lean on a known block size.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import ABOVE, FLOOR, FRONT, TABLE, Box, Camera, Scene, render

from hammr.backend import Observation
from hammr.colors import COLORS
from hammr.perception import Detection2D, detect_objects_3d
from hammr.perception.stacks import layer_levels, split_layers

SIDE = Camera("side", (0.45, -0.9, 0.5), (0.45, 0.0, 0.05), fovy_deg=45.0)


class MaskDetector:
    """Every pixel of one colour above the table as one detection of ``phrase``: a detector
    with no opinion on shapes, so that what is tested is the 3D split alone."""

    def __init__(self, phrase: str, color: str) -> None:
        self.phrase, self.color = phrase, color

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        rgb = observation.rgb.astype(float) / 255.0
        lit = rgb / np.maximum(rgb.max(axis=2, keepdims=True), 1e-6)
        hue = np.asarray(COLORS[self.color], dtype=float)
        hue = hue / max(float(hue.max()), 1e-6)
        with np.errstate(invalid="ignore"):
            mask = (np.abs(lit - hue).max(axis=2) < 0.25) & (observation.points[..., 2] > 0.003)
        if not mask.any():
            return []
        rows, cols = np.nonzero(mask)
        box = (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)
        return [Detection2D(self.phrase, box, 0.9, mask, color=self.color, kind="cube")]


def _by_height(found):  # type: ignore[no-untyped-def]
    return sorted(found, key=lambda o: float(o.top_z))


@pytest.mark.parametrize("edge", [0.04, 0.06])
def test_a_red_block_on_a_red_block_is_two_blocks(edge: float) -> None:
    red = COLORS["red"]
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.45, 0.05, edge / 2), (edge, edge, edge), red, yaw=0.2),
            Box((0.45, 0.05, 1.5 * edge), (edge, edge, edge), red, yaw=0.2),
        ]
    )
    obs = [render(scene, FRONT), render(scene, ABOVE), render(scene, SIDE)]
    found = _by_height(detect_objects_3d(obs, "red cube", detector=MaskDetector("red cube", "red")))
    assert len(found) == 2
    low, high = found
    np.testing.assert_allclose(low.position, (0.45, 0.05, edge / 2), atol=0.004)
    np.testing.assert_allclose(high.position, (0.45, 0.05, 1.5 * edge), atol=0.004)
    assert low.top_z == pytest.approx(edge, abs=0.003)
    assert high.top_z == pytest.approx(2 * edge, abs=0.003)
    np.testing.assert_allclose(low.size[2], edge, atol=0.004)
    np.testing.assert_allclose(high.size[2], edge, atol=0.004)


def test_an_off_centre_block_is_split_at_the_step_in_height() -> None:
    blue = COLORS["blue"]
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.45, 0.0, 0.03), (0.06, 0.06, 0.06), blue),
            Box((0.46, 0.015, 0.08), (0.04, 0.04, 0.04), blue),  # smaller, off-centre
        ]
    )
    obs = [render(scene, FRONT), render(scene, ABOVE), render(scene, SIDE)]
    found = _by_height(
        detect_objects_3d(obs, "blue cube", detector=MaskDetector("blue cube", "blue"))
    )
    assert len(found) == 2
    low, high = found
    assert low.top_z == pytest.approx(0.06, abs=0.003)
    assert high.top_z == pytest.approx(0.10, abs=0.003)
    np.testing.assert_allclose(high.position[:2], (0.46, 0.015), atol=0.004)
    np.testing.assert_allclose(high.size, 0.04, atol=0.005)


def test_one_block_and_blocks_side_by_side_stay_whole() -> None:
    green = COLORS["green"]
    scene = Scene(
        [
            TABLE,
            FLOOR,
            Box((0.40, -0.10, 0.03), (0.06, 0.06, 0.06), green),
            Box((0.50, 0.10, 0.02), (0.04, 0.04, 0.04), green, yaw=0.4),
        ]
    )
    obs = [render(scene, FRONT), render(scene, ABOVE)]
    found = detect_objects_3d(obs, "green cube")
    assert sorted(round(float(o.top_z), 2) for o in found) == [0.04, 0.06]


def test_levels_of_points_without_a_top_face_are_one_level() -> None:
    rng = np.random.default_rng(0)
    side = np.column_stack([rng.uniform(0, 0.05, 200), np.zeros(200), rng.uniform(0, 0.1, 200)])
    assert layer_levels(side, 0.1, 0.0) == [0.1]
    assert len(split_layers(side, 0.1, 0.0)) == 1


def test_one_row_of_pixels_at_a_blocks_mid_height_is_no_level() -> None:
    # one block, 4.98 cm wide and 5 cm tall: the band well inside its height is only a few
    # height bins, where one row of a far camera's pixels on a side face outnumbers the
    # points of another face seen at a grazing angle; that row is no second block's top
    edge, half = 0.05, 0.0249
    grid = np.linspace(-half, half, 36)
    top = np.array([(x, y, edge) for x in grid for y in grid])
    rows = np.array(
        [(x, -edge / 2, z) for z in np.arange(0.002, edge - 0.001, 0.004) for x in grid[3:-3]]
    )
    grazing = np.array([(edge / 2, 0.0, z) for z in np.arange(0.0, edge, 0.001)])
    points = np.concatenate([top, rows, grazing])
    assert layer_levels(points, edge, 0.0) == [edge]
    assert len(split_layers(points, edge, 0.0)) == 1
