"""The approach move: from where the arm is to the start of a path, gently."""

from __future__ import annotations

import numpy as np

from apprentice.robot.kinematics import Kinematics
from apprentice.robot.profiles import PEAK_SPEED_FACTOR, minimum_jerk

__all__ = ["SETTLE_CYCLES", "approach"]

#: cycles spent at the goal after an approach, for the arm to settle
SETTLE_CYCLES = 5


def approach(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    kinematics: Kinematics,
    period: float,
    max_tool_speed: float,
    speed: float = 0.6,
) -> np.ndarray:
    """Minimum-jerk joint targets from ``q_start`` to ``q_goal``, one per control cycle.

    The duration is the longer of: peak joint speed ``speed`` rad/s, and peak tool speed half
    ``max_tool_speed`` (checked on the forward kinematics of the targets).

    Parameters
    ----------
    q_start, q_goal : array, shape (7,)
        Joint angles, rad.
    kinematics : Kinematics
    period : float
        Control period, s.
    max_tool_speed : float
        The tool speed limit, mm/s.
    speed : float
        Peak speed of the joint that moves farthest, rad/s.

    Returns
    -------
    array, shape (n, 7)
        The targets, then :data:`SETTLE_CYCLES` at the goal; empty (shape (0, 7)) if the arm is
        already there.
    """
    distance = float(np.abs(q_goal - q_start).max())
    if distance < 1e-4:
        return np.zeros((0, 7))
    n = max(int(np.ceil(PEAK_SPEED_FACTOR * distance / speed / period)), 2)
    while True:
        s = np.arange(1, n + 1) / n
        targets = q_start + minimum_jerk(s)[:, None] * (q_goal - q_start)
        tool = kinematics.forward_path(np.vstack([q_start, targets]))
        peak = np.linalg.norm(np.diff(tool, axis=0), axis=1).max() / period
        if peak <= 0.5 * max_tool_speed:
            break
        n = int(np.ceil(n * peak / (0.45 * max_tool_speed)))
    return np.vstack([targets, np.repeat(q_goal[None], SETTLE_CYCLES, axis=0)])
