"""The transformation system, eq. (1), in continuous time: its target and its exact solution.

.. math:: \\tau^2 \\ddot y = \\alpha_z \\left(\\beta_z (g - y) - \\tau \\dot y\\right) + f
   \\qquad (1)

**A linear system driven by time.** In canonical time ``s = t / tau``, with the error
``e = y - g`` and the scaled velocity ``u = tau * yd``, eq. (1) is the linear system

.. math:: \\frac{d}{ds} \\begin{pmatrix} e \\\\ u \\end{pmatrix} = A
   \\begin{pmatrix} e \\\\ u \\end{pmatrix} + B f(s), \\qquad
   A = \\begin{pmatrix} 0 & 1 \\\\ -\\alpha_z \\beta_z & -\\alpha_z \\end{pmatrix}, \\quad
   B = \\begin{pmatrix} 0 \\\\ 1 \\end{pmatrix}

whose forcing depends on time only. Between two samples ``s_k`` and ``s_{k+1} = s_k + delta``
the forcing is taken linear (first-order hold), and the system is then solved exactly:

.. math:: z_{k+1} = \\Phi z_k + \\Gamma_0 f_k + \\Gamma_1 f_{k+1}, \\qquad
   \\exp\\begin{pmatrix} A\\delta & B\\delta & 0 \\\\ 0 & 0 & 1 \\\\ 0 & 0 & 0 \\end{pmatrix}
   = \\begin{pmatrix} \\Phi & E_1 & E_2 \\\\ 0 & 1 & 1 \\\\ 0 & 0 & 1 \\end{pmatrix},
   \\quad \\Gamma_0 = E_1 - E_2, \\; \\Gamma_1 = E_2  \\qquad (1a)

(Van Loan's block exponential). No step is too large: the recurrence is the exact flow of a
stable system, and a model reproduces the same curve on any grid, up to how well a
piecewise-linear forcing approximates the smooth one between samples (O(delta^2)).

**A target in continuous time.** Learning inverts eq. (1) on a curve rather than on a
recurrence: the demonstration is interpolated by a cubic spline ``y(t)`` through its samples
(any spacing), and the target is

.. math:: f(t) = \\ddot y(t) - \\alpha_z (\\beta_z (g - y(t)) - \\dot y(t)) \\qquad (1b)

evaluated exactly from the spline's derivatives. Driven by ``f(t)`` the continuous system
returns the spline, so what remains of the reproduction error is the kernels' approximation
of ``f`` and not a property of a step.

**Reproduction on a uniform grid as a linear filter.** With a constant step, (1a) has constant
coefficients; each output (position or velocity) is then a second-order filter of ``f`` that
:func:`scipy.signal.lfilter` runs at C speed, its initial state carrying the start. A grid made
of long runs of equal steps (two recordings end to end, a grid refined near a junction) is run
as one filter per run, each started in the state the previous one ended in; any other grid
runs (1a) step by step with each step's own matrices. :class:`Integrator`
runs (1a) step by step for online coupling.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline
from scipy.signal import lfilter

#: Relative spread of the steps below which a grid counts as uniform (the filter path).
UNIFORM_RTOL = 1e-9

#: Steps per run of equal steps, on average, from which an uneven grid is run as filters.
RUN_LENGTH = 16


@dataclass(frozen=True)
class Gains:
    """Gains of the transformation system, eq. (1)."""

    alpha_z: float
    beta_z: float


@dataclass(frozen=True)
class Trajectory:
    """Positions and their time derivatives at the requested times.

    Attributes
    ----------
    t : ndarray, shape (n_samples,)
    y, yd, ydd : ndarray, shape (n_samples, n_dims)
        Position, velocity and acceleration (real time, not canonical time).
    """

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray


def discretise(delta: ArrayLike, gains: Gains) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact first-order-hold recurrence (1a) for canonical steps ``delta``.

    Parameters
    ----------
    delta : float or ndarray, shape (n_steps,)
        Canonical steps ``h / tau``, > 0.
    gains : Gains

    Returns
    -------
    phi : ndarray, shape (..., 2, 2)
    gamma0, gamma1 : ndarray, shape (..., 2)
        ``z_{k+1} = phi z_k + gamma0 f_k + gamma1 f_{k+1}`` for ``z = (e, u)``.
    """
    delta = np.asarray(delta, dtype=float)
    m = np.zeros((*delta.shape, 4, 4))
    m[..., 0, 1] = delta
    m[..., 1, 0] = -gains.alpha_z * gains.beta_z * delta
    m[..., 1, 1] = -gains.alpha_z * delta
    m[..., 1, 2] = delta
    m[..., 2, 3] = delta  # the hold's slope in units of f per second: E_2 / delta below
    e = _expm(m)
    d = delta[..., None]
    return e[..., :2, :2], e[..., :2, 2] - e[..., :2, 3] / d, e[..., :2, 3] / d


def _expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential of a stack (..., n, n): scaling and squaring around a Taylor series.

    The series is summed to :data:`_TAYLOR_TERMS` terms after halving the matrices until
    their norm is below 1/4 (truncation below 1e-17); vectorised over the stack.
    (``scipy.linalg.expm`` takes milliseconds on these nearly nilpotent 4 x 4 matrices.)
    """
    norm = float(np.abs(m).sum(axis=-1).max()) if m.size else 0.0
    squarings = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    x = m / 2.0**squarings
    eye = np.broadcast_to(np.eye(m.shape[-1]), m.shape)
    e = eye.copy()
    for k in range(_TAYLOR_TERMS, 0, -1):  # Horner: I + x/1 (I + x/2 (I + ...))
        e = eye + (x @ e) / k
    for _ in range(squarings):
        e = e @ e
    return e


_TAYLOR_TERMS = 12


def target_forcing(
    t: np.ndarray, y: np.ndarray, goal: np.ndarray, gains: Gains, at: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The continuous target (1b) at times ``at``, and its starting velocity.

    Parameters
    ----------
    t : ndarray, shape (n_samples,)
        Strictly increasing times, any spacing.
    y : ndarray, shape (n_samples, n_dims)
    goal : ndarray, shape (n_dims,)
    gains : Gains
    at : ndarray, shape (n_at,), optional
        Where to evaluate the target, within ``[t[0], t[-1]]``; default ``t``.

    Returns
    -------
    f : ndarray, shape (n_at, n_dims)
        Eq. (1b) at ``at`` (``tau = 1``).
    yd0 : ndarray, shape (n_dims,)
        The spline's velocity at ``t[0]``.
    """
    spline = CubicSpline(t, y, axis=0)
    at = t if at is None else at
    ys, yd, ydd = spline(at), spline(at, 1), spline(at, 2)
    return ydd - gains.alpha_z * (gains.beta_z * (goal - ys) - yd), spline(t[0], 1)


def is_uniform(t: np.ndarray) -> bool:
    """Whether the steps of ``t`` (n,) agree to :data:`UNIFORM_RTOL`."""
    steps = np.diff(t)
    return bool(np.ptp(steps) <= UNIFORM_RTOL * abs(steps.mean())) if steps.size else True


def uniform_runs(t: np.ndarray) -> list[tuple[int, int]]:
    """The runs of equal steps of ``t`` (n,): pairs ``(i, j)`` of first and last index.

    Consecutive runs share their boundary sample; steps agree within :data:`UNIFORM_RTOL`.
    """
    steps = np.diff(t)
    if steps.size == 0:
        return []
    change = np.abs(np.diff(steps)) > UNIFORM_RTOL * np.maximum(steps[1:], steps[:-1])
    bounds = [0, *(np.flatnonzero(change) + 1).tolist(), steps.shape[0]]
    return list(itertools.pairwise(bounds))


def refine(t: np.ndarray, m: int) -> np.ndarray:
    """``t`` (n,) with every step cut into ``m`` equal substeps, shape ((n - 1) m + 1,)."""
    if m == 1:
        return t
    if is_uniform(t):
        return np.linspace(t[0], t[-1], (t.shape[0] - 1) * m + 1)
    sub = t[:-1, None] + np.diff(t)[:, None] * (np.arange(m) / m)
    return np.append(sub.ravel(), t[-1])


def integrate(
    t: np.ndarray,
    f: np.ndarray,
    tau: float,
    y0: np.ndarray,
    yd0: np.ndarray,
    goal: np.ndarray,
    gains: Gains,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve eq. (1) exactly for a forcing term held linear between the samples, eq. (1a).

    Parameters
    ----------
    t : ndarray, shape (n_samples,)
        Strictly increasing times in seconds, any spacing; the movement starts at ``t[0]``.
    f : ndarray, shape (n_samples, n_dims)
        Forcing term at each time.
    tau : float
        Temporal scaling.
    y0, yd0, goal : ndarray, shape (n_dims,)
        Start position, start velocity (real time) and goal.
    gains : Gains

    Returns
    -------
    y, yd, ydd : ndarray, shape (n_samples, n_dims)
    """
    z0 = np.array([y0 - goal, tau * yd0])  # (2, n_dims)
    runs = uniform_runs(t) if f.shape[0] > 1 else []
    if runs and len(runs) <= max(1, (t.shape[0] - 1) // RUN_LENGTH):
        e, u = np.empty_like(f), np.empty_like(f)
        for i, j in runs:  # each run of equal steps is a filter started in the state at i
            start = z0 if i == 0 else np.array([e[i], u[i]])
            delta = (t[j] - t[i]) / (j - i) / tau
            e[i : j + 1], u[i : j + 1] = _run_filter(start, f[i : j + 1], delta, gains)
    else:
        z = np.empty((f.shape[0], 2, f.shape[1]))
        z[0] = z0
        if f.shape[0] > 1:
            phi, g0, g1 = discretise(np.diff(t) / tau, gains)
            for k in range(f.shape[0] - 1):
                z[k + 1] = phi[k] @ z[k] + np.outer(g0[k], f[k]) + np.outer(g1[k], f[k + 1])
        e, u = z[:, 0], z[:, 1]
    udot = gains.alpha_z * (-gains.beta_z * e - u)
    udot += f
    u /= tau
    udot /= tau**2
    e += goal
    return e, u, udot


def _run_filter(
    z0: np.ndarray, f: np.ndarray, delta: float, gains: Gains
) -> tuple[np.ndarray, np.ndarray]:
    """``e`` and ``u`` (each (n, n_dims)) from ``z0`` (2, n_dims) under ``f``: (1a) as a filter.

    With ``w_k = z_k - Gamma_1 f_k`` the recurrence is ``w_{k+1} = Phi w_k + H f_k``,
    ``H = Phi Gamma_1 + Gamma_0``, and each output ``c z_k = c w_k + (c Gamma_1) f_k`` is the
    filter ``(D + (n_1 z + n_0) / (z^2 - a_1 z - a_2))`` of ``f``; the free response of
    ``w_0`` enters through the filter's initial state.
    """
    phi, g0, g1 = discretise(delta, gains)
    h = phi @ g1 + g0
    a1, a2 = np.trace(phi), -np.linalg.det(phi)
    adj0 = np.array([[-phi[1, 1], phi[0, 1]], [phi[1, 0], -phi[0, 0]]])
    w0 = z0 - np.outer(g1, f[0])  # (2, n_dims)
    w1 = phi @ w0
    den = [1.0, -a1, -a2]
    out = []
    for row in (0, 1):
        d, n1, n0 = g1[row], h[row], (adj0 @ h)[row]
        num = [d, n1 - a1 * d, n0 - a2 * d]
        zi = np.array([w0[row], w1[row] - a1 * w0[row]])
        out.append(lfilter(num, den, f, axis=0, zi=zi)[0])
    return out[0], out[1]


class Integrator:
    """Step-by-step exact integration of eq. (1), eq. (1a), for online coupling terms.

    The same scheme as :func:`integrate`: over each step the forcing runs linearly from its
    value at the start (the previous step's ``f``) to the ``f`` given for the end; a coupling
    term (obstacle avoidance, force feedback, a perturbation) is held constant over the step.
    The step's matrices are computed once per distinct step length.

    Parameters
    ----------
    y0, yd0, goal : ndarray, shape (n_dims,)
    gains : Gains
    tau : float
    f0 : ndarray, shape (n_dims,), optional
        Forcing term at the start (zero by default).
    """

    def __init__(
        self,
        y0: ArrayLike,
        yd0: ArrayLike,
        goal: ArrayLike,
        gains: Gains,
        tau: float = 1.0,
        f0: ArrayLike | None = None,
    ) -> None:
        y0 = np.asarray(y0, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.gains = gains
        self.tau = tau
        # rows: e, u, f at the start of the step, f at its end; two buffers, swapped each step
        self._state = np.zeros((4, y0.shape[0]))
        self._state[0] = y0 - self.goal
        self._state[1] = tau * np.asarray(yd0, dtype=float)
        if f0 is not None:
            self._state[2] = f0
        self._next = np.zeros_like(self._state)
        self._heads = {id(b): b[:2] for b in (self._state, self._next)}  # (e, u) views
        self._h: float | None = None
        self._step_matrix = np.zeros((2, 4))

    @property
    def y(self) -> np.ndarray:
        """Current position, shape (n_dims,)."""
        y: np.ndarray = self._state[0] + self.goal
        return y

    @property
    def yd(self) -> np.ndarray:
        """Current velocity (real time), shape (n_dims,)."""
        yd: np.ndarray = self._state[1] / self.tau
        return yd

    def step(
        self, f: np.ndarray, h: float, coupling: np.ndarray | float | None = None
    ) -> np.ndarray:
        """Advance by ``h`` seconds, the forcing reaching ``f`` (n_dims,) at the step's end.

        ``coupling`` (n_dims,) is added to the forcing over the whole step.

        Returns
        -------
        ndarray, shape (n_dims,)
            The new position.
        """
        if h != self._h:
            phi, g0, g1 = discretise(h / self.tau, self.gains)
            self._step_matrix = np.hstack([phi, g0[:, None], g1[:, None]])
            self._gamma = (g0 + g1)[:, None]
            self._h = h
        state, new = self._state, self._next
        state[3] = f
        head = self._heads[id(new)]
        np.dot(self._step_matrix, state, out=head)
        if coupling is not None:
            head += self._gamma * coupling
        new[2] = f
        self._state, self._next = new, state
        y: np.ndarray = new[0] + self.goal
        return y
