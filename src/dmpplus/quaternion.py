"""Unit quaternions ``(w, x, y, z)``: product, conjugate and the logarithmic and exponential maps.

The maps are those of Ude, Nemec, Petrič and Morimoto [1]_, eqs. (19)-(20):

.. math::

    \\log q = \\begin{cases} \\arccos(w)\\, \\dfrac{v}{\\lVert v \\rVert} & v \\ne 0 \\\\
                              0 & v = 0 \\end{cases}, \\qquad
    \\exp r = \\begin{cases} \\left(\\cos \\lVert r \\rVert,\\;
                              \\sin \\lVert r \\rVert \\dfrac{r}{\\lVert r \\rVert}\\right)
                              & r \\ne 0 \\\\ (1, 0, 0, 0) & r = 0 \\end{cases}

for ``q = (w, v)``. ``log`` maps the unit sphere less the point ``-1`` onto the open ball of radius
``pi`` and ``exp`` is its inverse there, so ``exp(log(q)) == q`` for every unit ``q != -1``,
including those with ``w < 0``: ``q`` and ``-q`` (the same rotation) have different logarithms.
A rotation by ``theta`` about the unit axis ``n`` is ``exp(theta n / 2)``.

Every function works on one quaternion (4,) or on an array of them (..., 4).

References
----------
.. [1] A. Ude, B. Nemec, T. Petrič, J. Morimoto, "Orientation in Cartesian space dynamic
   movement primitives", ICRA 2014, 2997-3004.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["conjugate", "continuous", "exp", "log", "multiply", "normalize"]

#: Largest deviation of a quaternion's norm from 1 that :func:`normalize` accepts.
NORM_TOLERANCE = 1e-3

#: Below this norm of the vector part, the maps use their series (``sin(a) / a -> 1``).
_SMALL = 1e-12

FloatArray = NDArray[np.float64]


def multiply(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a * b``, shape (..., 4) (broadcast)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def conjugate(q: ArrayLike) -> FloatArray:
    """``(w, -x, -y, -z)``, the inverse of a unit quaternion, shape (..., 4)."""
    out = np.array(q, dtype=float)
    out[..., 1:] *= -1.0
    return out


def log(q: ArrayLike) -> FloatArray:
    """Logarithmic map of unit quaternions, shape (..., 3); see the module notes.

    Examples
    --------
    >>> import numpy as np
    >>> q = exp([0.0, 0.0, np.pi / 4])  # a quarter turn about z
    >>> np.round(q, 4).tolist()
    [0.7071, 0.0, 0.0, 0.7071]
    >>> np.round(log(q) * 2, 4).tolist()  # the rotation vector: angle times axis
    [0.0, 0.0, 1.5708]
    """
    q = np.asarray(q, dtype=float)
    w = np.clip(q[..., 0], -1.0, 1.0)
    v = q[..., 1:]
    norm = np.linalg.norm(v, axis=-1)
    # arccos(w) / |v| with |v| = sin(arccos(w)); arctan2 keeps it accurate near w = +-1
    angle = np.arctan2(norm, w)
    big = norm > _SMALL
    # where |v| ~ 0, |w| ~ 1 and the series of arctan2(n, w) / n is 1 / w
    scale = np.where(big, angle / np.where(big, norm, 1.0), 1.0 / np.where(big, 1.0, w))
    return v * scale[..., None]


def exp(r: ArrayLike) -> FloatArray:
    """Exponential map of rotation vectors (..., 3) onto unit quaternions, shape (..., 4)."""
    r = np.asarray(r, dtype=float)
    angle = np.linalg.norm(r, axis=-1)
    big = angle > _SMALL
    sinc = np.where(big, np.sin(angle) / np.where(big, angle, 1.0), 1.0)
    return np.concatenate([np.cos(angle)[..., None], r * sinc[..., None]], axis=-1)


def normalize(q: ArrayLike, name: str = "q") -> FloatArray:
    """Check that ``q`` (n, 4) holds finite quaternions of norm 1 and return them normalised.

    Raises
    ------
    ValueError
        Naming the first quaternion whose norm is off by more than :data:`NORM_TOLERANCE`.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"{name} must have shape (n_samples, 4) (w, x, y, z), got {q.shape}")
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(~(np.abs(norm - 1.0) <= NORM_TOLERANCE))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name} must hold unit quaternions (w, x, y, z): {name}[{i}] has norm {norm[i]:.6g}"
        )
    unit: FloatArray = q / norm[:, None]
    return unit


def continuous(q: FloatArray, reference: FloatArray | None = None) -> FloatArray:
    """Flip signs so that consecutive quaternions (n, 4) lie in the same hemisphere.

    ``q`` and ``-q`` are the same rotation; a recording may switch between them. The first
    quaternion keeps its sign, or takes the one nearer ``reference`` (4,) when given.
    """
    q = np.array(q, dtype=float)
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[False], dots < 0.0])
    if reference is not None and float(q[0] @ reference) < 0.0:
        flips[0] = True
    sign = np.where(np.logical_xor.accumulate(flips), -1.0, 1.0)
    return q * sign[:, None]
