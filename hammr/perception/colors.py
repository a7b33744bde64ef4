"""CIELAB colour: conversion, the scene's lighting estimated from the scene, naming, matching.

Colour names are the vocabulary of :mod:`hammr.colors` (20 names and their nominal RGB). How a
material colour *looks* in an image depends on the light and the renderer, which hammr does not
know in advance; so no calibration is stored here. Instead :func:`estimate_lighting` fits, per
camera frame, a small model of the light to what that frame shows:

    pixel = encode(gain * material + offset)

with a per-channel ``gain`` (intensity and colour temperature), a neutral ``offset`` (ambient
light) and ``encode`` either the identity or the sRGB transfer curve (renderers differ). The
fit chooses the model under which the objects in view look most like colours of the vocabulary,
under weak priors (a neutral light of moderate intensity is the most likely) and one hard fact:
no surface in view (the support plane included) is brighter than white under that light. Names
are then taken under the fitted light; among near ties the colours the scene is known to hold
win (relative matching).

An object's colour is measured on its brightest pixels (its lit top face): per-pixel naming
fails under shading, so a region is summarised by the median CIELAB of its brightest 30 % of
pixels.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hammr.colors import COLOR_SYNONYMS, COLORS
from hammr.errors import InvalidInputError

__all__ = [
    "COLOR_SYNONYMS",
    "DEFAULT_LIGHTING",
    "Lighting",
    "color_distances",
    "estimate_lighting",
    "match_color",
    "name_color",
    "normalize_color_word",
    "plausible_lightings",
    "reference_lab",
    "region_lab",
    "srgb_encode",
    "srgb_to_lab",
]

_NAMES: tuple[str, ...] = tuple(COLORS)
_MATERIALS = np.array([COLORS[n] for n in _NAMES], dtype=np.float64)

_D65 = np.array([0.95047, 1.0, 1.08883])
_RGB_TO_XYZ = np.array(
    [
        [0.4124564, 0.3575761, 0.1804375],
        [0.2126729, 0.7151522, 0.0721750],
        [0.0193339, 0.1191920, 0.9503041],
    ]
)


def _families() -> dict[str, frozenset[str]]:
    """Each vocabulary colour's lightness family: the colours whose nominal RGB is a multiple
    of its own (maroon is a darker red), and for a grey the greys next to it in lightness
    (white - silver - gray - black)."""

    def direction(rgb: NDArray[np.float64]) -> tuple[float, ...]:
        top = float(rgb.max())
        if top <= 0.0 or float(rgb.max() - rgb.min()) < 1e-9:
            return (-1.0,)  # the greys, black among them
        return tuple(np.round(rgb / top, 6).tolist())

    dirs = {n: direction(m) for n, m in zip(_NAMES, _MATERIALS, strict=True)}
    greys = sorted((n for n in _NAMES if dirs[n] == (-1.0,)), key=lambda n: float(COLORS[n][0]))
    out = {}
    for n in _NAMES:
        if n in greys:
            k = greys.index(n)
            out[n] = frozenset(greys[max(0, k - 1) : k] + greys[k + 1 : k + 2])
        else:
            out[n] = frozenset(k for k in _NAMES if dirs[k] == dirs[n] and k != n)
    return out


_FAMILY = _families()
_GREYS = tuple(  # the vocabulary's neutral colours, darkest first
    sorted((n for n in _NAMES if float(np.ptp(COLORS[n])) < 1e-9), key=lambda n: COLORS[n][0])
)


def _lab_unchecked(c: NDArray[np.float64]) -> NDArray[np.float64]:
    return _lab_of_linear(np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4))


@lru_cache(maxsize=1)
def _linear_of_uint8() -> NDArray[np.float64]:
    """``(256,)`` linear light of every 8-bit sRGB value (the decoding above, tabulated)."""
    c = np.arange(256, dtype=np.float64) / 255.0
    return np.asarray(np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4))


def _lab_of_linear(lin: NDArray[np.float64]) -> NDArray[np.float64]:
    xyz = lin @ _RGB_TO_XYZ.T / _D65
    eps = 216.0 / 24389.0
    kappa = 24389.0 / 27.0
    f = np.where(xyz > eps, np.cbrt(xyz), (kappa * xyz + 16.0) / 116.0)
    L = 116.0 * f[..., 1] - 16.0
    a = 500.0 * (f[..., 0] - f[..., 1])
    b = 200.0 * (f[..., 1] - f[..., 2])
    return np.stack([L, a, b], axis=-1)


def _lab_to_srgb(lab: NDArray[np.float64]) -> NDArray[np.float64]:
    """sRGB in [0, 1] (clipped) of CIELAB colours ``(..., 3)``; the inverse of the above."""
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, fy - lab[..., 2] / 200.0], axis=-1)
    eps = 6.0 / 29.0
    xyz = np.where(f > eps, f**3, (f - 4.0 / 29.0) * 3.0 * eps**2) * _D65
    lin = np.clip(xyz @ np.linalg.inv(_RGB_TO_XYZ).T, 0.0, 1.0)
    return np.asarray(srgb_encode(lin), dtype=np.float64)


def _decode(c: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def srgb_to_lab(rgb: ArrayLike) -> NDArray[np.float64]:
    """CIELAB (D65) of sRGB colours ``(..., 3)``: uint8 in [0, 255] or floats in [0, 1].

    Returns ``(..., 3)`` with L* in [0, 100] and a*, b* signed (about -128..127).
    """
    arr = np.asarray(rgb)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidInputError("Colours must be an array of shape (..., 3).")
    if arr.dtype == np.uint8:
        return _lab_of_linear(_linear_of_uint8()[arr])
    c = arr.astype(np.float64)
    if not np.all(np.isfinite(c)) or c.min(initial=0.0) < 0.0 or c.max(initial=0.0) > 1.0:
        raise InvalidInputError("Float colours must be finite and lie in [0, 1].")
    return _lab_unchecked(c)


def srgb_encode(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The sRGB transfer curve: linear light ``(..., 3)`` (clipped to [0, 1]) to sRGB values in
    [0, 1], as gamma-correct renderers write pixels."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


@dataclass(frozen=True)
class Lighting:
    """How a scene renders material colours: ``encode(gain * material + offset)``.

    Attributes:
        gain: ``(r, g, b)`` per-channel gain (light intensity and colour).
        offset: neutral ambient added to every channel, in [0, 1].
        encoding: ``"linear"`` (the pixel is the lit value) or ``"srgb"`` (the lit value is
            taken as linear light and sRGB-encoded, as gamma-correct renderers do).
        l_weight: how much lightness differences count when naming (shading moves L* more
            than hue).

    The default is the plain vocabulary (white light, no ambient): what a frame is named under
    when nothing better was estimated.
    """

    gain: tuple[float, float, float] = (1.0, 1.0, 1.0)
    offset: float = 0.0
    encoding: Literal["linear", "srgb"] = "linear"
    l_weight: float = 0.6

    def rendered(self, material_rgb: ArrayLike) -> NDArray[np.float64]:
        """sRGB in [0, 1] that material colours ``(..., 3)`` in [0, 1] render as."""
        c = np.asarray(material_rgb, dtype=np.float64)
        lit = c * np.asarray(self.gain) + self.offset
        if self.encoding == "srgb":
            return srgb_encode(lit)
        return np.asarray(np.clip(lit, 0.0, 1.0), dtype=np.float64)


DEFAULT_LIGHTING = Lighting()


def normalize_color_word(word: str) -> str | None:
    """The canonical colour name of ``word`` (``"grey"`` -> ``"gray"``), or ``None``."""
    w = word.strip().lower()
    w = COLOR_SYNONYMS.get(w, w)
    return w if w in COLORS else None


def _check_name(name: str) -> str:
    key = normalize_color_word(name)
    if key is None:
        raise InvalidInputError(f"Unknown colour {name!r}; use one of: {', '.join(COLORS)}.")
    return key


def reference_lab(name: str, lighting: Lighting = DEFAULT_LIGHTING) -> NDArray[np.float64]:
    """``(3,)`` CIELAB of colour ``name`` as rendered under ``lighting``."""
    return _lab_unchecked(lighting.rendered(COLORS[_check_name(name)]))


def _reference_table(lighting: Lighting) -> NDArray[np.float64]:
    return _lab_unchecked(lighting.rendered(_MATERIALS))


def color_distances(lab: ArrayLike, *, lighting: Lighting = DEFAULT_LIGHTING) -> dict[str, float]:
    """Weighted CIELAB distance from ``lab (3,)`` to every vocabulary colour under ``lighting``."""
    x = np.asarray(lab, dtype=np.float64)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise InvalidInputError("lab must be a finite (3,) CIELAB triple.")
    w = np.array([lighting.l_weight, 1.0, 1.0])
    d = np.sqrt((((x - _reference_table(lighting)) * w) ** 2).sum(axis=1))
    return {n: float(v) for n, v in zip(_NAMES, d, strict=True)}


def name_color(
    lab: ArrayLike,
    *,
    lighting: Lighting = DEFAULT_LIGHTING,
    prefer: Collection[str] = (),
    ambiguity: float = 6.0,
) -> tuple[str, float]:
    """Nearest vocabulary colour to ``lab (3,)`` under ``lighting``: ``(name, distance)``.

    ``prefer`` names the colours the scene is known to hold: one of them within ``ambiguity``
    of the nearest wins the near tie.
    """
    return _named(color_distances(lab, lighting=lighting), prefer, ambiguity)


def region_lab(
    rgb: NDArray[np.uint8], mask: NDArray[np.bool_], *, bright_fraction: float = 0.3
) -> NDArray[np.float64]:
    """Median CIELAB of the brightest ``bright_fraction`` of the pixels under ``mask``.

    Raises :class:`InvalidInputError` when the mask is empty or shapes disagree.
    """
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InvalidInputError("rgb must be an (H, W, 3) uint8 image.")
    if mask.shape != rgb.shape[:2]:
        raise InvalidInputError("mask must have the image's (H, W) shape.")
    if not 0.0 < bright_fraction <= 1.0:
        raise InvalidInputError("bright_fraction must lie in (0, 1].")
    pixels = rgb[mask]
    if pixels.shape[0] == 0:
        raise InvalidInputError("mask selects no pixels; a colour needs at least one.")
    lab = srgb_to_lab(pixels)
    k = max(1, int(np.ceil(bright_fraction * lab.shape[0])))
    idx = np.argpartition(-lab[:, 0], k - 1)[:k] if k < lab.shape[0] else np.arange(lab.shape[0])
    return np.asarray(np.median(lab[idx], axis=0), dtype=np.float64)


# -- the lighting fit ---------------------------------------------------------------------------

_TEMPERATURES = np.linspace(-0.6, 0.6, 9)  # log(R/G) = -log(B/G) of the light's colour
_INTENSITIES = np.geomspace(0.25, 1.4, 11)
_OFFSETS = np.array([0.0, 0.03, 0.07, 0.12, 0.19, 0.27])
_ENCODINGS: tuple[Literal["linear", "srgb"], ...] = ("linear", "srgb")
_COST_CAP = 22.0  # an object that fits no colour (the table, an unnamed look) costs at most this
_TINT_FREE, _TINT_WEIGHT, _TINT_CAP = 12.0, 0.3, 8.0  # a surface's chroma: free, per unit, most
_PRESENT_CAP = 12.0  # a colour known to be present that no object in view shows costs this


@lru_cache(maxsize=1)
def _hypotheses() -> tuple[list[Lighting], NDArray[np.float64], NDArray[np.float64], NDArray]:
    """Every candidate light, the vocabulary's LAB under each, white's and black's L*."""
    lights: list[Lighting] = []
    for enc in _ENCODINGS:
        for t in _TEMPERATURES:
            for k in _INTENSITIES:
                for o in _OFFSETS:
                    gain = (float(k * np.exp(t)), float(k), float(k * np.exp(-t)))
                    lights.append(Lighting(gain=gain, offset=float(o), encoding=enc))
    gains = np.array([h.gain for h in lights])[:, None, :]
    offs = np.array([h.offset for h in lights])[:, None, None]
    lit = _MATERIALS[None] * gains + offs
    srgb = np.array([h.encoding == "srgb" for h in lights])
    rendered = np.where(srgb[:, None, None], srgb_encode(lit), np.clip(lit, 0.0, 1.0))
    labs = _lab_unchecked(rendered)
    # priors: exposure puts white bright but unclipped (L* about 85), the light is near
    # neutral, the ambient weak; in LAB-distance units, weak beside a fit to several objects
    l_white = labs[:, _NAMES.index("white"), 0]
    l_black = labs[:, _NAMES.index("black"), 0]
    temp = np.log(gains[:, 0, 0] / gains[:, 0, 1])
    prior = (
        1.0 * ((l_white - 85.0) / 15.0) ** 2
        + 40.0 * temp**2
        + 0.3 * l_black
        + 30.0 * np.maximum(gains[:, 0, :].max(axis=1) + offs[:, 0, 0] - 1.05, 0.0)
        + np.where(srgb, 1.0, 0.0)
    )
    return lights, labs, prior, np.array([_NAMES.index("white"), _NAMES.index("black")])


def _surface_tint(surfaces: Sequence[ArrayLike]) -> NDArray[np.float64] | float:
    """Per light hypothesis, how strongly coloured the surfaces' material would have to be.

    Tables, floors and walls are mostly greys and muted tints: a light under which the support
    plane's material comes out saturated is less likely. ``(H,)``, or 0 without surfaces.
    """
    surf = np.array([np.asarray(x, np.float64) for x in surfaces]).reshape(-1, 3)
    surf = surf[np.all(np.isfinite(surf), axis=1)]
    if surf.shape[0] == 0:
        return 0.0
    lights, _, _, _ = _hypotheses()
    gains = np.array([h.gain for h in lights])[:, None, :]
    offs = np.array([h.offset for h in lights])[:, None, None]
    srgb = np.array([h.encoding == "srgb" for h in lights])[:, None, None]
    pix = _lab_to_srgb(surf)[None]
    lit = np.where(srgb, _decode(pix), pix)
    material = np.clip((lit - offs) / gains, 0.0, 1.0)
    lab = _lab_unchecked(material)
    chroma = np.hypot(lab[..., 1], lab[..., 2])
    return np.asarray(
        np.minimum(_TINT_WEIGHT * np.maximum(chroma - _TINT_FREE, 0.0), _TINT_CAP).sum(axis=1)
    )


def _weighted_distances(
    objs: NDArray[np.float64], labs: NDArray[np.float64], w: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(H, N, C)`` distances ``|(objs[n] - labs[h, c]) * w|`` of ``objs (N, 3)`` to
    ``labs (H, C, 3)``, summed channel by channel (no ``(H, N, C, 3)`` temporary; the same
    values as summing the squares over the last axis)."""
    sq = np.zeros((labs.shape[0], objs.shape[0], labs.shape[1]))
    for ch in range(3):
        d = objs[None, :, ch, None] - labs[:, None, :, ch]
        d *= w[ch]
        d *= d
        sq += d
    return np.sqrt(sq, out=sq)


def estimate_lighting(
    object_labs: Sequence[ArrayLike],
    *,
    surfaces: Sequence[ArrayLike] = (),
    prefer: Collection[str] = (),
) -> Lighting:
    """The light under which ``object_labs`` (CIELAB of the objects in view) look most like
    vocabulary colours (see the module docstring).

    ``surfaces`` are CIELAB colours of other surfaces in view (the support plane) that must
    not be brighter than white under the light; ``prefer`` names the colours the scene is
    known to hold, a name once for each object of that colour (``["violet"] * 4``): a light
    pays for each such object that no object in view looks like (at most
    :data:`_PRESENT_CAP` each, so colours out of this frame's view cannot bend the light far).
    With no object, returns :data:`DEFAULT_LIGHTING`.
    """
    return plausible_lightings(object_labs, surfaces=surfaces, prefer=prefer, margin=0.0)[0]


def plausible_lightings(
    object_labs: Sequence[ArrayLike],
    *,
    surfaces: Sequence[ArrayLike] = (),
    prefer: Collection[str] = (),
    margin: float = 3.0,
    limit: int = 12,
) -> tuple[Lighting, ...]:
    """The lights the view cannot tell apart: the best fit (:func:`estimate_lighting`, same
    arguments) first, then, nearest first, up to ``limit - 1`` others whose cost (in the
    fit's weighted CIELAB units) is within ``margin`` of the best.

    Lightness is what a frame tells least well: a navy block under a neutral light and a blue
    one under a dim warm light can look the same, and with nothing of known lightness in view
    both lights fit about as well. A name that holds under every plausible light is certain;
    one that changes between them is a guess (see ``alternatives`` in :func:`match_color`).
    """
    if margin < 0.0 or limit < 1:
        raise InvalidInputError("margin must be >= 0 and limit >= 1.")
    objs = np.array([np.asarray(x, dtype=np.float64) for x in object_labs]).reshape(-1, 3)
    objs = objs[np.all(np.isfinite(objs), axis=1)]
    if objs.shape[0] == 0:
        return (DEFAULT_LIGHTING,)
    lights, total = _fit_costs(objs, surfaces, prefer)
    order = np.argsort(total, kind="stable")[:limit]
    best = float(total[order[0]])
    return tuple(lights[int(h)] for h in order if float(total[h]) <= best + margin)


def _fit_costs(
    objs: NDArray[np.float64], surfaces: Sequence[ArrayLike], prefer: Collection[str]
) -> tuple[list[Lighting], NDArray[np.float64]]:
    """Every candidate light and its total cost ``(H,)`` for the objects ``objs (N, 3)``."""
    lights, labs, prior, (white, black) = _hypotheses()
    w = np.array([0.6, 1.0, 1.0])
    dist = _weighted_distances(objs, labs, w)  # (H, N, 20)
    best = dist.min(axis=2)  # (H, N)
    cost = np.minimum(best, _COST_CAP).sum(axis=1)
    counts = Counter(normalize_color_word(p) for p in prefer)
    for name, count in counts.items():
        if name is None:
            continue
        # the objects known to be of this colour should be seen as it (the nearest ones)
        k = min(count, objs.shape[0])
        near = np.sort(dist[:, :, _NAMES.index(name)], axis=1)[:, :k]  # (H, k)
        cost = cost + np.minimum(near, _PRESENT_CAP).sum(axis=1)
    seen = np.concatenate(
        [objs, np.array([np.asarray(s, np.float64) for s in surfaces]).reshape(-1, 3)]
    )
    tint = _surface_tint(surfaces)
    l_white = labs[:, white, 0][:, None]
    l_black = labs[:, black, 0][:, None]
    brighter = np.maximum(seen[None, :, 0] - l_white - 2.0, 0.0).max(axis=1)
    darker = np.maximum(l_black - seen[None, :, 0] - 2.0, 0.0).max(axis=1)
    return lights, np.asarray(cost + prior + tint + 2.0 * brighter + 2.0 * darker)


def _named(dist: dict[str, float], prefer: Collection[str], ambiguity: float) -> tuple[str, float]:
    name = min(dist, key=dist.__getitem__)
    if prefer and name not in prefer:
        options = [p for p in prefer if p in dist and dist[p] - dist[name] <= ambiguity]
        if options:
            name = min(options, key=dist.__getitem__)
    return name, dist[name]


def match_color(
    color: str,
    labs: Sequence[ArrayLike],
    *,
    tolerance: float = 8.0,
    ambiguity: float = 6.0,
    max_distance: float = 45.0,
    lighting: Lighting = DEFAULT_LIGHTING,
    prefer: Collection[str] = (),
    alternatives: Sequence[Lighting] = (),
) -> list[tuple[int, float]]:
    """Which of the scene's objects (their ``labs``) carry the prompt's ``color``.

    Objects that look alike (within ``tolerance`` of one another, weighted CIELAB) are one
    group and share one name, that of their mean look under ``lighting``. ``prefer`` names
    the colours the scene is known to hold (the task's own), a name once per object of it.
    A known colour with fewer objects named after it than that claims the nearest other
    groups (see :func:`_claim_known`): a near tie (within ``ambiguity``), then, since
    lightness is the least reliable cue across lights, renderers and textures, a group of
    its lightness family (a red seen as maroon, a white as silver; :data:`_FAMILY`), then
    one of its hue (a textured green seen as teal; within :data:`_HUE_WINDOW`, and nearer
    its hue than any other colour's). The objects named ``color`` match. When none is, the
    answer depends on what is known:

    * ``color`` is known to be present (in ``prefer``) or nothing is known (``prefer``
      empty): the object nearest to ``color`` matches if it is ambiguous between its nearest
      colour and ``color`` (no more than ``ambiguity`` farther from ``color``, within
      ``max_distance``, and not named after another colour known to be present), with its
      whole group: a light may shift a colour towards a neighbour (a dim white
      towards silver), and shifts all objects of that colour alike;
    * other colours are known to be present and ``color`` is not one of them: only objects
      named ``color`` match, so a near colour (a maroon block asked for as red) is not taken
      for an absent one.

    ``alternatives`` are other lights the view fits about as well as ``lighting``
    (:func:`plausible_lightings`). A colour the scene is not known to hold (other colours
    being known) is answered only by objects named ``color`` under each of them too: where
    the light cannot tell a navy block from a blue one, the block answers neither colour
    (another camera, which sees the scene's light better, may).

    A clearly different colour (a red block asked for as maroon) never matches.

    Returns:
        ``(index, distance to color)`` pairs, nearest first; empty when no object matches
        (a group claimed through its lightness family or hue is far from ``color``, so it
        ranks below a match by name).
    """
    key = _check_name(color)
    counts = Counter(k for k in (normalize_color_word(p) for p in prefer) if k is not None)
    known = set(counts)
    arr = np.array([np.asarray(x, dtype=np.float64) for x in labs]).reshape(-1, 3)
    if arr.shape[0] == 0:
        return []
    w = np.array([lighting.l_weight, 1.0, 1.0])
    groups = _alike_groups(arr * w, tolerance)
    dists = [color_distances(x, lighting=lighting) for x in arr]
    named = _scene_names(arr, groups, counts, lighting, ambiguity)
    exact = [(i, d[key]) for i, d in enumerate(dists) if named[i] == key]
    if known and key not in known:
        for alt in alternatives:  # an unknown colour must hold under every plausible light
            if exact:
                alt_named = _scene_names(arr, groups, counts, alt, ambiguity)
                exact = [(i, d) for i, d in exact if alt_named[i] == key]
        return sorted(exact, key=lambda t: t[1])
    if exact:
        return sorted(exact, key=lambda t: t[1])
    free = [i for i in range(len(dists)) if named[i] not in known]
    if not free:
        return []
    best = min(free, key=lambda i: dists[i][key])
    own = min(dists[best].values())
    if dists[best][key] > max_distance or dists[best][key] - own > ambiguity:
        return []
    alike = [(i, dists[i][key]) for i, g in enumerate(groups) if g == groups[best]]
    return sorted(alike, key=lambda t: t[1])


def _scene_names(
    arr: NDArray[np.float64],
    groups: list[int],
    counts: Counter[str],
    lighting: Lighting,
    ambiguity: float,
) -> list[str]:
    """The name of each object (rows of ``arr``, CIELAB) under ``lighting``: objects that look
    alike (one of ``groups``) share that of their mean look, and known colours
    (``counts``) claim the groups that stand for them (:func:`_claim_known`)."""
    named = [""] * arr.shape[0]
    gdist: dict[int, dict[str, float]] = {}
    for g in set(groups):
        members = [i for i, gi in enumerate(groups) if gi == g]
        gdist[g] = color_distances(arr[members].mean(axis=0), lighting=lighting)
        name = min(gdist[g], key=gdist[g].__getitem__)
        for i in members:
            named[i] = name
    _claim_known(named, groups, gdist, counts, arr, lighting, ambiguity)
    return named


def _claim_known(
    named: list[str],
    groups: list[int],
    gdist: dict[int, dict[str, float]],
    counts: Counter[str],
    arr: NDArray[np.float64],
    lighting: Lighting,
    ambiguity: float,
) -> None:
    """Rename, in place, groups that stand for colours known to be present but seen as another.

    For each known colour ``k`` with fewer objects named after it than ``counts[k]``, the
    free group (named after no known colour) nearest to it is renamed ``k`` while objects are
    missing, first among near ties (within ``ambiguity`` of its own name; the closest tie
    first: a grey between silver and gray before a white a little farther), then among groups
    of ``k``'s lightness family, then among groups of ``k``'s hue; these two only where the
    group fits its own name loosely (farther than :data:`_WELL_NAMED`: a clear lime block is
    lime, also where the green one is out of view).
    """

    def loose(i: int) -> bool:  # its look fits its own name only loosely
        return gdist[groups[i]][named[i]] > _WELL_NAMED

    def gap(k: str, i: int) -> float:  # how much farther k is than its own name
        return gdist[groups[i]][k] - gdist[groups[i]][named[i]]

    def far(k: str, i: int) -> float:
        return gdist[groups[i]][k]

    rules = (  # (which groups may stand for k, which of them does: the least)
        (lambda k, i: gap(k, i) <= ambiguity, gap),
        (lambda k, i: named[i] in _FAMILY[k] and loose(i), far),
        (lambda k, i: loose(i) and i in _same_hue(arr, k, [i], lighting), far),
    )
    for k in sorted(counts):
        for rule, order in rules:
            need = counts[k] - named.count(k)
            while need > 0:
                free = [i for i in range(len(named)) if named[i] not in counts and rule(k, i)]
                if not free:
                    break
                best = min(free, key=lambda i: order(k, i))
                for i, g in enumerate(groups):
                    if g == groups[best]:
                        named[i] = k
                        need -= 1


_WELL_NAMED = 8.0  # a look this near its colour is that colour, whatever else is known
_HUE_WINDOW = 15.0  # degrees: how far an object's hue may stray from its colour's nominal one
_MIN_CHROMA = 12.0  # below this chroma a look has no reliable hue


def _hue(lab: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(np.degrees(np.arctan2(lab[..., 2], lab[..., 1])) % 360.0)


def _same_hue(
    arr: NDArray[np.float64], key: str, candidates: list[int], lighting: Lighting
) -> list[int]:
    """Those of ``candidates`` (rows of ``arr``, CIELAB) whose hue is that of colour ``key``
    under ``lighting``: coloured (at least :data:`_MIN_CHROMA` off the light's own greys, so a
    grey block under a warm light has no hue), nearer to ``key``'s hue (or its lightness
    family's) than to any other chromatic vocabulary colour's, and within
    :data:`_HUE_WINDOW`. Empty for a grey ``key``."""
    table = _reference_table(lighting)
    chroma = np.hypot(table[:, 1], table[:, 2])
    chromatic = [i for i, c in enumerate(chroma) if c >= _MIN_CHROMA]
    own = {key, *_FAMILY[key]}
    if _NAMES.index(key) not in chromatic:
        return []
    hues = _hue(table)
    neutral = table[[_NAMES.index(n) for n in _GREYS]]  # the light's grey axis, darkest first
    out = []
    for i in candidates:
        # chroma off the light's own greys: under a warm light a grey block looks orange-ish
        na = np.interp(arr[i, 0], neutral[:, 0], neutral[:, 1])
        nb = np.interp(arr[i, 0], neutral[:, 0], neutral[:, 2])
        if float(np.hypot(arr[i, 1] - na, arr[i, 2] - nb)) < _MIN_CHROMA:
            continue
        gap = np.abs((hues[chromatic] - float(_hue(arr[i])) + 180.0) % 360.0 - 180.0)
        nearest = _NAMES[chromatic[int(np.argmin(gap))]]
        if nearest in own and float(gap.min()) <= _HUE_WINDOW:
            out.append(i)
    return out


def _alike_groups(x: NDArray[np.float64], tolerance: float) -> list[int]:
    """Group label per row of ``x`` (weighted CIELAB): rows within ``tolerance`` of one
    another, directly or through others of the group, share a group."""
    n = x.shape[0]
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    d = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(axis=-1))
    for i, j in zip(*np.nonzero(np.triu(d <= tolerance, k=1)), strict=True):
        parent[root(int(i))] = root(int(j))
    return [root(i) for i in range(n)]
