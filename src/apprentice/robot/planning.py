"""Produce's plan: the learned tool path rolled out on the control grid at a requested speed."""

from __future__ import annotations

import numpy as np

import dmpplus

__all__ = ["plan"]


def plan(model: dmpplus.DMPPlus, speed_mm_s: float, period: float) -> tuple[np.ndarray, float]:
    """The Cartesian rollout on the control grid at a mean tool speed.

    Temporal scaling :math:`\\tau = v_{demo} / v` (the mean speed of the learned path over the
    requested one). The model is a curve in time (``dmpplus`` solves eq. (1) exactly at any
    step), so sampling it once per control cycle executes the very curve that was learned and
    evaluated, whatever the control period.

    Parameters
    ----------
    model : dmpplus.DMPPlus
        The learned tool path (mm).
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
    demo_path = model.rollout()
    length = float(np.linalg.norm(np.diff(demo_path, axis=0), axis=1).sum())
    tau = (length / model.duration_) / speed_mm_s
    n = round(tau * model.duration_ / period) + 1
    return model.rollout(t=np.arange(n) * period, tau=tau), tau
