"""A learned task's model: a DMP+ of the tool path, or a pose DMP+ of path and nozzle pointing.

A demonstration that holds the nozzle vertical is learned as a 3-D :class:`dmpplus.DMPPlus` of
the tip path (mm, workpiece frame); one that tilts the nozzle as a
:class:`dmpplus.CartesianDMPPlus` of the tip path and the nozzle's pointing
(:mod:`~apprentice.robot.pointing`), shape (n, 7), on one phase. The functions here read either
the same way. numpy and dmpplus only, no MuJoCo (the playback controller uses them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

import dmpplus
from apprentice.robot.pointing import axis_of

__all__ = ["TaskModel", "default_times", "nozzle_axes", "tool_path"]

#: What Learn makes and Adapt and Produce take.
TaskModel = dmpplus.DMPPlus | dmpplus.CartesianDMPPlus


def tool_path(model: TaskModel, t: ArrayLike | None = None, tau: float = 1.0) -> np.ndarray:
    """The tip path (n, 3), mm, reproduced at times ``t`` (default: the demonstration's)."""
    # a plain rollout() when nothing else is asked: the station locates a re-taught stretch on
    # a recorded path that stands in for a model through rollout() and default_times() alone
    y = model.rollout() if t is None and tau == 1.0 else model.rollout(t=t, tau=tau)
    return y[:, :3] if isinstance(model, dmpplus.CartesianDMPPlus) else y


def nozzle_axes(
    model: TaskModel, t: ArrayLike | None = None, tau: float = 1.0
) -> np.ndarray | None:
    """The taught nozzle axes (n, 3), workpiece frame, at times ``t``; None if held vertical."""
    if not isinstance(model, dmpplus.CartesianDMPPlus):
        return None
    return axis_of(model.rollout(t=t, tau=tau)[:, 3:])


def default_times(model: TaskModel) -> np.ndarray:
    """The demonstration's sample times, s, shape (n_samples,)."""
    inner = model.dmp_ if isinstance(model, dmpplus.CartesianDMPPlus) else model
    return inner.default_times()


def n_path_dims(model: TaskModel) -> int:
    """Dimensions of the tool path the model reproduces (3 for a task model)."""
    return 3 if isinstance(model, dmpplus.CartesianDMPPlus) else int(model.n_dims_)
