"""Rays, their intersection and a sphere's range from its silhouette, on known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.triangulate import (
    Ray,
    TriangulationError,
    intersect_rays,
    pixel_rays,
    silhouette_cone,
    sphere_from_silhouette,
)

W, H = 320, 240
K = np.array([[300.0, 0.0, (W - 1) / 2], [0.0, 300.0, (H - 1) / 2], [0.0, 0.0, 1.0]])


def _look_at(eye: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """T_base_camera of a camera at ``eye`` looking at ``target`` (OpenCV axes)."""
    e, t = np.asarray(eye, float), np.asarray(target, float)
    z = (t - e) / np.linalg.norm(t - e)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-6 else np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = e
    return T


def _sphere_mask(T: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Pixels whose ray passes within ``radius`` of ``centre``: the exact silhouette."""
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    origin, d = pixel_rays(np.column_stack([u.ravel(), v.ravel()]), K, T)
    c = centre - origin
    along = d @ c
    miss = np.linalg.norm(c - along[:, None] * d, axis=1)
    return ((miss <= radius) & (along > 0)).reshape(H, W)


CENTRE = np.array([0.45, 0.05, 0.30])
CAMS = [
    _look_at((1.4, 0.0, 0.8), (0.45, 0.0, 0.1)),  # front, about 1 m away
    _look_at((0.45, 0.35, 1.2), (0.45, 0.0, 0.0)),  # above, to the side
]


def _ray_to(T: np.ndarray, p: np.ndarray) -> Ray:
    d = p - T[:3, 3]
    return Ray(T[:3, 3], d / np.linalg.norm(d))


def test_pixel_rays_pass_through_the_point_they_image() -> None:
    T = CAMS[0]
    pc = T[:3, :3].T @ (CENTRE - T[:3, 3])
    uv = (K @ (pc / pc[2]))[:2]
    origin, d = pixel_rays(uv[None], K, T)
    off = CENTRE - origin
    assert np.linalg.norm(off - (off @ d[0]) * d[0]) < 1e-9


def test_rays_from_two_cameras_meet_at_the_point() -> None:
    point, rms = intersect_rays([_ray_to(T, CENTRE) for T in CAMS])
    assert np.linalg.norm(point - CENTRE) < 1e-9 and rms < 1e-9


def test_one_ray_parallel_rays_and_points_behind_are_refused() -> None:
    with pytest.raises(TriangulationError, match="two cameras"):
        intersect_rays([_ray_to(CAMS[0], CENTRE)])
    d = np.array([1.0, 0.0, 0.0])
    with pytest.raises(TriangulationError, match="baseline"):
        intersect_rays([Ray(np.zeros(3), d), Ray(np.array([0.0, 0.001, 0.0]), d)])
    with pytest.raises(TriangulationError, match="behind"):
        intersect_rays(
            [
                Ray(np.array([0.0, -1.0, 0.0]), np.array([0.0, -1.0, 0.0])),
                Ray(np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])),
            ]
        )
    assert issubclass(TriangulationError, PerceptionError)


@pytest.mark.parametrize("radius", [0.02, 0.04])
def test_sphere_range_from_its_silhouette(radius: float) -> None:
    for T in CAMS:
        mask = _sphere_mask(T, CENTRE, radius)
        centre = sphere_from_silhouette(mask, K, T, radius)
        rng = float(np.linalg.norm(CENTRE - T[:3, 3]))
        # pixelisation alone: within 2 % of the range, axis within a fraction of a pixel
        assert np.linalg.norm(centre - CENTRE) < 0.02 * rng
        cone = silhouette_cone(mask, K, T)
        off = CENTRE - cone.axis.origin
        miss = np.linalg.norm(off - (off @ cone.axis.direction) * cone.axis.direction)
        assert miss < 0.5 / 300.0 * rng


def test_silhouettes_from_two_cameras_triangulate_the_centre_and_its_size() -> None:
    cones = [silhouette_cone(_sphere_mask(T, CENTRE, 0.03), K, T) for T in CAMS]
    point, rms = intersect_rays([c.axis for c in cones])
    assert np.linalg.norm(point - CENTRE) < 0.002 and rms < 0.002
    radii = [np.linalg.norm(point - c.axis.origin) * np.sin(c.half_angle) for c in cones]
    assert np.allclose(radii, 0.03, rtol=0.05)


def test_an_occluded_part_of_the_outline_is_left_out() -> None:
    T = CAMS[0]
    mask = _sphere_mask(T, CENTRE, 0.04)
    _, xs = np.nonzero(mask)
    occluder = np.zeros_like(mask)
    occluder[:, : int(np.percentile(xs, 30))] = True  # a third of the disc hidden by the robot
    centre = sphere_from_silhouette(mask & ~occluder, K, T, 0.04, occluded=occluder)
    assert np.linalg.norm(centre - CENTRE) < 0.02 * np.linalg.norm(CENTRE - T[:3, 3])
    # without saying what hides it, the cut reads as outline and the estimate goes wrong
    naive = sphere_from_silhouette(mask & ~occluder, K, T, 0.04)
    assert np.linalg.norm(naive - CENTRE) > np.linalg.norm(centre - CENTRE)


def test_too_little_outline_and_bad_input_are_typed_errors() -> None:
    T = CAMS[0]
    tiny = np.zeros((H, W), bool)
    tiny[100:102, 100:102] = True
    with pytest.raises(TriangulationError, match="outline"):
        silhouette_cone(tiny, K, T)
    with pytest.raises(InvalidInputError):
        silhouette_cone(tiny.astype(np.uint8), K, T)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        pixel_rays(np.array([[1.0, 2.0]]), np.zeros((3, 3)), T)
    with pytest.raises(InvalidInputError):
        pixel_rays(np.array([[np.nan, 2.0]]), K, T)
    cone = silhouette_cone(_sphere_mask(T, CENTRE, 0.03), K, T)
    with pytest.raises(InvalidInputError):
        cone.centre(-1.0)
