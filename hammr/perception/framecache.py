"""What every phrase asked of one camera frame shares, computed once per frame.

Grounding asks a frame for one phrase at a time (a benchmark, an agent that looks for one
object after another). The support plane, the robot's pixels, the frame's regions and its
light do not depend on the phrase, so :func:`memo` keeps them with the
:class:`~hammr.backend.Observation` they were computed from, weakly: they go when the
observation goes.

An observation is frozen, and its arrays are taken as its content. So that an observation
whose images were rewritten in place is recomputed rather than answered from the memo, every
entry also remembers a checksum of a sparse sample of the colour, depth and point images (one
value in about 400); a change that misses every sampled value is not seen, so change an
observation's content by making a new one (``dataclasses.replace``). Memoised values are
shared between callers: treat them as read-only.
"""

from __future__ import annotations

import threading
import weakref
import zlib
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Observation

__all__ = ["array_key", "clear", "memo"]

T = TypeVar("T")

_MAX_ENTRIES = 32  # per observation: more distinct keys than this start the memo afresh
_STRIDE = 397  # one sampled value in this many (a prime: no alignment with rows or channels)

_lock = threading.Lock()
_memo: weakref.WeakKeyDictionary[Observation, tuple[int, dict[Hashable, Any]]] = (
    weakref.WeakKeyDictionary()
)


def _sample(a: NDArray[Any]) -> bytes:
    flat = a.reshape(-1)
    return np.ascontiguousarray(flat[::_STRIDE]).tobytes()


def _checksum(obs: Observation) -> int:
    c = zlib.adler32(_sample(obs.rgb))
    c = zlib.adler32(_sample(obs.depth), c)
    c = zlib.adler32(_sample(obs.points), c)
    if obs.robot_mask is not None:
        c = zlib.adler32(array_key(obs.robot_mask)[2].to_bytes(4, "little"), c)
    return c


def array_key(a: NDArray[Any] | None) -> tuple[Any, ...]:
    """A hashable key of an array's whole content: ``(shape, dtype, checksum)``.

    Meant for small arrays and masks (a bool mask is packed to bits first); ``None`` -> ``()``.
    """
    if a is None:
        return ()
    arr = np.asarray(a)
    data = np.packbits(arr, axis=None) if arr.dtype == np.bool_ else np.ascontiguousarray(arr)
    return (arr.shape, arr.dtype.str, zlib.adler32(data.tobytes()))


def memo(observation: Observation, key: Hashable, compute: Callable[[], T]) -> T:
    """``compute()`` for ``(observation, key)``, computed once while ``observation`` lives.

    ``key`` must name the computation and every argument besides the observation (use
    :func:`array_key` for arrays). An exception from ``compute`` is not memoised.
    """
    check = _checksum(observation)
    with _lock:
        entry = _memo.get(observation)
        if entry is not None and entry[0] == check and key in entry[1]:
            return entry[1][key]
    value = compute()
    with _lock:
        entry = _memo.get(observation)
        if entry is None or entry[0] != check or len(entry[1]) >= _MAX_ENTRIES:
            entry = (check, {})
            _memo[observation] = entry
        entry[1][key] = value
    return value


def clear() -> None:
    """Forget everything memoised (for timing a frame's first call again)."""
    with _lock:
        _memo.clear()
