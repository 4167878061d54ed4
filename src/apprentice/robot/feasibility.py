"""Checks of a plan before anything moves: reach (inverse kinematics) and tool and joint speeds.

A plan is refused with a :class:`ValueError` that says which limit it would break and by how much;
the margin is 90 % of the safety limits, which are checked again on every measured cycle.
"""

from __future__ import annotations

import numpy as np

from apprentice.robot.kinematics import Kinematics
from apprentice.robot.safety import SafetyLimits

__all__ = ["MARGIN", "check_tool_speed", "joint_targets"]

#: Fraction of a safety limit a plan may reach.
MARGIN = 0.9


def check_tool_speed(
    planned: np.ndarray, period: float, limits: SafetyLimits, speed_mm_s: float
) -> None:
    """Refuse a plan whose tip would move faster than :data:`MARGIN` of the tool speed limit.

    Parameters
    ----------
    planned : array, shape (n, 3)
        Tip positions, mm, one per control cycle of ``period`` s.
    limits : SafetyLimits
    speed_mm_s : float
        The requested mean speed (for the message).
    axes : array, shape (n, 3), optional
        The nozzle axis of each cycle, workpiece frame (a taught tilt); straight down if None.
    """
    peak = np.linalg.norm(np.diff(planned, axis=0), axis=1).max() / period
    if peak > MARGIN * limits.max_tool_speed:
        raise ValueError(
            f"speed {speed_mm_s} mm/s would move the glue head at {peak:.0f} mm/s at "
            f"its fastest, over 90% of the {limits.max_tool_speed:.0f} mm/s limit"
        )


def joint_targets(
    kinematics: Kinematics,
    planned: np.ndarray,
    q0: np.ndarray,
    period: float,
    limits: SafetyLimits,
    speed_mm_s: float,
    axes: np.ndarray | None = None,
) -> np.ndarray:
    """Joint targets of a tip path, refused if a joint would pass :data:`MARGIN` of its limit.

    Parameters
    ----------
    kinematics : Kinematics
    planned : array, shape (n, 3)
        Tip positions, mm, one per control cycle of ``period`` s.
    q0 : array, shape (7,)
        The arm's joint angles now (the first solve's start), rad.
    limits : SafetyLimits
    speed_mm_s : float
        The requested mean speed (for the message).
    axes : array, shape (n, 3), optional
        The nozzle axis of each cycle, workpiece frame (a taught tilt); straight down if None.

    Returns
    -------
    array, shape (n, 7)
        Joint angles, rad.
    """
    joints, _ = kinematics.solve_path(planned, q0, axes=axes)
    joint_speed = np.abs(np.diff(joints, axis=0)).max(axis=0) / period
    too_fast = joint_speed > MARGIN * limits.velocity_limit
    if too_fast.any():
        j = int(np.argmax(too_fast))
        raise ValueError(
            f"speed {speed_mm_s} mm/s would drive joint {j + 1} at "
            f"{np.degrees(joint_speed[j]):.0f} degrees/s, over 90% of its limit"
        )
    return joints
