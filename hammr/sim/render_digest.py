"""Digests of what a MuJoCo renderer draws and uploads, so that work is done only once.

:func:`scene_digest` says when a camera's scene is the same as at its last frame (the frame is
then reused); :func:`render_assets_digest` says when two models can share one renderer.
"""

from __future__ import annotations

import hashlib

import mujoco
import numpy as np

__all__ = ["render_assets_digest", "scene_digest"]


def _fields(struct: object) -> tuple[str, ...]:
    """The data fields of a MuJoCo struct binding, in a fixed order (found once per type)."""
    kind = type(struct)
    names = _FIELDS.get(kind)
    if names is None:
        names = tuple(
            sorted(
                name
                for name in dir(struct)
                if not name.startswith("_") and not callable(getattr(struct, name))
            )
        )
        _FIELDS[kind] = names
    return names


_FIELDS: dict[type, tuple[str, ...]] = {}

_SCENE_FIELDS = (
    "enabletransform",
    "translate",
    "rotate",
    "scale",
    "stereo",
    "framewidth",
    "framergb",
    "flags",
)


def scene_digest(scn: mujoco.MjvScene) -> bytes | None:
    """Digest of everything ``mjr_render`` draws from ``scn``: every field of each geom, light
    and camera it holds and the scene's own flags and transform; ``None`` (never the same)
    for a scene with skins or flexes, whose vertices are not digested.

    A struct's array fields have the type's fixed dtype and shape, so their bytes alone say
    their values; every other value is written as its ``repr`` and a separator."""
    if scn.nskin or scn.nflex:
        return None
    parts: list[bytes] = []
    for items, count in ((scn.geoms, scn.ngeom), (scn.lights, scn.nlight), (scn.camera, 2)):
        parts.append(count.to_bytes(4, "little"))
        if count == 0:
            continue
        names = _fields(items[0])
        parts.append(repr(names).encode())
        for i in range(count):
            item = items[i]
            for name in names:
                value = getattr(item, name)
                if isinstance(value, np.ndarray):
                    parts.append(value.tobytes())  # C order, as the array's contiguous copy
                else:
                    parts.append(repr(value).encode())
                    parts.append(b"\x00")
    digest = hashlib.blake2b(b"".join(parts), digest_size=20)
    for name in _SCENE_FIELDS:
        _digest_value(digest, getattr(scn, name))
    return digest.digest()


def _digest_value(digest: hashlib.blake2b, value: object) -> None:
    if isinstance(value, np.ndarray):
        digest.update(value.dtype.str.encode())
        digest.update(repr(value.shape).encode())
        digest.update(np.ascontiguousarray(value).tobytes())
    else:
        digest.update(repr(value).encode())
        digest.update(b"\x00")


def render_assets_digest(model: mujoco.MjModel) -> str:
    """Digest of what a renderer uploads for ``model`` (meshes, textures, height fields, skins,
    buffer sizes): two models with one digest can share a renderer."""
    digest = hashlib.sha256()
    sizes = (
        model.nmesh,
        model.ntex,
        model.nhfield,
        model.nskin,
        model.nflex,
        model.vis.global_.offwidth,
        model.vis.global_.offheight,
        model.vis.quality.offsamples,
        model.vis.quality.shadowsize,
    )
    digest.update(repr(sizes).encode())
    for name in (
        "mesh_vert",
        "mesh_face",
        "mesh_normal",
        "mesh_texcoord",
        "tex_data",
        "tex_width",
        "tex_height",
        "hfield_data",
    ):
        digest.update(np.ascontiguousarray(getattr(model, name)).tobytes())
    return digest.hexdigest()
