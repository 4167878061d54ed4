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
the transient a velocity corner at a junction leaves. A small jerk term trades a little
position for a smoother junction (:data:`SMOOTHING`, :data:`JOIN_SMOOTHING`).

**At a cost independent of the samples.** Over dense samples the sum of (10) is the integral
it approximates, ``sum_k e_k^2 ~ int e^2 dt / dt``: :func:`fit_through_integrator` takes it
by quadrature on a grid set by the kernels' widths over the free kernels' support, and after
the support, where the error is a free response of eq. (1), as a quadratic form of the
observability Gramian (eq. 10' of :func:`_quadrature_rows`); no other sample is read.

**On a demonstration.** A curve that is not the rollout of the other kernels outside the
support (join's concatenated demonstrations) is followed by :func:`fit_to_demonstration`:
(10) at its own samples, only those the free kernels can affect, the fixed part taken from a
reference curve that is such a rollout (the two models' reproductions).
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ._base import FORCING_RESOLUTION
from .kernels import EPSILON, Kernels, forcing, support_pairs
from .transformation import Gains, discretise, integrate, refine

if TYPE_CHECKING:  # dmp_plus imports this module
    from .dmp_plus import DMPPlus

#: Weight of the jerk against the position error in eq. (10), for a curve without corners
#: (insert, whose segment's ends are blended onto the old curve).
SMOOTHING = 0.1

#: The same for join, whose curve has a velocity corner at the junction (the second movement
#: starts with its own velocity): a smoother junction for a little position (writers 1-8).
JOIN_SMOOTHING = 0.3

#: The same for join given the demonstrations (:func:`fit_to_demonstration`), chosen on UJI
#: writers 1-8 (120 pairs): 0.2 / 0.3 / 0.4 / 0.5 gave the junction's peak acceleration
#: 1.37 / 1.28 / 1.21 / 1.17x batch learning at N = 10 for join / batch 0.88 / 0.89 / 0.92 /
#: 0.96 (0.93 at N = 50 with 0.4): the most even margin to both goals (<= 1.3, <= 1.0).
DEMONSTRATION_SMOOTHING = 0.4

#: How long after the free kernels stop their responses are followed at the samples, in time
#: constants ``1 / sqrt(alpha_z beta_z)`` (the response has then fallen below 1e-7 of its size).
TAIL = 20.0

#: Grid points per forcing step of the quadrature of eq. (10) (see :func:`fit_through_integrator`).
QUADRATURE = 4

#: How many samples one point of the quadrature costs, about: the quadrature is used when it
#: takes this many times fewer points than the samples.
QUADRATURE_COST = 2

#: Relative ridge on the normal equations of eq. (10), for kernels the target barely excites.
RIDGE = 1e-10


def fit_through_integrator(
    model: DMPPlus,
    free: np.ndarray,
    t: np.ndarray,
    y: np.ndarray,
    quadrature: bool | None = None,
    smoothing: float = SMOOTHING,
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
        The curve to follow. Outside the free kernels' support it must be the rollout of the
        other kernels (as join's and insert's curves are): there the two differ only by a
        free response of eq. (1).
    quadrature : bool, optional
        How the sums of eq. (10) are taken: ``False`` at the samples, ``True`` by
        :func:`_quadrature_rows`, at a cost independent of the number of samples. By default
        as :func:`prefers_quadrature` says.
    smoothing : float
        ``lambda`` of eq. (10) in units of the narrowest kernel's time scale cubed.

    Returns
    -------
    weights, biases : ndarray, shape (n_free, n_dims)

    Notes
    -----
    The jerk term is the change of acceleration over one forcing step
    (:meth:`DMPPlus._forcing_step`), a difference across as many grid points as make one,
    whatever the grid: the truncated kernels' forcing steps where a support ends, and a jerk
    taken over a shorter step would weigh those steps more on a finer grid.
    """
    weights, biases = model.weights_.copy(), model.biases_.copy()
    weights[free], biases[free] = 0.0, 0.0
    if quadrature is None:
        quadrature = prefers_quadrature(model, free, t)
    rows = _quadrature_rows if quadrature else _sample_rows
    a, r = rows(_Problem(model, free, t, y, weights, biases, smoothing))
    return _solve(model, free, a, r)


def fit_to_demonstration(
    model: DMPPlus,
    free: np.ndarray,
    t: np.ndarray,
    y: np.ndarray,
    reference: tuple[np.ndarray, np.ndarray],
    smoothing: float = DEMONSTRATION_SMOOTHING,
) -> tuple[np.ndarray, np.ndarray]:
    """The lines of kernels ``free`` that make ``model``'s rollout closest to a demonstration.

    Eq. (10) summed at the demonstration's own samples, which need not be a rollout of the
    other kernels (unlike :func:`fit_through_integrator`'s curve): ``reference`` is.

    Parameters
    ----------
    model : DMPPlus
        Fitted, linear decay, ``tau = 1``; the lines of ``free`` are ignored (treated as zero).
    free : ndarray of int, shape (n_free,)
        Kernels to re-learn.
    t : ndarray, shape (n_samples,)
        The demonstration's times from the start, any spacing.
    y : ndarray, shape (n_samples, n_dims)
        The demonstration.
    reference : (ndarray, ndarray), each shape (n_samples, n_dims)
        Positions and velocities at ``t`` of a curve whose forcing is ``model``'s (the free
        lines zero) outside the free kernels' support, started in ``model``'s state: for
        join, the two models' reproductions placed end to end.
    smoothing : float
        ``lambda`` of eq. (10), in units of the narrowest kernel's time scale cubed.

    Returns
    -------
    weights, biases : ndarray, shape (n_free, n_dims)

    Notes
    -----
    Only the samples the free kernels can affect are read, so the cost does not grow with N
    nor with the samples outside a window of fixed length. Before the support ``[t_a, t_b]``
    the rollout does not depend on the free lines: those samples add a constant to (10) and
    are skipped, the fixed part starting at the last sample ``k_a`` before ``t_a`` in the
    reference's state there. Over ``[t_{k_a}, t_{k_b}]`` (``k_b`` the first sample after
    ``t_b``) the fixed part and the responses are integrated with the forcing refined to its
    step: the support is as wide as ``floor(2q/p)`` kernels whatever N, so that is a fixed
    number of forcing steps. After ``t_{k_b}`` the forcing is the reference's, so the fixed
    part is the reference plus the free response ``C e^{As}`` of their difference of state at
    ``t_{k_b}``, and each response a free response too: read at the samples in closed form
    (no integration), for :data:`TAIL` time constants, after which they are below 1e-7 of
    their size. The jerk term covers the refined support, as :func:`_sample_rows`.
    """
    if model.decay != "linear":
        raise ValueError("fit_to_demonstration needs the linear phase")
    weights, biases = model.weights_.copy(), model.biases_.copy()
    weights[free], biases[free] = 0.0, 0.0
    kernels, gains = model.kernels_, model.gains
    on, off = _support_times(model, kernels)
    n = t.shape[0]
    k_a = max(int(np.searchsorted(t, float(on[free].min()), side="right")) - 1, 0)
    k_b = max(min(int(np.searchsorted(t, float(off[free].max()))), n - 1), k_a + 1)
    window = t[k_a : k_b + 1]
    m = max(1, math.ceil(float(np.diff(window).max()) / model._forcing_step(1.0) - 1e-9))
    fine = refine(window, m)
    x = model._phase(fine, 1.0)
    near = _near(kernels, x[[0, -1]])
    local = Kernels(*(v[near] for v in (model.centers_, model.widths_, model.radii_)))
    y_ref, yd_ref = reference
    f_fixed = forcing(x, local, weights[near], biases[near])
    y_fixed, v_fixed, a_fixed = integrate(
        fine, f_fixed, 1.0, y_ref[k_a], yd_ref[k_a], model.goal_, gains
    )
    column = np.cumsum(near) - 1
    response, v_response, accel = integrate(
        fine, _basis(x, local, column[free]), 1.0, *_rest(2 * free.shape[0]), gains
    )
    a, r = response[::m], y[k_a : k_b + 1] - y_fixed[::m]
    tail = TAIL / math.sqrt(gains.alpha_z * gains.beta_z)
    end = int(np.searchsorted(t, t[k_b] + tail, side="right"))
    if end > k_b + 1:  # after the support: free responses from the state at t[k_b]
        position = discretise(t[k_b + 1 : end] - t[k_b], gains)[0][:, 0, :]  # (n_after, 2)
        d = np.array([y_fixed[-1] - y_ref[k_b], v_fixed[-1] - yd_ref[k_b]])  # (2, n_dims)
        z = np.array([response[-1], v_response[-1]])  # (2, 2 n_free)
        a = np.vstack([a, position @ z])
        r = np.vstack([r, y[k_b + 1 : end] - y_ref[k_b + 1 : end] - position @ d])
    if smoothing > 0:
        weight = np.sqrt(1.0 / m) * np.ones(fine.shape[0])
        jerk_a, jerk_r = _jerk_rows(model, fine, accel, a_fixed, weight, smoothing)
        a, r = np.vstack([a, jerk_a]), np.vstack([r, jerk_r])
    return _solve(model, free, a, r)


def _solve(
    model: DMPPlus, free: np.ndarray, a: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The lines ``(weights, biases)`` (each (n_free, n_dims)) of rows ``a`` and ``r``.

    ``a`` (n_rows, 2 n_free), columns slope and intercept about each free kernel's centre
    (:func:`_basis`); ``r`` (n_rows, n_dims). Columns are scaled to unit norm and a relative
    :data:`RIDGE` is added to the normal equations.
    """
    scale = np.sqrt((a * a).sum(axis=0)) + np.finfo(float).tiny
    a = a / scale
    normal = a.T @ a
    normal[np.diag_indices_from(normal)] += RIDGE * np.trace(normal) / normal.shape[0] + 1e-300
    theta = np.linalg.solve(normal, a.T @ r) / scale[:, None]
    slope = theta[0::2]
    return slope, theta[1::2] - slope * model.centers_[free][:, None]


class _Problem(NamedTuple):
    """Eq. (10) for one model: the free kernels, the curve, the other lines, the smoothing."""

    model: DMPPlus
    free: np.ndarray
    t: np.ndarray
    y: np.ndarray
    weights: np.ndarray  # (N, n_dims), the free kernels' rows zero
    biases: np.ndarray
    smoothing: float


def prefers_quadrature(model: DMPPlus, free: np.ndarray, t: np.ndarray) -> bool:
    """Whether :func:`fit_through_integrator` takes eq. (10) by quadrature by default.

    When the samples ``t`` (n,) are denser than the forcing step (so that the curve between
    them is read accurately) and the quadrature is cheaper (:data:`QUADRATURE_COST`); linear
    phase only.
    """
    return (
        model.decay == "linear"
        and float(np.diff(t).max()) < model._forcing_step(1.0)
        and QUADRATURE_COST * _grid_size(model, free, t) < _window_size(model, free, t)
    )


def _sample_rows(problem: _Problem) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (10) at the samples: the rows ``a`` (n_rows, 2 n_free) and ``r`` (n_rows, n_dims).

    The forcing's hold is refined to the forcing step between the samples; the rows run from
    the last sample before the free kernels act to :data:`TAIL` time constants after.
    """
    model, free, t, y, weights, biases, smoothing = problem
    step = model._forcing_step(1.0)
    m = max(1, math.ceil(float(np.diff(t).max()) / step - 1e-9))
    fine = refine(t, m)
    x = model._phase(fine, 1.0)
    kernels = model.kernels_
    c, theta = kernels.centers[free], kernels.radii[free]
    span = np.searchsorted(-x, [-(c + theta).max(), -(c - theta).min()], side="right")
    tail = TAIL / math.sqrt(model.gains.alpha_z * model.gains.beta_z)
    lo = max(int(span[0]) - 1, 0)
    lo -= lo % m
    hi = int(np.searchsorted(fine, fine[min(span[1], fine.shape[0] - 1)] + tail, side="right"))
    hi = min(fine.shape[0], hi + (-hi) % m + 1)
    f_fixed = forcing(x[:hi], kernels, weights, biases)  # every other kernel's lines
    y_fixed, _, a_fixed = integrate(
        fine[:hi], f_fixed, 1.0, model.y0_, model.yd0_, model.goal_, model.gains
    )
    tw = fine[lo:hi]
    response, _, accel = integrate(
        tw, _basis(x[lo:hi], kernels, free), 1.0, *_rest(2 * free.shape[0]), model.gains
    )
    a = response[::m]
    r = y[lo // m : lo // m + a.shape[0]] - y_fixed[lo:hi:m]
    if smoothing <= 0:
        return a, r
    weight = np.sqrt(1.0 / m) * np.ones(tw.shape[0])
    jerk_a, jerk_r = _jerk_rows(model, tw, accel, a_fixed[lo:hi], weight, smoothing)
    return np.vstack([a, jerk_a]), np.vstack([r, jerk_r])


def _quadrature_rows(problem: _Problem) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (10) as the integral its sums approximate, at a cost independent of the samples.

    A sum over samples ``dt_k`` apart is ``sum_k e_k^2 ~ int e(t)^2 dt / dt(t)``. Over the
    free kernels' support ``[t_a, t_b]`` the integral is taken by the trapezoid rule on
    :func:`_support_grid`, the curve read between its samples by :func:`_lagrange`. Outside
    it the curve is the rollout of the other kernels (see :func:`fit_through_integrator`), so
    the fixed part starts at ``t_a`` in the curve's own state and the error after ``t_b`` is
    the free response of eq. (1) from the state ``d - Z theta`` it has there,
    ``e(t_b + s) = C exp(A s) (d - Z theta)``: its integral is the quadratic form

    .. math:: \\int_0^{S} \\lVert C e^{As} z \\rVert^2 ds = z^T (W - e^{A^T S} W e^{AS}) z,
       \\qquad A^T W + W A + C^T C = 0 \\qquad (10')

    (``W`` the observability Gramian, ``S`` what remains of the curve), one row per state
    component. No sample outside the support is read, except the four around ``t_a`` and
    ``t_b``.
    """
    model, free, t, y, weights, biases, smoothing = problem
    grid = _support_grid(model, free, t)
    near = _near(model.kernels_, model._phase(grid[[0, -1]], 1.0))
    kernels = Kernels(*(v[near] for v in (model.centers_, model.widths_, model.radii_)))
    x = model._phase(grid, 1.0)
    column = np.cumsum(near) - 1  # the free kernels among the near ones
    f_fixed = forcing(x, kernels, weights[near], biases[near])
    target, velocity = _lagrange(t, y, grid[[0, -1]])
    if grid[0] <= t[0]:  # the support reaches the start: the model's own start
        target[0], velocity[0] = model.y0_, model.yd0_
    y_fixed, v_fixed, a_fixed = integrate(
        grid, f_fixed, 1.0, target[0], velocity[0], model.goal_, model.gains
    )
    response, v_response, accel = integrate(
        grid, _basis(x, kernels, column[free]), 1.0, *_rest(2 * free.shape[0]), model.gains
    )
    # trapezoid weights, in samples: each grid point stands for (its share of time) / dt
    share = np.zeros(grid.shape[0])
    share[:-1] += 0.5 * np.diff(grid)
    share[1:] += 0.5 * np.diff(grid)
    dt = _sample_step(t, grid)
    weight = np.sqrt(share / dt)[:, None]
    a = weight * response
    r = weight * (_lagrange(t, y, grid)[0] - y_fixed)
    remaining = float(t[-1] - grid[-1])
    if remaining > 0:  # eq. (10'): the error after the support, a free response
        d = np.array([target[1] - y_fixed[-1], velocity[1] - v_fixed[-1]])  # (2, n_dims)
        z = np.array([response[-1], v_response[-1]])  # (2, 2 n_free)
        root = _gramian_root(model.gains, remaining) / math.sqrt(float(dt[-1]))
        a = np.vstack([a, root.T @ z])
        r = np.vstack([r, root.T @ d])
    if smoothing <= 0:
        return a, r
    jerk_a, jerk_r = _jerk_rows(model, grid, accel, a_fixed, np.sqrt(share / dt), smoothing)
    return np.vstack([a, jerk_a]), np.vstack([r, jerk_r])


def _jerk_rows(
    model: DMPPlus,
    grid: np.ndarray,
    accel: np.ndarray,
    a_fixed: np.ndarray,
    weight: np.ndarray,
    smoothing: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the jerk term: the change of acceleration over one forcing step.

    ``accel`` (n, 2 n_free) and ``a_fixed`` (n, n_dims) on ``grid`` (n,); ``weight`` (n,)
    the square root of the samples each grid point stands for. A kernel-wide wiggle costs as
    much in acceleration as in position.
    """
    step = model._forcing_step(1.0)
    s = max(1, min(int(step / float(np.diff(grid).max()) + 1e-9), grid.shape[0] - 1))
    span = (grid[s:] - grid[:-s])[:, None]
    w = smoothing * model._kernel_time_scale() ** 3 * weight[: grid.shape[0] - s, None]
    return w * (accel[s:] - accel[:-s]) / span, -w * (a_fixed[s:] - a_fixed[:-s]) / span


def _basis(x: np.ndarray, kernels: Kernels, free: np.ndarray) -> np.ndarray:
    """The basis forcings of eq. (10) at phases ``x`` (n,): shape (n, 2 n_free).

    One column per free kernel and coefficient, the line about the kernel's centre (slope,
    intercept), so that the columns are nearly orthogonal.
    """
    samples, k, psi = support_pairs(x, kernels)
    phi = psi / (np.bincount(samples, weights=psi, minlength=x.shape[0]) + EPSILON)[samples]
    column = np.full(kernels.centers.shape[0], -1)
    column[free] = np.arange(free.shape[0])
    mine = column[k] >= 0
    basis = np.zeros((x.shape[0], 2 * free.shape[0]))
    s, j, p = samples[mine], column[k[mine]], phi[mine]
    basis[s, 2 * j] = p * (x[s] - kernels.centers[free][j])
    basis[s, 2 * j + 1] = p
    return basis


def _rest(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start, starting velocity and goal of a response from rest at zero, each (n,)."""
    zero = np.zeros(n)
    return zero, zero, zero


def _support_times(model: DMPPlus, kernels: Kernels) -> tuple[np.ndarray, np.ndarray]:
    """When each kernel switches on and off, s from the start (linear phase, ``tau = 1``)."""
    start, period = model.phase_start_, model.phase_period_
    return (start - kernels.centers - kernels.radii) * period, (
        start - kernels.centers + kernels.radii
    ) * period


def _support_grid(model: DMPPlus, free: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The quadrature grid over the free kernels' support, clipped to ``[t[0], t[-1]]``.

    Uniform, :data:`QUADRATURE` points per forcing step of the narrowest kernel active there
    (:data:`dmpplus._base.FORCING_RESOLUTION` per standard deviation in time), so its size
    depends on the kernels and not on the samples; one run of equal steps, which eq. (1a)
    integrates as a filter.
    """
    kernels = model.kernels_
    on, off = _support_times(model, kernels)
    t_a = max(float(t[0]), float(on[free].min()))
    t_b = min(float(t[-1]), float(off[free].max()))
    inside = (off > t_a) & (on < t_b)
    sigma = model.phase_period_ / np.sqrt(kernels.widths[inside])  # deviations in time
    n = math.ceil((t_b - t_a) * FORCING_RESOLUTION * QUADRATURE / float(sigma.min()) - 1e-9)
    return np.linspace(t_a, t_b, max(n, 2) + 1)


def _grid_size(model: DMPPlus, free: np.ndarray, t: np.ndarray) -> int:
    """Points of :func:`_support_grid` (linear phase)."""
    return _support_grid(model, free, t).shape[0] if model.decay == "linear" else 1 << 62


def _window_size(model: DMPPlus, free: np.ndarray, t: np.ndarray) -> int:
    """Points :func:`_sample_rows` integrates over: the free support and the tail, refined."""
    step = model._forcing_step(1.0)
    m = max(1, math.ceil(float(np.diff(t).max()) / step - 1e-9))
    on, off = _support_times(model, model.kernels_)
    tail = TAIL / math.sqrt(model.gains.alpha_z * model.gains.beta_z)
    lo, hi = np.searchsorted(t, [float(on[free].min()), float(off[free].max()) + tail])
    return int(max(hi - lo, 1)) * m


def _near(kernels: Kernels, x_ends: np.ndarray) -> np.ndarray:
    """Which kernels are active anywhere between the phases ``x_ends`` (2,), a mask (N,)."""
    lo, hi = float(x_ends.min()), float(x_ends.max())
    reach = kernels.radii * 1.001
    mask: np.ndarray = (kernels.centers + reach >= lo) & (kernels.centers - reach <= hi)
    return mask


def _sample_step(t: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The spacing of the samples ``t`` (n,) around each time of ``at`` (m,), shape (m,)."""
    steps = np.diff(t)
    return steps[np.clip(np.searchsorted(t, at, side="right") - 1, 0, steps.shape[0] - 1)]


def _gramian_root(gains: Gains, length: float) -> np.ndarray:
    """``L`` (2, 2) with ``L L^T`` the position Gramian of eq. (10') over ``length`` seconds.

    ``W`` solves ``A^T W + W A + C^T C = 0`` with ``C = (1, 0)`` (the position error of eq.
    (1)); for ``A = ((0, 1), (-k, -c))``, ``k = alpha_z beta_z`` and ``c = alpha_z``,

    .. math:: W = \\begin{pmatrix} \\frac{1}{2c} + \\frac{c}{2k} & \\frac{1}{2k} \\\\
       \\frac{1}{2k} & \\frac{1}{2kc} \\end{pmatrix}

    and over a finite horizon ``S`` the Gramian is ``W - Phi^T W Phi``, ``Phi = exp(A S)``.
    """
    k, c = gains.alpha_z * gains.beta_z, gains.alpha_z
    w = np.array([[0.5 / c + 0.5 * c / k, 0.5 / k], [0.5 / k, 0.5 / (k * c)]])
    phi = discretise(length, gains)[0]
    gramian = w - phi.T @ w @ phi
    values, vectors = np.linalg.eigh(0.5 * (gramian + gramian.T))
    root: np.ndarray = vectors * np.sqrt(np.maximum(values, 0.0))
    return root


def _lagrange(t: np.ndarray, y: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``y`` (n, n_dims) sampled at ``t`` (n,) and its derivative, read at ``at`` (m,).

    Each value is the cubic (Lagrange) through the four samples around it, so the cost is
    O(m) whatever ``n``; the error is O(dt^4) times the fourth derivative (O(dt^3) for the
    derivative). Both (m, n_dims).
    """
    n = t.shape[0]
    first = np.clip(np.searchsorted(t, at, side="right") - 2, 0, max(n - 4, 0))
    nodes = np.minimum(first[:, None] + np.arange(min(n, 4)), n - 1)  # (m, 4)
    tn = t[nodes]
    value = np.ones(nodes.shape)
    slope = np.zeros(nodes.shape)
    for i, j in itertools.permutations(range(nodes.shape[1]), 2):
        factor = (at - tn[:, j]) / (tn[:, i] - tn[:, j])
        slope[:, i] = slope[:, i] * factor + value[:, i] / (tn[:, i] - tn[:, j])
        value[:, i] *= factor
    return np.einsum("mi,mid->md", value, y[nodes]), np.einsum("mi,mid->md", slope, y[nodes])
