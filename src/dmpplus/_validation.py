"""Checks shared by every formulation: demonstrations, time grids and hyper-parameters.

Every check raises :class:`ValueError` (or :class:`TypeError`) naming the argument and the value
that was wrong, so that a caller can tell which input to fix.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: The largest extent (range in one dimension) of the positions that dmpplus learns: the target
#: forcing term, the reproduction and its squared error (eq. 7, and the normal equations of
#: the least-squares fits) multiply it by the gains and by itself, and stay finite in double
#: precision (about 1.8e308) below this.
MAX_EXTENT = 1e150


def as_trajectory(
    t: ArrayLike, y: ArrayLike, *, min_samples: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Validate a demonstration and return it as float arrays.

    Parameters
    ----------
    t : array-like, shape (n_samples,)
        Sample times in seconds, strictly increasing (any spacing).
    y : array-like, shape (n_samples,) or (n_samples, n_dims)
        Positions.
    min_samples : int
        Fewest samples accepted.

    Returns
    -------
    t : ndarray, shape (n_samples,)
    y : ndarray, shape (n_samples, n_dims)
    """
    t = as_time_grid(t, name="t", min_samples=min_samples)
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2:
        raise ValueError(f"y must have shape (n_samples,) or (n_samples, n_dims), got {y.shape}")
    if y.shape[0] != t.shape[0]:
        raise ValueError(
            f"t and y disagree on the number of samples: t has {t.shape[0]}, y has {y.shape[0]}"
        )
    if y.shape[1] < 1:
        raise ValueError("y must have at least one dimension")
    check_finite(y, "y")
    check_extent(y, "y")
    return t, y


def as_time_grid(t: ArrayLike, *, name: str = "t", min_samples: int = 2) -> np.ndarray:
    """Validate a strictly increasing time grid (any spacing).

    Parameters
    ----------
    t : array-like, shape (n_samples,)
    name : str
        Argument name used in error messages.
    min_samples : int
        Fewest samples accepted.

    Returns
    -------
    t : ndarray, shape (n_samples,)
    """
    if isinstance(t, str | bytes):
        raise TypeError(f"{name} must be an array of times, got {type(t).__name__}")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional (n_samples,), got shape {t.shape}")
    if t.shape[0] < min_samples:
        raise ValueError(f"{name} needs at least {min_samples} samples, got {t.shape[0]}")
    check_finite(t, name)
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name} must be strictly increasing: {name}[{i}]={t[i]!r} is followed by "
            f"{name}[{i + 1}]={t[i + 1]!r}"
        )
    return t


def as_demonstrations(t: Any, y: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """One demonstration ``(t, y)`` or a list of them, validated, as a list of float arrays.

    Every demonstration must have the same number of dimensions; their lengths and durations
    may differ.
    """
    several = isinstance(t, list | tuple) and len(t) > 0 and np.ndim(t[0]) > 0
    if not several:
        return [as_trajectory(t, y)]
    if not isinstance(y, list | tuple) or len(y) != len(t):
        raise ValueError(
            f"with a list of {len(t)} time arrays, y must be a list of as many position arrays"
        )
    demos = []
    for j, (tj, yj) in enumerate(zip(t, y, strict=True)):
        try:
            demos.append(as_trajectory(tj, yj))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"demonstration {j}: {exc}") from None
        if demos[j][1].shape[1] != demos[0][1].shape[1]:
            raise ValueError(
                f"demonstration {j} has {demos[j][1].shape[1]} dimensions, "
                f"demonstration 0 has {demos[0][1].shape[1]}"
            )
    return demos


def check_finite(a: np.ndarray, name: str) -> None:
    """Raise if ``a`` holds NaN or infinity, naming the first bad index."""
    bad = ~np.isfinite(a)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = ", ".join(map(str, index))
        raise ValueError(f"{name} must be finite: {name}[{where}] is {float(a[index])}")


def check_extent(y: np.ndarray, name: str) -> None:
    """Raise if the positions ``y`` (n, n_dims) span more than :data:`MAX_EXTENT` in a dimension."""
    with np.errstate(over="ignore"):  # a range beyond the largest float is inf: too large
        extent = float(np.max(np.max(y, axis=0) - np.min(y, axis=0)))
    if not extent <= MAX_EXTENT:
        raise ValueError(
            f"{name} holds positions up to {float(np.abs(y).max()):.3g}, which span more than "
            f"the {MAX_EXTENT:.0e} that dmpplus can integrate and square in floating point; "
            "give them in a smaller unit"
        )


def check_vector(value: ArrayLike, n_dims: int, name: str) -> np.ndarray:
    """Return ``value`` as a finite vector of shape (n_dims,); a scalar is broadcast."""
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(n_dims, float(v))
    if v.shape != (n_dims,):
        raise ValueError(f"{name} must have shape ({n_dims},) to match the model, got {v.shape}")
    check_finite(v, name)
    return v


def check_positive(value: Any, name: str) -> float:
    """Return ``value`` as a float after checking it is finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def check_n_kernels(n_kernels: Any) -> int:
    """Return ``n_kernels`` as an int >= 2."""
    if isinstance(n_kernels, bool) or not isinstance(n_kernels, int | np.integer):
        raise TypeError(f"n_kernels must be an integer, got {n_kernels!r}")
    if n_kernels < 2:
        raise ValueError(f"n_kernels must be at least 2, got {n_kernels}")
    return int(n_kernels)
