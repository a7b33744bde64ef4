"""Camera noise the simulated backend adds to an observation: relative depth noise, RGB noise.

Depth is in metres; the point cloud is recomputed from the noisy depth (base frame). Both are
drawn from a generator the backend seeds per episode, so an episode's noise is reproducible.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hammr.backend import Observation
from hammr.sim.cameras import depth_to_points

__all__ = ["MAX_DEPTH_NOISE", "with_depth_noise", "with_rgb_noise"]

MAX_DEPTH_NOISE = 0.05
"""The largest depth noise a backend takes: a standard deviation of 5 % of the range."""


def with_depth_noise(obs: Observation, relative: float, rng: np.random.Generator) -> Observation:
    """``obs`` with Gaussian depth noise of standard deviation ``relative * depth`` on each
    valid pixel, and the points recomputed from it."""
    depth = obs.depth.copy()
    valid = depth > 0.0
    noise = rng.standard_normal(int(valid.sum())) * relative
    depth[valid] *= (1.0 + noise).astype(np.float32)
    points = depth_to_points(depth, obs.intrinsics, obs.T_base_camera)
    return replace(obs, depth=depth, points=points)


def with_rgb_noise(obs: Observation, sigma: float, rng: np.random.Generator) -> Observation:
    """``obs`` with Gaussian RGB noise of ``sigma`` 8-bit levels (clipped to 0-255)."""
    noise = rng.standard_normal(obs.rgb.shape) * sigma
    rgb = np.clip(obs.rgb.astype(np.float64) + noise, 0.0, 255.0).round().astype(np.uint8)
    return replace(obs, rgb=rgb)
