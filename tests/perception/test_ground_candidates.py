"""A frame's detections lifted to points: the window of each mask gives what the whole image
gives."""

from __future__ import annotations

import dataclasses

import numpy as np
from synthetic import ABOVE, FRONT, TABLE, Box, Scene, render

from hammr.colors import COLORS
from hammr.perception.color_detector import ColorDetector
from hammr.perception.colors import region_lab
from hammr.perception.detector import FrameContext
from hammr.perception.ground import _candidates, _sideways_noise, non_max_suppression
from hammr.perception.phrases import parse_prompt
from hammr.perception.plane import fit_support_plane


def _whole_image(obs, dets, query, ctx):  # type: ignore[no-untyped-def]
    """Each detection's points, colour and spread from full-image masks (before colours are
    verified)."""
    out = []
    for det in non_max_suppression([d for d in dets if d.phrase == query.phrase]):
        if det.mask is None:
            continue
        valid = det.mask & np.isfinite(obs.points[..., 2])
        if ctx.robot is not None:
            valid &= ~ctx.robot
        if valid.sum() < 10:
            continue
        points = np.asarray(obs.points[valid], dtype=np.float64)
        out.append((points, region_lab(obs.rgb, valid), _sideways_noise(obs, ctx.plane, points)))
    return out


def test_candidates_are_the_whole_images_points_colours_and_spreads() -> None:
    scene = Scene(
        [
            TABLE,
            Box((0.40, -0.12, 0.025), (0.05, 0.05, 0.05), COLORS["red"]),
            Box((0.52, 0.10, 0.025), (0.05, 0.05, 0.05), COLORS["blue"]),
            Box((0.45, 0.01, 0.02), (0.04, 0.06, 0.04), COLORS["green"]),
        ]
    )
    checked = 0
    for camera in (FRONT, ABOVE):
        obs = render(scene, camera)
        robot = np.zeros(obs.rgb.shape[:2], dtype=bool)
        robot[: robot.shape[0] // 3, :] = True  # pixels of a "robot" cut through some masks
        for ctx_robot in (None, robot):
            plane = fit_support_plane(obs, exclude=ctx_robot)
            ctx = FrameContext(plane=plane, robot=ctx_robot)
            prompt = "red cube . blue cube . green cube"
            dets = ColorDetector().detect_in(obs, prompt, ctx)
            for query in parse_prompt(prompt):
                mine = [d for d in dets if d.phrase == query.phrase]
                expected = _whole_image(obs, mine, query, ctx)
                # no colour to verify against: every lifted detection is a candidate
                uncoloured = dataclasses.replace(query, color=None)
                got = _candidates(obs, mine, uncoloured, ctx)
                assert len(got) == len(expected)
                for cand, (points, lab, spread) in zip(got, expected, strict=True):
                    assert np.array_equal(cand.points, points)
                    assert np.array_equal(cand.lab, lab)
                    assert cand.spread == spread
                    checked += 1
    assert checked >= 6
