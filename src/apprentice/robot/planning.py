"""Produce's plan: the learned tool path rolled out on the control grid at a requested speed."""

from __future__ import annotations

import numpy as np

from apprentice.robot.task_model import TaskModel, nozzle_axes, tool_path

__all__ = ["plan", "planned_axes"]


def plan(model: TaskModel, speed_mm_s: float, period: float) -> tuple[np.ndarray, float]:
    """The Cartesian rollout on the control grid at a mean tool speed.

    Temporal scaling :math:`\\tau = v_{demo} / v` (the mean speed of the learned path over the
    requested one). The model is a curve in time (``dmpplus`` solves eq. (1) exactly at any
    step), so sampling it once per control cycle executes the very curve that was learned and
    evaluated, whatever the control period.

    Parameters
    ----------
    model : dmpplus.DMPPlus or dmpplus.CartesianDMPPlus
        The learned tool path (mm), or path and pointing.
    speed_mm_s : float
        Requested mean tool speed, > 0.
    period : float
        Control period, s.

    Returns
    -------
    planned : array, shape (n, 3)
        Tip positions, mm, one per control cycle.
    tau : float
        Temporal scaling (``> 1`` is slower than the demonstration).
    """
    if not speed_mm_s > 0:
        raise ValueError(f"speed_mm_s must be > 0, got {speed_mm_s!r}")
    demo_path = tool_path(model)
    length = float(np.linalg.norm(np.diff(demo_path, axis=0), axis=1).sum())
    tau = (length / model.duration_) / speed_mm_s
    n = round(tau * model.duration_ / period) + 1
    return tool_path(model, t=np.arange(n) * period, tau=tau), tau


def planned_axes(model: TaskModel, tau: float, n: int, period: float) -> np.ndarray | None:
    """The taught nozzle axes (n, 3) on :func:`plan`'s grid, or None to hold it vertical.

    Parameters
    ----------
    model : dmpplus.DMPPlus or dmpplus.CartesianDMPPlus
    tau : float
        The plan's temporal scaling.
    n : int
        The plan's number of control cycles.
    period : float
        Control period, s.
    """
    return nozzle_axes(model, t=np.arange(n) * period, tau=tau)
