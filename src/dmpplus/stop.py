"""What happens after the end: a stop on the goal, then no forcing at all.

A demonstration that ends while moving (a stroke cut short, a hand that did not quite stop)
leaves the transformation system at its goal with a velocity. Without forcing, eq. (1) would
overshoot by about ``|v| / (e omega)`` (``omega = sqrt(alpha_z beta_z)``); switching a forcing
off at the end steps the acceleration. Instead, after the end ``T`` the forcing makes the
system follow the quintic that starts from its state at ``T`` (error ``e_T = y(T) - g``,
velocity, acceleration) and comes to rest on the goal ``T_s`` later with zero velocity and
acceleration:

.. math::

    e^*(\\sigma) = \\sum_{j=0}^{5} c_j \\sigma^j, \\quad \\sigma = \\frac{t - T}{T_s} \\in [0, 1],
    \\qquad
    f(t) = \\ddot e^* + \\alpha_z \\dot e^* + \\alpha_z \\beta_z e^* \\qquad (2a)

(in canonical time) and ``f = 0`` after ``T + T_s``. The forcing is continuous at ``T`` (the
quintic starts with the system's own acceleration) and at ``T + T_s``, so the acceleration has
no step anywhere. ``T_s`` is the shortest stop whose peak acceleration is at most
:data:`STOP_ACCELERATION` times the movement's peak acceleration, or times the braking eq. (1)
alone would apply at the end (``alpha_z |v|``) if that is larger: the quickest stop that is no
harsher than what was taught, and never slower than the spring-damper left to itself. The
forcing still depends on time only, so the model stays a linear system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .transformation import Gains

#: The stop's peak acceleration, as a multiple of the movement's peak acceleration.
STOP_ACCELERATION = 3.0

#: The shortest stop considered, seconds of canonical time (a stop at rest takes this long).
MIN_STOP = 1e-3

_SIGMA = np.linspace(0.0, 1.0, 65)


def _quintic(e0: np.ndarray, v0: np.ndarray, a0: np.ndarray, length: float) -> np.ndarray:
    """Coefficients (6, n_dims) in ``sigma`` of the quintic from (e0, v0, a0) to rest at 0."""
    d1, d2 = v0 * length, a0 * length**2
    c3 = -10.0 * e0 - 6.0 * d1 - 1.5 * d2
    c4 = 15.0 * e0 + 8.0 * d1 + 1.5 * d2
    c5 = -6.0 * e0 - 3.0 * d1 - 0.5 * d2
    return np.array([e0, d1, 0.5 * d2, c3, c4, c5])


def _derivatives(
    c: np.ndarray, sigma: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic and its first two time derivatives at ``sigma`` (n,), each (n, n_dims)."""
    powers = sigma[:, None] ** np.arange(6)
    j = np.arange(6)[:, None]
    e = powers @ c
    ed = (powers[:, :5] @ (c[1:] * j[1:])) / length
    edd = (powers[:, :4] @ (c[2:] * j[2:] * (j[2:] - 1))) / length**2
    return e, ed, edd


@dataclass(frozen=True)
class Stop:
    """The forcing after the end, eq. (2a).

    Attributes
    ----------
    coefficients : ndarray, shape (6, n_dims)
        ``c_j`` of the quintic in ``sigma``.
    length : float
        ``T_s``, canonical seconds.
    gains : Gains
    """

    coefficients: np.ndarray
    length: float
    gains: Gains

    @classmethod
    def plan(
        cls, e0: np.ndarray, v0: np.ndarray, a0: np.ndarray, peak: float, gains: Gains
    ) -> Stop:
        """The quickest stop from error ``e0``, velocity ``v0`` and acceleration ``a0``.

        Parameters
        ----------
        e0, v0, a0 : ndarray, shape (n_dims,)
            State at the end, canonical time.
        peak : float
            The movement's peak acceleration (norm over dimensions).
        gains : Gains
        """
        free = gains.alpha_z * float(np.linalg.norm(v0))  # eq. (1)'s own braking at the end
        limit = STOP_ACCELERATION * max(peak, float(np.linalg.norm(a0)), free)
        length = MIN_STOP
        for _ in range(200):  # lengthen by 5 % until the stop is gentle enough
            c = _quintic(e0, v0, a0, length)
            peak_stop = np.linalg.norm(_derivatives(c, _SIGMA, length)[2], axis=1).max()
            if limit <= 0 or peak_stop <= limit:
                break
            length *= 1.05
        return cls(c, length, gains)

    def forcing(self, s: np.ndarray) -> np.ndarray:
        """Eq. (2a) at canonical times ``s`` (n,) past the end, shape (n, n_dims)."""
        sigma = np.minimum(np.asarray(s, dtype=float) / self.length, 1.0)
        e, ed, edd = _derivatives(self.coefficients, sigma, self.length)
        g = self.gains
        f: np.ndarray = edd + g.alpha_z * ed + g.alpha_z * g.beta_z * e
        f[sigma >= 1.0] = 0.0  # at rest on the goal: exactly no forcing
        return f
