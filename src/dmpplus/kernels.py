"""Truncated Gaussian kernels with local linear models, and their locally weighted regression.

A DMP+ forcing term, eq. (2) of Wu et al. [1]_,

.. math::

    f(x) = \\frac{\\sum_i (w_i x + b_i)\\, \\psi_i(x)}{\\sum_i \\psi_i(x) + \\varepsilon},
    \\qquad
    \\psi_i(x) = \\begin{cases} \\exp\\left(-\\frac{h_i}{2}(x - c_i)^2\\right)
                 & |x - c_i| \\le \\theta_i \\\\ 0 & \\text{otherwise} \\end{cases}
    \\quad \\text{(3)}

is evaluated without a dense (n_samples x n_kernels) matrix: every sample lies inside the
support of only a few kernels (at most ``ceil(2q/p) + 1`` for the layout of eq. (8)), so the
code works on the list of (sample, kernel) pairs whose distance is within the truncation radius.
Both evaluation and learning therefore cost O(n_samples + n_kernels), whatever the number of
kernels. Each kernel's line is learned by locally weighted regression [2]_.

References
----------
.. [1] Y. Wang, D. Wu, et al., "Dynamic movement primitives plus: for enhanced reproduction
   quality and efficient trajectory modification using truncated kernels and local biases",
   IROS 2016.
.. [2] S. Schaal, C. G. Atkeson, "Constructive incremental learning from only local
   information", Neural Computation 10(8), 1998 (locally weighted regression).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Regulariser of the normalisation in eq. (2).
EPSILON = 1e-8

#: Relative slack on the truncation radius: a sample exactly at ``|x - c| = theta``, as on a
#: regular grid, counts as inside whatever the rounding, so that scaling a model (which moves
#: both the samples' phases and the kernels) never flips a kernel on or off.
TRUNCATION_SLACK = 1e-9

#: Samples per kernel from which :func:`forcing` sums run by run instead of pair by pair.
LONG_RUN = 256


@dataclass(frozen=True)
class Kernels:
    """A set of truncated Gaussian kernels.

    Attributes
    ----------
    centers : ndarray, shape (n_kernels,)
        Centres :math:`c_i` in phase.
    widths : ndarray, shape (n_kernels,)
        Inverse variances :math:`h_i` of eq. (3).
    radii : ndarray, shape (n_kernels,)
        Truncation radii :math:`\\theta_i`; ``inf`` for untruncated kernels.
    """

    centers: np.ndarray
    widths: np.ndarray
    radii: np.ndarray

    def __len__(self) -> int:
        return int(self.centers.shape[0])


def linear_layout(n_kernels: int, p: float, q: float) -> Kernels:
    """Kernels evenly spread over the phase interval [0, 1], eq. (8).

    .. math:: c_i = \\frac{i-1}{N-1}, \\quad h_i = (p (N-1))^2, \\quad
              \\theta_i = \\frac{q}{\\sqrt{h_i}}

    Each kernel has standard deviation ``1 / (p (N-1))``, a ``p``-th of the spacing, and is
    truncated at ``q`` standard deviations.
    """
    centers = np.linspace(0.0, 1.0, n_kernels)
    h = (p * (n_kernels - 1)) ** 2
    widths = np.full(n_kernels, h)
    return Kernels(centers, widths, np.full(n_kernels, q / np.sqrt(h)))


def exponential_layout(n_kernels: int, p: float, q: float, alpha_x: float) -> Kernels:
    """Kernels with the same support *in time* as eq. (8)'s, for ``x = exp(-alpha_x t / T)``.

    Kernel ``i`` of the linear layout covers the times ``t_i +- q s`` with
    ``t_i = (i-1)/(N-1) T`` and ``s = T / (p (N-1))``. Through the exponential phase those
    times are the phases ``exp(-alpha_x t_i / T) e^{-+a}``, ``a = alpha_x q / (p (N-1))``: an
    interval that is not symmetric about the phase at ``t_i``. The kernel is centred on its
    middle and truncated at its ends,

    .. math:: c_i = \\cosh(a)\\, e^{-\\alpha_x (i-1)/(N-1)}, \\quad
              \\theta_i = c_i \\tanh(a), \\quad \\sigma_i = \\theta_i / q, \\quad
              h_i = \\sigma_i^{-2}   \\qquad (8')

    so that it is switched on and off at the same moments as its linear counterpart and is
    ``q`` standard deviations wide, as there. (An earlier rule, ``c_i`` at the phase of ``t_i``
    and ``sigma_i = alpha_x c_i / (p (N-1))``, the linear width mapped through the phase's
    rate at the centre, made every kernel about 6 % wider in time and shifted it later; DMP+
    exponential was then 1.6x less accurate than linear on UJI.)
    """
    a = alpha_x * q / (p * (n_kernels - 1))
    centers = math.cosh(a) * np.exp(-alpha_x * np.linspace(0.0, 1.0, n_kernels))
    radii = centers * math.tanh(a)
    return Kernels(centers, (radii / q) ** -2.0, radii)


def _supports(ascending: np.ndarray, kernels: Kernels) -> tuple[np.ndarray, np.ndarray]:
    """For each kernel, the first position and the number of ``ascending`` phases it covers."""
    c, theta = kernels.centers, kernels.radii * (1.0 + TRUNCATION_SLACK)
    lo = np.searchsorted(ascending, c - theta, side="left")
    return lo, np.searchsorted(ascending, c + theta, side="right") - lo


def support_pairs(x: np.ndarray, kernels: Kernels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (sample, kernel) pairs with ``|x - c_i| <= theta_i`` and their activations.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        Phase values, non-increasing (as a phase is along a movement).
    kernels : Kernels

    Returns
    -------
    samples : ndarray of int, shape (n_pairs,)
    kernel_index : ndarray of int, shape (n_pairs,)
    psi : ndarray, shape (n_pairs,)
        Activations :math:`\\psi_i(x)` of eq. (3), all positive.
    """
    ascending = x[::-1]
    lo, counts = _supports(ascending, kernels)
    kernel_index = np.repeat(np.arange(counts.shape[0]), counts)
    first = np.repeat(lo - np.cumsum(counts) + counts, counts)
    position = first + np.arange(kernel_index.shape[0])
    # np.take: several times faster than fancy indexing on these small arrays
    d = ascending.take(position) - kernels.centers.take(kernel_index)
    psi = np.exp(-0.5 * kernels.widths.take(kernel_index) * d * d)
    return x.shape[0] - 1 - position, kernel_index, psi


def forcing(x: np.ndarray, kernels: Kernels, weights: np.ndarray, biases: np.ndarray) -> np.ndarray:
    """Evaluate the DMP+ forcing term of eq. (2).

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        Phase values, non-increasing.
    kernels : Kernels
    weights, biases : ndarray, shape (n_kernels, n_dims)
        Slopes :math:`w_i` and intercepts :math:`b_i` of the local lines.

    Returns
    -------
    f : ndarray, shape (n_samples, n_dims)
        Zero wherever every kernel is truncated away.

    Notes
    -----
    Each kernel covers a contiguous run of samples. Where the runs are long (many samples per
    kernel, as in long reproductions) the sums are accumulated run by run on slices; where they
    are short, on the list of pairs with ``bincount``. Both give the same numbers.
    """
    n = x.shape[0]
    if n >= LONG_RUN * len(kernels):
        return _forcing_by_runs(x, kernels, weights, biases)
    samples, k, psi = support_pairs(x, kernels)
    local = weights.take(k, axis=0) * x.take(samples)[:, None]
    local += biases.take(k, axis=0)
    local *= psi[:, None]
    denominator = np.bincount(samples, weights=psi, minlength=n) + EPSILON
    f: np.ndarray = _sum_by(samples, local, n) / denominator[:, None]
    return f


def _forcing_by_runs(
    x: np.ndarray, kernels: Kernels, weights: np.ndarray, biases: np.ndarray
) -> np.ndarray:
    """:func:`forcing`, accumulated kernel by kernel over each one's run of samples."""
    ascending = x[::-1]
    lo, counts = _supports(ascending, kernels)
    numerator = np.zeros((x.shape[0], weights.shape[1]))
    denominator = np.full(x.shape[0], EPSILON)
    for i in np.flatnonzero(counts):
        run = slice(lo[i], lo[i] + counts[i])
        xs = ascending[run]
        d = xs - kernels.centers[i]
        psi = np.exp(-0.5 * kernels.widths[i] * d * d)
        denominator[run] += psi
        numerator[run] += psi[:, None] * (xs[:, None] * weights[i] + biases[i])
    f: np.ndarray = (numerator / denominator[:, None])[::-1]
    return f


def fit_local_lines(
    x: np.ndarray,
    f: np.ndarray,
    kernels: Kernels,
) -> tuple[np.ndarray, np.ndarray]:
    """Locally weighted regression of each kernel's line :math:`w_i x + b_i` on a target.

    Kernel ``i`` minimises :math:`\\sum_k \\psi_i(x_k) (f_k - w_i x_k - b_i)^2` on its own,
    independently of the others (locally weighted regression, Schaal and Atkeson 1998), so
    learning any subset of kernels gives them the same lines as learning all. The line is
    solved around the kernel's centre (``f = w (x - c) + b_c``), which keeps the 2 x 2 normal
    equations well conditioned; a ridge of ``1e-10`` times the kernel's total weight on the
    slope keeps a kernel that sees a single sample solvable (it then gets a constant).

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        Phases of the target samples, non-increasing.
    f : ndarray, shape (n_samples, n_dims)
        Target forcing term.
    kernels : Kernels

    Returns
    -------
    weights, biases : ndarray, shape (n_kernels, n_dims)
        Zero for a kernel that sees no sample.
    """
    m = len(kernels)
    samples, k, psi = support_pairs(x, kernels)
    u = x.take(samples) - kernels.centers.take(k)
    psi_u = psi * u
    s0 = np.bincount(k, weights=psi, minlength=m)[:, None]
    s1 = np.bincount(k, weights=psi_u, minlength=m)[:, None]
    s2 = np.bincount(k, weights=psi_u * u, minlength=m)[:, None] + 1e-10 * s0
    fk = f.take(samples, axis=0)
    t0 = _sum_by(k, psi[:, None] * fk, m)
    t1 = _sum_by(k, psi_u[:, None] * fk, m)
    det = s0 * s2 - s1 * s1
    seen = det > 0
    safe = np.where(seen, det, 1.0)
    slope = np.where(seen, (s0 * t1 - s1 * t0) / safe, 0.0)
    at_center = np.where(seen, (s2 * t0 - s1 * t1) / safe, 0.0)
    return slope, at_center - slope * kernels.centers[:, None]


def _sum_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Sum the rows of ``values`` (n_pairs, n_dims) into ``n`` bins given by ``index``."""
    out = np.empty((n, values.shape[1]))
    for j in range(values.shape[1]):
        out[:, j] = np.bincount(index, weights=values[:, j], minlength=n)
    return out
