"""Choosing the number of kernels, section IV-B."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._base import mse
from ._validation import as_trajectory, check_n_kernels, check_positive
from .dmp_plus import DMPPlus


def select_n_kernels(
    t: ArrayLike,
    y: ArrayLike,
    phi: float = 1e-6,
    decay: str = "linear",
    n_min: int = 2,
    n_max: int | None = None,
    *,
    relative: bool = True,
    **params: Any,
) -> DMPPlus:
    """The DMP+ with the fewest kernels whose reproduction MSE, eq. (7), is below a threshold.

    The threshold is ``phi`` times the square of the movement's extent (its largest range in
    one dimension) by default, so that the same movement in metres or in millimetres gets the
    same ``N``: ``phi = 1e-6`` asks for an RMS error of about 0.1 % of the extent. With
    ``relative=False`` it is ``phi`` itself, in squared units of ``y``, as in section IV-B.

    Kernel counts are tried in increasing order from ``n_min``, so the answer is the smallest
    sufficient ``N`` even where the MSE does not fall monotonically with ``N``. Each fit costs
    O(n_samples), so the search costs O(N* n_samples) for the ``N*`` it returns.

    Parameters
    ----------
    t : array-like, shape (n_samples,)
    y : array-like, shape (n_samples,) or (n_samples, n_dims)
    phi : float
        MSE threshold relative to the extent squared, or in squared units of ``y`` with
        ``relative=False``.
    decay : {"linear", "exponential"}
    n_min, n_max : int
        Range of kernel counts tried; ``n_max`` defaults to ``2 n_samples``: with overlapping
        truncated kernels, an exact reproduction of a sharp cusp can need more kernels than
        samples (the MSE is not monotone in N around ``N = n_samples``).
    relative : bool
        Whether ``phi`` is relative to the extent (the default) or absolute.
    **params
        Other :class:`DMPPlus` arguments (``p``, ``q``, ``alpha_z``, ...).

    Returns
    -------
    DMPPlus
        Fitted, with ``mse_`` set to its reproduction MSE (in squared units of ``y``, below the
        threshold).

    Warns
    -----
    UserWarning
        When the answer has more kernels than the demonstration has samples (a sign of a
        threshold too tight for the data).

    Examples
    --------
    >>> import numpy as np, dmpplus
    >>> t = np.linspace(0, 2, 201)
    >>> y = np.c_[np.sin(np.pi * t), np.sin(np.pi * t) * np.cos(np.pi * t)]  # a figure eight
    >>> in_m = dmpplus.select_n_kernels(t, 0.1 * y)    # metres
    >>> in_mm = dmpplus.select_n_kernels(t, 100 * y)   # millimetres
    >>> in_m.n_kernels == in_mm.n_kernels
    True

    Raises
    ------
    ValueError
        If no ``N`` up to ``n_max`` reaches ``phi`` (the message gives the best MSE found).
    """
    phi = check_positive(phi, "phi")
    t, y = as_trajectory(t, y)
    threshold = phi * _extent(y) ** 2 if relative else phi
    n_min = check_n_kernels(n_min)
    n_max = 2 * t.shape[0] if n_max is None else check_n_kernels(n_max)
    if n_max < n_min:
        raise ValueError(f"n_max must be at least n_min={n_min}, got {n_max}")
    best: tuple[float, int | None] = (np.inf, None)
    for n in range(n_min, n_max + 1):
        model = DMPPlus(n_kernels=n, decay=decay, **params).fit(t, y)
        model.mse_ = mse(y, model.rollout())
        if model.mse_ < threshold:
            if n > t.shape[0]:
                warnings.warn(
                    f"select_n_kernels chose {n} kernels for {t.shape[0]} samples: the "
                    f"threshold (phi={phi:g}{', relative' if relative else ''}) is tight for "
                    "this demonstration",
                    UserWarning,
                    stacklevel=2,
                )
            return model
        best = min(best, (model.mse_, n), key=lambda b: b[0])
    raise ValueError(
        f"no number of kernels from {n_min} to {n_max} reaches MSE below {threshold:.3g} "
        f"(phi={phi:g}{', relative to the extent' if relative else ''}); "
        f"the best was {best[0]:.3g} with {best[1]} kernels: raise phi or n_max"
    )


def _extent(y: np.ndarray) -> float:
    """The movement's largest range in one dimension; refuses a movement that stays put."""
    extent = float(np.ptp(y, axis=0).max())
    if extent == 0.0:
        raise ValueError(
            "y does not move (every sample is the same): a relative phi needs an extent; "
            "pass relative=False"
        )
    return extent
