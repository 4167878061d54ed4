"""The two figurine outlines."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.robot.figurines import GLUE_HEIGHT_MM, HEAD_LENGTH_RATIO, PARTS, figurine


@pytest.mark.parametrize("name", ["figurine_one", "figurine_two"])
def test_outline_is_closed_and_evenly_sampled(name):
    f = figurine(name)
    np.testing.assert_allclose(f.points[0], f.points[-1], atol=1e-9)
    steps = np.linalg.norm(np.diff(f.points, axis=0), axis=1)
    assert steps.max() < 0.51
    assert [s.name for s in f.segments] == list(PARTS["outline"])
    for a, b in zip(f.segments, f.segments[1:], strict=False):
        assert a.stop == b.start  # junction samples are shared
    assert f.segments[-1].stop == len(f.points) - 1
    assert sum(s.length for s in f.segments) == pytest.approx(f.length)


def test_figurines_differ_only_in_the_head():
    one, two = figurine("figurine_one"), figurine("figurine_two")
    for part in ("body_right", "body_left"):
        a, b = one.segment(part), two.segment(part)
        np.testing.assert_allclose(
            one.points[a.start : a.stop + 1], two.points[b.start : b.stop + 1]
        )
    ratio = two.segment("head").length / one.segment("head").length
    assert ratio == pytest.approx(HEAD_LENGTH_RATIO, rel=0.01)


def test_parts():
    f = figurine("figurine_one")
    assert len(f.part("outline")) == 1
    assert len(f.part("body")) == 2
    head = f.path_3d("head")
    assert head.shape[1] == 3 and np.all(head[:, 2] == GLUE_HEIGHT_MM)
    with pytest.raises(ValueError, match="2 pieces"):
        f.path_3d("body")
    with pytest.raises(KeyError, match="unknown part"):
        f.part("tail")
    with pytest.raises(KeyError, match="unknown figurine"):
        figurine("figurine_three")


def test_deterministic():
    figurine.cache_clear()
    a = figurine("figurine_two").points.copy()
    figurine.cache_clear()
    np.testing.assert_array_equal(a, figurine("figurine_two").points)
