"""Demonstrations used across the dmpplus tests."""

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).with_name("data")


def smooth_curve(n_samples: int = 201, duration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A 2-D curve that starts moving (non-zero initial velocity) and does not end at rest."""
    t = np.linspace(0.0, duration, n_samples)
    s = t / duration
    y = np.c_[np.sin(np.pi * s) + 0.3 * s, s**2 * np.cos(3 * s)]
    return t, y


@pytest.fixture
def curve():
    return smooth_curve()


@dataclass(frozen=True)
class Stroke:
    """One handwritten character as a demonstration: times (P,) s and positions (P, 2) m."""

    key: str
    t: np.ndarray
    y: np.ndarray


@cache
def handwriting(rate_hz: float = 100.0, size: float = 0.01) -> tuple[Stroke, ...]:
    """The 179 single-stroke UJI characters of ``data/handwriting.json`` (see its README)."""
    data = json.loads((DATA / "handwriting.json").read_text())
    out = []
    for c in data["characters"]:
        xy = np.asarray(c["points"], dtype=float) * [1.0, -1.0]  # tablet y grows downwards
        lo = xy.min(axis=0)
        y = (xy - lo) * (size / float((xy.max(axis=0) - lo).max()))
        out.append(Stroke(c["key"], np.arange(len(y)) / rate_hz, y))
    return tuple(out)
