"""Glue deposition along an executed path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.robot.glue import DOT_VOLUME_ML, deposit


def _line(n=101):
    x = np.linspace(0, 100, n)
    return np.column_stack([x, np.zeros(n), np.full(n, 3.0)])


def test_continuous_bead_follows_the_open_valve():
    path = _line()
    valve = np.ones(101, dtype=bool)
    valve[40:60] = False
    glue = deposit(path, valve, "continuous")
    assert len(glue.beads) == 2
    assert glue.length_mm == pytest.approx(39 + 40)
    assert glue.volume_ml > 0
    assert glue.beads[0].shape[1] == 2  # on the surface


@settings(max_examples=20, deadline=None)
@given(spacing=st.floats(1.0, 30.0))
def test_point_glue_spacing(spacing):
    glue = deposit(_line(), np.ones(101, dtype=bool), "point", spacing_mm=spacing)
    assert len(glue.dots) == int(np.floor(100 / spacing + 1e-9)) + 1
    np.testing.assert_allclose(np.diff(glue.dots[:, 0]), spacing, atol=1e-9)
    assert glue.volume_ml == pytest.approx(len(glue.dots) * DOT_VOLUME_ML)


def test_errors():
    with pytest.raises(ValueError, match="spacing_mm"):
        deposit(_line(), np.ones(101, dtype=bool), "point")
    with pytest.raises(ValueError, match="glue_type"):
        deposit(_line(), np.ones(101, dtype=bool), "spray")
    with pytest.raises(ValueError, match="valve_open"):
        deposit(_line(), np.ones(5, dtype=bool), "continuous")
    assert deposit(_line(), np.zeros(101, dtype=bool), "continuous").volume_ml == 0
