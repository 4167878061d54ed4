"""Where the glue nozzle points: its axis, and the tilt from straight down as a quaternion.

The nozzle is symmetric about its axis, so what a gluing demonstration teaches of the tool's
orientation is the direction of the axis, not the turn about it (which the arm's redundancy
chooses, and the inverse kinematics leaves free). The *pointing* of an orientation ``q`` (the
nozzle frame in the workpiece frame; its third axis ``a = R(q) e_z`` is the nozzle's) is the
shortest rotation that takes straight down, ``d = (0, 0, -1)``, onto ``a``:

.. math:: s = \\exp\\left(\\tfrac12 \\theta n\\right), \\qquad
          \\theta = \\arccos(d \\cdot a), \\quad
          n = \\frac{d \\times a}{\\lVert d \\times a \\rVert}

(the identity when the nozzle is vertical). A pose model learns ``s`` beside the tip position
(:func:`~apprentice.robot.learning.learn`), and :func:`axis_of` turns a reproduced ``s`` back
into the axis the inverse kinematics aims the nozzle along. Unit quaternions are ``(w, x, y, z)``
as in :mod:`dmpplus.quaternion`; numpy only, no MuJoCo.
"""

from __future__ import annotations

import numpy as np

from dmpplus import quaternion

__all__ = ["DOWN", "axis_of", "pointing", "rotate", "swing", "tilt"]

#: Straight down in the workpiece frame: the nozzle axis of a vertical nozzle.
DOWN = np.array([0.0, 0.0, -1.0])


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The vectors ``v`` (..., 3) rotated by the unit quaternions ``q`` (..., 4), (..., 3)."""
    q = np.asarray(q, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    v = np.broadcast_to(np.asarray(v, dtype=float), u.shape)
    # v + 2 w (u x v) + 2 u x (u x v)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def pointing(orientation: np.ndarray) -> np.ndarray:
    """The pointing ``s`` (n, 4) of nozzle orientations ``orientation`` (n, 4); module notes."""
    return swing(rotate(orientation, np.array([0.0, 0.0, 1.0])))


def swing(axis: np.ndarray) -> np.ndarray:
    """The shortest rotations (n, 4) that take straight down onto the axes ``axis`` (n, 3)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    n = np.cross(DOWN, axis)
    sin = np.linalg.norm(n, axis=-1, keepdims=True)
    angle = np.arctan2(sin, (axis * DOWN).sum(axis=-1, keepdims=True))
    safe = np.where(sin > 1e-12, sin, 1.0)
    return quaternion.exp(0.5 * angle * np.where(sin > 1e-12, n / safe, 0.0))


def axis_of(s: np.ndarray) -> np.ndarray:
    """The nozzle axes (..., 3), workpiece frame, of pointings ``s`` (..., 4)."""
    return rotate(np.asarray(s, dtype=float), DOWN)


def tilt(s: np.ndarray) -> np.ndarray:
    """The angle of each pointing's axis from straight down, rad, shape (...)."""
    return np.arccos(np.clip(axis_of(s) @ DOWN, -1.0, 1.0))
