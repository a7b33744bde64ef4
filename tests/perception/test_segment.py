"""Regions from depth: occluding edges mark the farther pixel; 4-connected parts, biggest first."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.perception.segment import depth_edges, label_regions


def test_depth_edges_mark_the_farther_side_and_take_nan_as_no_hit() -> None:
    depth = np.full((6, 8), 1.0, dtype=np.float32)
    depth[2:4, 3:5] = 0.9  # a near block in front of a wall
    depth[0, 0] = np.nan
    edges = depth_edges(depth, 0.05)
    assert not edges[2:4, 3:5].any()  # the occluding block keeps its outline
    assert edges[1, 3] and edges[4, 4] and edges[2, 2] and edges[3, 5]
    assert edges[0, 1] and edges[1, 0]  # beside the no-hit pixel (0 m), the farther side
    with pytest.raises(InvalidInputError):
        depth_edges(depth, 0.0)
    with pytest.raises(InvalidInputError):
        depth_edges(depth[None], 0.01)


def test_regions_are_labelled_in_the_whole_image_with_their_boxes() -> None:
    mask = np.zeros((40, 60), dtype=bool)
    mask[10:20, 30:45] = True  # 150 pixels
    mask[25:30, 5:9] = True  # 20 pixels
    mask[35, 50] = True  # 1 pixel: too small
    labels, kept = label_regions(mask, min_pixels=10)
    assert labels.shape == mask.shape and labels.dtype == np.int32
    assert [box for _, box in kept] == [(30, 10, 45, 20), (5, 25, 9, 30)]
    for lab, (x0, y0, x1, y1) in kept:
        assert (labels == lab).sum() == (x1 - x0) * (y1 - y0)
        assert (labels[y0:y1, x0:x1] == lab).all()
    assert labels[35, 50] > 0 and all(labels[35, 50] != lab for lab, _ in kept)
    assert (labels[~mask] == 0).all()
    empty, none = label_regions(np.zeros((5, 5), dtype=bool))
    assert none == [] and not empty.any()
    diagonal = np.eye(4, dtype=bool)  # 4-connected: the diagonal pixels are apart
    assert len(label_regions(diagonal, min_pixels=1)[1]) == 4
