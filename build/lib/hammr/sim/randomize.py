"""Domain randomisation: an episode's actual sizes, colours, lights, cameras and sensor noise.

A :class:`Randomizer` turns nominal values (what a task description says: "5 cm cubes", "the
red block") into the values an episode actually has. Without a generator it returns the
nominal values unchanged, so a task builds its layout the same way in both worlds. Every draw
comes from one ``numpy`` generator, so an episode is reproducible from its seed.

What varies, and how much (:class:`RandomizationRanges`; units in each field's name or doc):

* light intensity (a factor on every light and on the ambient term), the direction of the
  lights (tilt and azimuth), and their colour temperature (kelvin, from a table of white
  points normalised to the nominal 6500 K white);
* object sizes: cubes 4-6 cm (one edge per episode for all its cubes, as a set of blocks),
  other objects about +-20 % (spheres, buttons, bins, targets), the rubbish and tomatoes a
  little less (the rubbish must still fit the open hand);
* colour shades around each named colour (a brightness factor and a small offset per channel);
* table and floor colours;
* camera poses (a shift of a few cm, a turn of a few degrees) and fields of view (degrees);
* RGB noise (Gaussian, 8-bit levels) and relative depth noise, per episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hammr.colors import COLORS
from hammr.sim import scene

__all__ = [
    "DEFAULT_RANGES",
    "NOMINAL",
    "RandomizationRanges",
    "Randomizer",
    "color_temperature_rgb",
]

RGB = tuple[float, float, float]

# White points of a black body, as linear RGB normalised to 6500 K = (1, 1, 1) (approximate,
# interpolated linearly in between).
_WHITE_POINTS: tuple[tuple[float, RGB], ...] = (
    (3000.0, (1.00, 0.66, 0.36)),
    (4000.0, (1.00, 0.79, 0.59)),
    (5000.0, (1.00, 0.89, 0.79)),
    (6500.0, (1.00, 1.00, 1.00)),
    (8000.0, (0.90, 0.94, 1.00)),
    (10000.0, (0.81, 0.88, 1.00)),
)


def color_temperature_rgb(kelvin: float) -> RGB:
    """Linear RGB tint of a light of colour temperature ``kelvin`` (6500 K is white),
    clamped to 3000-10000 K."""
    temps = [t for t, _ in _WHITE_POINTS]
    k = min(max(float(kelvin), temps[0]), temps[-1])
    channels = [float(np.interp(k, temps, [rgb[i] for _, rgb in _WHITE_POINTS])) for i in range(3)]
    return (channels[0], channels[1], channels[2])


@dataclass(frozen=True)
class RandomizationRanges:
    """How far each randomised value may stray from its nominal.

    Attributes:
        light_intensity: ``(low, high)`` factor on every light's diffuse and the ambient term.
        light_tilt_deg: largest tilt of the top light from straight down, degrees.
        color_temperature: ``(low, high)`` light colour temperature, kelvin.
        cube_size: ``(low, high)`` cube edge, metres.
        size_spread: relative spread of other objects' sizes (0.2 is +-20 %).
        item_spread: relative spread of the rubbish's and the tomatoes' sizes.
        shade_brightness: ``(low, high)`` factor on a named colour's RGB.
        shade_offset: largest offset added to each channel of a named colour.
        table_brightness, floor_brightness: ``(low, high)`` grey level of the table top and
            of the floor (then tinted warm by up to ``surface_tint`` per channel).
        surface_tint: largest reduction of green and blue relative to red (warm tints).
        camera_shift: largest shift of a world camera along each axis, metres.
        camera_turn_deg: largest turn of a world camera, degrees.
        fov_deg: largest change of any camera's vertical field of view, degrees.
        rgb_noise: ``(low, high)`` standard deviation of the Gaussian RGB noise, 8-bit levels.
        depth_noise: ``(low, high)`` relative depth noise (standard deviation / depth).
    """

    light_intensity: tuple[float, float] = (0.7, 1.3)
    light_tilt_deg: float = 20.0
    color_temperature: tuple[float, float] = (4000.0, 8000.0)
    cube_size: tuple[float, float] = (0.04, 0.06)
    size_spread: float = 0.2
    item_spread: float = 0.1
    shade_brightness: tuple[float, float] = (0.88, 1.08)
    shade_offset: float = 0.06
    table_brightness: tuple[float, float] = (0.40, 0.75)
    floor_brightness: tuple[float, float] = (0.15, 0.55)
    surface_tint: float = 0.2
    camera_shift: float = 0.03
    camera_turn_deg: float = 3.0
    fov_deg: float = 3.0
    rgb_noise: tuple[float, float] = (0.0, 4.0)
    depth_noise: tuple[float, float] = (0.0, 0.002)


DEFAULT_RANGES = RandomizationRanges()


class Randomizer:
    """Draws an episode's actual values around nominal ones.

    Args:
        rng: the episode's appearance generator; ``None`` gives the nominal world (every
            method returns its nominal input).
        ranges: how far values may stray.
    """

    def __init__(
        self, rng: np.random.Generator | None, ranges: RandomizationRanges = DEFAULT_RANGES
    ) -> None:
        self._rng = rng
        self.ranges = ranges
        self._cube: float | None = None

    @property
    def active(self) -> bool:
        """Whether values are randomised (a generator was given)."""
        return self._rng is not None

    def _uniform(self, low: float, high: float) -> float:
        assert self._rng is not None
        return float(self._rng.uniform(low, high))

    # --- sizes ----------------------------------------------------------------------------
    def scale(self, spread: float | None = None) -> float:
        """A size factor: 1 nominally, else uniform in ``1 +- spread``
        (default ``ranges.size_spread``)."""
        if self._rng is None:
            return 1.0
        s = self.ranges.size_spread if spread is None else spread
        return self._uniform(1.0 - s, 1.0 + s)

    def cube_size(self, nominal: float) -> float:
        """The episode's cube edge, metres: ``nominal`` nominally, else one draw in
        ``ranges.cube_size`` shared by every cube of the episode."""
        if self._rng is None:
            return nominal
        if self._cube is None:
            self._cube = self._uniform(*self.ranges.cube_size)
        return self._cube

    # --- colours --------------------------------------------------------------------------
    def rgb(self, color: str | RGB) -> RGB:
        """A shade of the named colour (or of an RGB triple) in ``[0, 1]``."""
        base = np.asarray(COLORS[color] if isinstance(color, str) else color, dtype=float)
        if self._rng is None:
            return (float(base[0]), float(base[1]), float(base[2]))
        r = self.ranges
        shade = base * self._uniform(*r.shade_brightness)
        shade = shade + self._rng.uniform(-r.shade_offset, r.shade_offset, 3)
        out = np.clip(shade, 0.0, 1.0)
        return (float(out[0]), float(out[1]), float(out[2]))

    def rgba(self, color: str | RGB, alpha: float = 1.0) -> tuple[float, float, float, float]:
        """:meth:`rgb` with opacity ``alpha``."""
        return (*self.rgb(color), float(alpha))

    def _surface(self, brightness: tuple[float, float]) -> RGB:
        v = self._uniform(*brightness)
        t = self.ranges.surface_tint
        g = 1.0 - self._uniform(0.0, t)
        b = g - self._uniform(0.0, t)
        return (v, v * g, v * max(b, 0.0))

    # --- the scene ------------------------------------------------------------------------
    def scene_look(self, nominal: scene.SceneLook = scene.NOMINAL_LOOK) -> scene.SceneLook:
        """The episode's lights, surfaces, cameras and sensor noise (``nominal`` unchanged
        when not randomising)."""
        if self._rng is None:
            return nominal
        r = self.ranges
        intensity = self._uniform(*r.light_intensity)
        tint = np.asarray(color_temperature_rgb(self._uniform(*r.color_temperature)))
        lights = tuple(self._light(light, intensity, tint) for light in nominal.lights)
        table = self._surface(r.table_brightness)
        floor = self._surface(r.floor_brightness)
        floor_dark = tuple(0.85 * c for c in floor)
        cameras = tuple(self._camera(c) for c in nominal.cameras)
        return replace(
            nominal,
            lights=lights,
            ambient=_triple(np.asarray(nominal.ambient) * intensity * tint),
            headlight=_triple(np.asarray(nominal.headlight) * intensity * tint),
            table_rgb=table,
            floor_rgb=(floor, _triple(np.asarray(floor_dark))),
            cameras=cameras,
            wrist_fovy=nominal.wrist_fovy + self._uniform(-r.fov_deg, r.fov_deg),
            rgb_noise=self._uniform(*r.rgb_noise),
            depth_noise=self._uniform(*r.depth_noise),
        )

    def _light(self, light: scene.Light, intensity: float, tint: np.ndarray) -> scene.Light:
        assert self._rng is not None
        direction = np.asarray(light.direction, dtype=float)
        direction /= np.linalg.norm(direction)
        # Tilt by up to light_tilt_deg about a random horizontal axis.
        tilt = math.radians(self._uniform(0.0, self.ranges.light_tilt_deg))
        azimuth = self._uniform(-math.pi, math.pi)
        axis = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        turned = _rotate(direction, axis, tilt)
        if turned[2] > -0.2:  # keep every light shining down onto the table
            turned = direction
        return replace(
            light,
            direction=_triple(turned),
            diffuse=_triple(np.asarray(light.diffuse) * intensity * tint),
        )

    def _camera(self, camera: scene.CameraPose) -> scene.CameraPose:
        assert self._rng is not None
        r = self.ranges
        shift = self._rng.uniform(-r.camera_shift, r.camera_shift, 3)
        axis = self._rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        turn = math.radians(self._uniform(-r.camera_turn_deg, r.camera_turn_deg))
        R = np.asarray(camera.rotation, dtype=float)
        turned = np.column_stack([_rotate(R[:, i], axis, turn) for i in range(3)])
        return replace(
            camera,
            position=_triple(np.asarray(camera.position) + shift),
            rotation=tuple(tuple(float(v) for v in row) for row in turned),  # type: ignore[arg-type]
            fovy=camera.fovy + self._uniform(-r.fov_deg, r.fov_deg),
        )


def _triple(v: np.ndarray) -> RGB:
    return (float(v[0]), float(v[1]), float(v[2]))


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``v`` turned by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.asarray(v * c + np.cross(axis, v) * s + axis * float(axis @ v) * (1.0 - c))


NOMINAL = Randomizer(None)
"""The nominal world: every value as the task describes it."""
