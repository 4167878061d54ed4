"""The minimum-jerk profile, the one smooth step of every point-to-point move of the project.

A hand moving from rest to rest between two points follows, to a good approximation, the path
that minimises the integral of the squared jerk (Flash & Hogan 1985); along a straight line its
position is the quintic smooth step

.. math:: s(\\tau) = 10\\tau^3 - 15\\tau^4 + 6\\tau^5, \\qquad \\tau = t / T \\in [0, 1],

with zero velocity and acceleration at both ends and a peak speed of :math:`1.875 / T` (times the
distance) at :math:`\\tau = 1/2`. The virtual operator's strokes, the synthetic demonstrations,
the simulated arm's ``move_to`` and the controller's approach move all use it. MuJoCo-free.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PEAK_SPEED_FACTOR", "minimum_jerk"]

#: peak of :math:`ds/d\tau`: a move of distance ``d`` in ``T`` seconds peaks at ``1.875 d / T``
PEAK_SPEED_FACTOR = 1.875


def minimum_jerk(tau: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk position profile :math:`10\\tau^3 - 15\\tau^4 + 6\\tau^5` on [0, 1].

    Parameters
    ----------
    tau : float or array, shape (n,)
        Normalised time; values outside [0, 1] are clipped (the move has not begun, or is over).

    Returns
    -------
    array, shape of ``tau``
        Fraction of the distance covered, in [0, 1].
    """
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)
