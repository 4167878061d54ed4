"""Canonical (phase) systems: the clock that drives a movement primitive.

Both systems are written in the demonstration's normalised time: ``T`` is the time the phase
takes to fall by one (for a freshly fitted model, the length of the demonstration) and ``tau``
the temporal scaling factor (``tau > 1`` is slower).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinearPhase:
    """Linear decay, eq. (6): :math:`\\tau \\dot x = -1/T`.

    .. math:: x(t) = x_0 - \\frac{t}{\\tau T}

    The phase keeps decreasing past zero, where every truncated kernel is switched off, the
    forcing term vanishes and the transformation system converges to its goal.

    Attributes
    ----------
    period : float
        ``T``, seconds for the phase to fall by one at ``tau = 1``.
    start : float
        ``x_0``, the phase at ``t = 0``: 1 for a fitted model, less for a model that was
        scaled to the right (:func:`dmpplus.scale_right`).
    """

    period: float
    start: float = 1.0

    def analytical_solution(self, t: np.ndarray, tau: float = 1.0) -> np.ndarray:
        """Phase at times ``t`` (seconds from the start), shape (n_samples,)."""
        return self.start - np.asarray(t, dtype=float) / (tau * self.period)

    def differential_equation(self, x: np.ndarray, tau: float = 1.0) -> np.ndarray:
        """Phase velocity :math:`\\dot x` (constant), same shape as ``x``."""
        return np.full_like(np.asarray(x, dtype=float), -1.0 / (tau * self.period))


@dataclass(frozen=True)
class ExponentialPhase:
    """Exponential decay, eq. (4): :math:`\\tau \\dot x = -\\alpha_x x` in normalised time.

    .. math:: x(t) = x_0 \\exp\\left(-\\frac{\\alpha_x t}{\\tau T}\\right)

    so that the phase reaches ``exp(-alpha_x)`` at the end of the demonstration whatever its
    length. The phase never reaches zero.

    Attributes
    ----------
    period : float
        ``T``, the length of the demonstration in seconds.
    alpha_x : float
        Decay rate per demonstration length.
    start : float
        ``x_0``.
    """

    period: float
    alpha_x: float
    start: float = 1.0

    def analytical_solution(self, t: np.ndarray, tau: float = 1.0) -> np.ndarray:
        """Phase at times ``t`` (seconds from the start), shape (n_samples,)."""
        return self.start * np.exp(-self.alpha_x * np.asarray(t, dtype=float) / (tau * self.period))

    def differential_equation(self, x: np.ndarray, tau: float = 1.0) -> np.ndarray:
        """Phase velocity :math:`\\dot x = -\\alpha_x x / (\\tau T)`."""
        return -self.alpha_x * np.asarray(x, dtype=float) / (tau * self.period)
