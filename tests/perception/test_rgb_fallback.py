"""Markers absent from depth (as another renderer leaves them) found from colour alone.

The observations come from hammr's simulator with the marker's depth replaced by what lies
behind it, or zeroed (:func:`hammr.benchmarks.absent_depth.blanked`); the depth path alone
finds nothing there, the colour fallback places the marker within the errors stated below.
"""

from __future__ import annotations

import numpy as np
import pytest

from hammr.benchmarks.absent_depth import blanked
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import detect_object_3d, detect_objects_3d, ground
from hammr.perception.plane import fit_support_plane
from hammr.perception.rgb_fallback import (
    RGB_CONFIDENCE_CAP,
    color_regions,
    depth_is_own,
    locate_from_rgb,
)
from hammr.perception.selfmask import robot_pixels
from hammr.perception.triangulate import TriangulationError
from hammr.sim import MujocoBackend


def _err(p: np.ndarray, q: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(p) - np.asarray(q)))


def _frames(observations):  # type: ignore[no-untyped-def]
    out = []
    for o in observations:
        robot = robot_pixels(o)
        out.append((o, fit_support_plane(o, exclude=robot), robot))
    return out


def test_own_renderer_keeps_the_marker_in_depth(backend: MujocoBackend) -> None:
    info = backend.load_task("pick_and_lift", seed=1, variation=0)
    obs = [backend.get_camera_observation(c) for c in ("front", "overhead", "wrist")]
    zone = detect_objects_3d(obs, "lift target", objects=info.objects)[0]
    assert zone.source == "depth"
    assert _err(zone.position, backend.ground_truth().objects["zone"].position) < 0.005


@pytest.mark.parametrize("mode", ["behind", "invalid"])
def test_lift_target_absent_from_depth_is_triangulated(
    backend: MujocoBackend, monkeypatch: pytest.MonkeyPatch, mode: str
) -> None:
    scene = blanked(backend, "pick_and_lift", 1, variation=0, mode=mode)
    with monkeypatch.context() as m:  # the depth path alone: the marker is not found
        m.setattr(ground, "_from_rgb", lambda *a: [])
        with pytest.raises(PerceptionError, match="lift target"):
            detect_objects_3d(scene.observations, "lift target", objects=scene.objects)
    (zone,) = detect_objects_3d(scene.observations, "lift target", objects=scene.objects)
    assert zone.source == "rgb-triangulated" and len(zone.cameras) >= 2
    assert _err(zone.position, scene.truth) < 0.005  # measured: 0.5 mm
    assert abs(float(zone.size[0]) - 0.08) < 0.008
    assert 0.0 < zone.confidence <= RGB_CONFIDENCE_CAP


def test_red_target_sphere_absent_from_depth_beside_a_cube(backend: MujocoBackend) -> None:
    scene = blanked(backend, "reach_target", 0, variation=0)
    det = detect_object_3d(scene.observations, "red sphere", objects=scene.objects)
    assert det.objects[0].source == "rgb-triangulated"
    assert det.objects[0].color == "red"
    assert _err(det.position, scene.truth) < 0.003  # measured: under 1 mm


def test_one_camera_uses_the_nominal_size(backend: MujocoBackend) -> None:
    scene = blanked(backend, "pick_and_lift", 0, variation=0, cameras=("wrist",))
    (zone,) = detect_objects_3d(scene.observations, "lift target", objects=scene.objects)
    assert zone.source == "rgb-size" and zone.cameras == ("wrist",)
    assert _err(zone.position, scene.truth) < 0.01  # measured: 3.2 mm
    # without a nominal size its range cannot be told: no position, a typed error
    with pytest.raises(TriangulationError, match="nominal size"):
        locate_from_rgb(_frames(scene.observations), "zone", None, ())
    with pytest.raises(PerceptionError, match="lift target"):
        detect_objects_3d(scene.observations, "lift target")


def test_depth_of_its_own_is_told_from_depth_of_what_is_behind(backend: MujocoBackend) -> None:
    with_depth = blanked(backend, "reach_target", 0, variation=0, cameras=("overhead",))
    obs = with_depth.observations[0]
    full = backend.get_camera_observation("overhead")  # the sphere in depth too
    plane = fit_support_plane(full)
    spheres = [r for r in color_regions(full) if r.roundness > 0.7 and r.pixels > 300]
    assert spheres
    for r in spheres:  # every sphere region stands out of the table in hammr's own depth
        assert depth_is_own(full, r.mask, plane)
    # the red target (the variation's colour; the distractors have others), its depth blanked
    marker = max(
        (r for r in color_regions(obs) if r.roundness > 0.7 and r.lab[1] > 40),
        key=lambda r: r.pixels,
    )
    assert not depth_is_own(obs, marker.mask, plane)


def test_a_marker_that_is_not_there_is_not_made_up(backend: MujocoBackend) -> None:
    scene = blanked(backend, "reach_target", 0, variation=0)
    with pytest.raises(PerceptionError):
        detect_objects_3d(scene.observations, "purple sphere", objects=scene.objects)


def test_only_round_markers_are_located_from_colour(backend: MujocoBackend) -> None:
    scene = blanked(backend, "pick_and_lift", 1, variation=0)
    with pytest.raises(InvalidInputError, match="round markers"):
        locate_from_rgb(_frames(scene.observations), "cube", "red", scene.objects)
