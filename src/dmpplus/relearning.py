"""Re-learning some kernels of a model so that its rollout follows a curve: least squares on
position through the integrator, eq. (10).

The forcing term of eq. (2) is linear in the lines ``(w_i, b_i)`` of any subset ``S`` of the
kernels, the others held fixed (the normalisation counts every kernel):

.. math:: f(t) = f_{\\bar S}(t) + \\sum_{i \\in S} \\left(w_i\\, \\phi_i(t) x(t) + b_i\\, \\phi_i(t)
   \\right), \\qquad \\phi_i = \\frac{\\psi_i(x)}{\\sum_j \\psi_j(x) + \\varepsilon}

and the solution of eq. (1) is linear in the forcing: ``y(t) = y_fixed(t) + R(t) theta``,
``y_fixed`` the rollout with the lines of ``S`` set to zero and each column of ``R`` the
response, from rest at zero, to one basis forcing ``phi_i x`` or ``phi_i``. The lines of ``S``
then minimise the position error over the target samples,

.. math:: \\min_\\theta \\sum_k \\lVert y^*_k - y_{\\mathrm{fixed}}(t_k) - R(t_k)\\theta
   \\rVert^2 \\qquad (10)

one small least-squares problem with ``2 |S|`` unknowns shared by every dimension. Unlike
locally weighted regression on a forcing target, this is a projection (a model re-learned on
its own rollout is unchanged) and it weighs what a reproduction shows: positions, including
the transient a velocity corner at a junction leaves.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .kernels import EPSILON, forcing, support_pairs
from .transformation import integrate, refine

if TYPE_CHECKING:  # dmp_plus imports this module
    from .dmp_plus import DMPPlus

#: Weight of the junction's jerk against its position error in eq. (10).
SMOOTHING = 0.1

#: How long after the free kernels stop their responses are followed, in time constants
#: ``1 / sqrt(alpha_z beta_z)`` (the response has then fallen below 1e-7 of its size).
TAIL = 20.0

#: Relative ridge on the normal equations of eq. (10), for kernels the target barely excites.
RIDGE = 1e-10


def fit_through_integrator(
    model: DMPPlus, free: np.ndarray, t: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The lines of kernels ``free`` that make ``model``'s rollout closest to ``y``, eq. (10).

    Parameters
    ----------
    model : DMPPlus
        Fitted; the lines of ``free`` are ignored (treated as zero).
    free : ndarray of int, shape (n_free,)
        Kernels to re-learn.
    t : ndarray, shape (n_samples,)
        Times from the start, within the movement ``[0, duration_]``.
    y : ndarray, shape (n_samples, n_dims)
        The curve to follow.

    Returns
    -------
    weights, biases : ndarray, shape (n_free, n_dims)
    """
    weights, biases = model.weights_.copy(), model.biases_.copy()
    weights[free], biases[free] = 0.0, 0.0
    m = max(1, math.ceil(float(np.diff(t).max()) / model._forcing_step(1.0) - 1e-9))
    fine = refine(t, m)
    x = model._phase(fine, 1.0)
    kernels = model.kernels_
    f_fixed = forcing(x, kernels, weights, biases)  # every other kernel's lines
    y_fixed, _, a_fixed = integrate(
        fine, f_fixed, 1.0, model.y0_, model.yd0_, model.goal_, model.gains
    )
    # the window: from the last sample before the first free kernel acts (responses are zero
    # up to there) to TAIL time constants after the last one stops (they have died out)
    c, theta = kernels.centers[free], kernels.radii[free]
    span = np.searchsorted(-x, [-(c + theta).max(), -(c - theta).min()], side="right")
    tail = TAIL / math.sqrt(model.gains.alpha_z * model.gains.beta_z)
    lo = max(int(span[0]) - 1, 0)
    lo -= lo % m
    hi = int(np.searchsorted(fine, fine[min(span[1], fine.shape[0] - 1)] + tail, side="right"))
    hi = min(fine.shape[0], hi + (-hi) % m + 1)
    window = slice(lo, hi)
    xw = x[window]
    samples, k, psi = support_pairs(xw, kernels)
    phi = psi / (np.bincount(samples, weights=psi, minlength=xw.shape[0]) + EPSILON)[samples]
    # basis: one column per free kernel and coefficient (slope, intercept)
    column = np.full(kernels.centers.shape[0], -1)
    column[free] = np.arange(free.shape[0])
    mine = column[k] >= 0
    basis = np.zeros((xw.shape[0], 2 * free.shape[0]))
    s_, j, p = samples[mine], column[k[mine]], phi[mine]
    basis[s_, 2 * j] = p * (xw[s_] - c[j])  # lines about their centres: slope and intercept
    basis[s_, 2 * j + 1] = p  # are then nearly orthogonal columns
    zero = np.zeros(basis.shape[1])
    response, _, accel = integrate(fine[window], basis, 1.0, zero, zero, zero, model.gains)
    a = response[::m]
    r = (y - y_fixed[::m])[lo // m : lo // m + a.shape[0]]
    if SMOOTHING > 0:
        # jerk rows: the change of acceleration between fine samples, weighted so that a
        # kernel-wide wiggle costs as much in acceleration as in position
        w = SMOOTHING * model._kernel_time_scale() ** 3 / math.sqrt(m)
        steps = np.diff(fine[window])[:, None]
        a = np.vstack([a, w * np.diff(accel, axis=0) / steps])
        r = np.vstack([r, -w * np.diff(a_fixed[window], axis=0) / steps])
    scale = np.sqrt((a * a).sum(axis=0)) + np.finfo(float).tiny
    a = a / scale
    normal = a.T @ a
    normal[np.diag_indices_from(normal)] += RIDGE * np.trace(normal) / normal.shape[0] + 1e-300
    theta = np.linalg.solve(normal, a.T @ r) / scale[:, None]
    slope = theta[0::2]
    return slope, theta[1::2] - slope * model.centers_[free][:, None]
