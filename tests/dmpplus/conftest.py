"""Demonstrations used across the dmpplus tests."""

import numpy as np
import pytest


def smooth_curve(n_samples: int = 201, duration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A 2-D curve that starts moving (non-zero initial velocity) and does not end at rest."""
    t = np.linspace(0.0, duration, n_samples)
    s = t / duration
    y = np.c_[np.sin(np.pi * s) + 0.3 * s, s**2 * np.cos(3 * s)]
    return t, y


@pytest.fixture
def curve():
    return smooth_curve()
