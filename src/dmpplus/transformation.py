"""The transformation system, eq. (1), its discrete target and its reproduction.

.. math:: \\tau^2 \\ddot y = \\alpha_z \\left(\\beta_z (g - y) - \\tau \\dot y\\right) + f
   \\qquad (1)

Integration is semi-implicit (symplectic) Euler with step ``h``, in the scaled velocity
``u = tau * yd`` and the canonical step ``delta = h / tau``:

.. math::

    u_{k+1} = u_k + \\delta \\left(\\alpha_z (\\beta_z (g - y_k) - u_k) + f_k\\right), \\qquad
    y_{k+1} = y_k + \\delta\\, u_{k+1}

**A target consistent with the integrator.** Learning inverts exactly this recurrence: from the
demonstration samples ``y_k`` the velocities are backward differences
``u_k = (y_k - y_{k-1}) / delta`` (``u_0`` the first forward difference, the starting velocity
of the reproduction) and the target is

.. math:: f_k = \\frac{u_{k+1} - u_k}{\\delta} - \\alpha_z (\\beta_z (g - y_k) - u_k),
   \\qquad k = 0, \\dots, P-2.

Driven by these ``f_k``, the integrator returns every demonstration sample to rounding error, so
what remains of the reproduction error is the kernels' approximation of ``f``: there is no floor
from a mismatch between numerical differentiation and Euler integration.

**Reproduction as a linear filter.** With ``e = y - g`` the recurrence is the second-order
linear filter

.. math:: e_{k+1} = A_1 e_k + A_2 e_{k-1} + \\delta^2 f_k, \\quad
   A_1 = 2 - \\alpha_z \\delta - \\alpha_z \\beta_z \\delta^2, \\quad A_2 = \\alpha_z \\delta - 1

driven by a forcing term that depends on time only, which :func:`scipy.signal.lfilter` runs at
C speed. :class:`Integrator` keeps the same scheme step by step for online coupling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import lfilter


@dataclass(frozen=True)
class Gains:
    """Gains of the transformation system, eq. (1)."""

    alpha_z: float
    beta_z: float


@dataclass(frozen=True)
class Trajectory:
    """Positions and their time derivatives at uniformly spaced times.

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


def target_forcing(y: np.ndarray, dt: float, goal: np.ndarray, gains: Gains) -> np.ndarray:
    """Forcing term that makes the Euler recurrence reproduce ``y`` exactly.

    Parameters
    ----------
    y : ndarray, shape (n_samples, n_dims)
        Demonstration at uniform step ``dt``.
    dt : float
    goal : ndarray, shape (n_dims,)
    gains : Gains

    Returns
    -------
    f : ndarray, shape (n_samples - 1, n_dims)
        Target at samples ``0 .. n_samples-2`` (the last sample needs no forcing).
    """
    u = np.empty_like(y)
    u[1:] = (y[1:] - y[:-1]) / dt
    u[0] = u[1]
    f: np.ndarray = (u[1:] - u[:-1]) / dt - gains.alpha_z * (
        gains.beta_z * (goal - y[:-1]) - u[:-1]
    )
    return f


def initial_velocity(y: np.ndarray, dt: float) -> np.ndarray:
    """The reproduction's starting velocity: the demonstration's first difference, (n_dims,)."""
    yd0: np.ndarray = (y[1] - y[0]) / dt
    return yd0


def check_step(delta: float, gains: Gains) -> None:
    """Refuse a canonical step for which the Euler recurrence is unstable."""
    a1, a2 = filter_coefficients(delta, gains)
    # roots of z^2 - a1 z - a2: complex pair of modulus sqrt(-a2), or two real roots
    disc = a1 * a1 + 4.0 * a2
    if disc < 0:
        radius = math.sqrt(-a2)
    else:
        radius = (abs(a1) + math.sqrt(disc)) / 2.0
    if radius >= 1.0:
        raise ValueError(
            f"the time step is too large for alpha_z={gains.alpha_z}, beta_z={gains.beta_z}: "
            f"Euler integration with a canonical step of {delta:g} s is unstable "
            f"(spectral radius {radius:.3f}); use a smaller step or a larger tau"
        )


def filter_coefficients(delta: float, gains: Gains) -> tuple[float, float]:
    """``A1, A2`` of the recurrence :math:`e_{k+1} = A_1 e_k + A_2 e_{k-1} + \\delta^2 f_k`."""
    az, bz = gains.alpha_z, gains.beta_z
    return 2.0 - az * delta - az * bz * delta * delta, az * delta - 1.0


def check_sampling(dt: float, gains: Gains) -> None:
    """Refuse a demonstration sampled too coarsely for Euler integration at its own step."""
    try:
        check_step(dt, gains)
    except ValueError:
        raise ValueError(
            f"the demonstration is sampled too coarsely ({dt:g} s between samples) for Euler "
            f"integration with alpha_z={gains.alpha_z}: resample it more finely"
        ) from None


def integrate(
    f: np.ndarray,
    h: float,
    tau: float,
    y0: np.ndarray,
    yd0: np.ndarray,
    goal: np.ndarray,
    gains: Gains,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the Euler recurrence of eq. (1) for a forcing term known in advance.

    Parameters
    ----------
    f : ndarray, shape (n_samples, n_dims)
        Forcing term at each sample time (the last row only enters the last acceleration).
    h : float
        Time step in seconds.
    tau : float
        Temporal scaling.
    y0, yd0, goal : ndarray, shape (n_dims,)
        Start position, start velocity (real time) and goal.
    gains : Gains

    Returns
    -------
    y, yd, ydd : ndarray, shape (n_samples, n_dims)
    """
    delta = h / tau
    check_step(delta, gains)
    a1, a2 = filter_coefficients(delta, gains)
    e0 = y0 - goal
    u0 = tau * yd0
    e_prev = e0 - delta * u0
    n = f.shape[0]
    e = np.empty_like(f)
    e[0] = e0
    if n > 1:
        zi = np.array([a1 * e0 + a2 * e_prev, a2 * e0])
        e[1:], _ = lfilter([delta * delta], [1.0, -a1, -a2], f[:-1], axis=0, zi=zi)
    u = np.empty_like(f)
    u[0] = u0
    u[1:] = (e[1:] - e[:-1]) / delta
    udot = gains.alpha_z * (-gains.beta_z * e - u) + f
    return e + goal, u / tau, udot / tau**2


class Integrator:
    """Step-by-step Euler integration of eq. (1), for online coupling terms.

    Same scheme as :func:`integrate`; at each step the caller may add a coupling term to the
    acceleration (obstacle avoidance, force feedback, a perturbation).

    Parameters
    ----------
    y0, yd0, goal : ndarray, shape (n_dims,)
    gains : Gains
    tau : float
    """

    def __init__(
        self, y0: ArrayLike, yd0: ArrayLike, goal: ArrayLike, gains: Gains, tau: float = 1.0
    ) -> None:
        self.y = np.array(y0, dtype=float)
        self.u = tau * np.array(yd0, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.gains = gains
        self.tau = tau

    @property
    def yd(self) -> np.ndarray:
        """Current velocity (real time), shape (n_dims,)."""
        return self.u / self.tau

    def step(self, f: np.ndarray, h: float, coupling: np.ndarray | float = 0.0) -> np.ndarray:
        """Advance by ``h`` seconds under forcing ``f`` (n_dims,); return the new position."""
        delta = h / self.tau
        g = self.gains
        udot = g.alpha_z * (g.beta_z * (self.goal - self.y) - self.u) + f + coupling
        self.u = self.u + delta * udot
        self.y = self.y + delta * self.u
        return self.y.copy()
