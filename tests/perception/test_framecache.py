"""The per-frame memo: computed once per observation, recomputed when the content changes."""

from __future__ import annotations

import gc
from dataclasses import replace

import numpy as np
import pytest
from synthetic import ABOVE, TABLE, Box, Scene, render

from hammr.colors import COLORS
from hammr.perception import framecache
from hammr.perception.framecache import array_key, memo


@pytest.fixture(scope="module")
def obs():  # type: ignore[no-untyped-def]
    scene = Scene([TABLE, Box((0.45, 0.0, 0.025), (0.05, 0.05, 0.05), COLORS["red"])])
    return render(scene, ABOVE)


def test_memo_computes_once_per_observation_and_key(obs) -> None:  # type: ignore[no-untyped-def]
    calls: list[str] = []

    def compute(tag: str):  # type: ignore[no-untyped-def]
        def run() -> str:
            calls.append(tag)
            return tag

        return run

    framecache.clear()
    assert memo(obs, ("a",), compute("a")) == "a"
    assert memo(obs, ("a",), compute("again")) == "a"
    assert memo(obs, ("b",), compute("b")) == "b"
    other = replace(obs)  # a new observation of the same frame: its own memo
    assert memo(other, ("a",), compute("other")) == "other"
    assert calls == ["a", "b", "other"]


def test_memo_recomputes_after_the_images_change_in_place(obs) -> None:  # type: ignore[no-untyped-def]
    o = replace(obs, rgb=obs.rgb.copy())
    assert memo(o, ("k",), lambda: 1) == 1
    o.rgb[...] = 255 - o.rgb  # every sampled value changes
    assert memo(o, ("k",), lambda: 2) == 2


def test_a_failed_computation_is_not_kept(obs) -> None:  # type: ignore[no-untyped-def]
    def fail() -> int:
        raise RuntimeError("no")

    with pytest.raises(RuntimeError):
        memo(obs, ("fails",), fail)
    assert memo(obs, ("fails",), lambda: 3) == 3


def test_entries_go_with_their_observation(obs) -> None:  # type: ignore[no-untyped-def]
    framecache.clear()
    o = replace(obs)
    memo(o, ("x",), lambda: np.zeros(10))
    assert len(framecache._memo) == 1
    del o
    gc.collect()
    assert len(framecache._memo) == 0


def test_array_key_follows_content() -> None:
    a = np.zeros((4, 5), dtype=bool)
    b = a.copy()
    assert array_key(a) == array_key(b)
    b[2, 3] = True
    assert array_key(a) != array_key(b)
    assert array_key(a) != array_key(a.astype(np.uint8))
    assert array_key(None) == ()
