"""Learn and Adapt, the model-building steps of the LAP controller, free of MuJoCo.

* **Learn** -- a full demonstration becomes a DMP+ with linear decay; the number of kernels is the
  smallest whose reproduction MSE is below ``phi`` (:func:`dmpplus.select_n_kernels`). When the
  recorded nozzle axis leaves the vertical by more than :data:`VERTICAL_TOLERANCE_RAD` (the
  operator tilted the glue head), the model is a pose DMP+ (:class:`dmpplus.CartesianDMPPlus`,
  as many kernels) of the tip path and the nozzle's pointing (:mod:`~apprentice.robot.pointing`),
  so that Produce tilts the nozzle as it was taught; otherwise the nozzle is held vertical, as
  the inverse kinematics does by default.
* **Adapt** -- a partial demonstration (only a new segment, e.g. a new head) is located on the
  learned path by matching its first and last points to the learned trajectory
  (:func:`~apprentice.robot.locate.locate`), and inserted there with :func:`dmpplus.insert`,
  which re-learns only the kernels around the two junctions; on a pose model the new segment's
  pointing is inserted with its path.

Both robot-side controllers use them: :class:`~apprentice.robot.controller.LAPController` on the
simulated iiwa and the skill server's playback controller without a robot.
"""

from __future__ import annotations

import logging
import os

import numpy as np

import dmpplus
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.locate import locate
from apprentice.robot.pointing import pointing, tilt
from apprentice.robot.task_model import TaskModel

__all__ = ["DEFAULT_PHI", "VERTICAL_TOLERANCE_RAD", "adapt", "learn", "load_model"]

logger = logging.getLogger(__name__)

#: Default MSE threshold of Learn, mm^2 (an RMS reproduction error of about 0.2 mm).
DEFAULT_PHI = 0.05

#: Largest tilt of the recorded nozzle axis from the vertical, rad, with which a demonstration
#: still holds the nozzle vertical (5 degrees: the simulated hand wobbles by up to 3 degrees).
VERTICAL_TOLERANCE_RAD = float(np.radians(5.0))


def learn(demonstration: Demonstration, phi: float = DEFAULT_PHI) -> TaskModel:
    """A linear-decay DMP+ of the tool path, with the fewest kernels that reach ``phi``.

    Parameters
    ----------
    demonstration : Demonstration
        A full demonstration (uniformly sampled, e.g. at 50 Hz).
    phi : float
        MSE threshold, mm^2.

    Returns
    -------
    dmpplus.DMPPlus or dmpplus.CartesianDMPPlus
        The tip path (3-D), or the path and the nozzle's pointing (7-D, as many kernels) when
        the demonstration tilts the nozzle (module notes).
    """
    model = dmpplus.select_n_kernels(
        demonstration.t, demonstration.position, phi=phi, decay="linear", relative=False
    )
    logger.info(
        "learned %r: %d kernels, MSE %.4f mm^2 (phi %.4g)",
        demonstration.label,
        model.n_kernels_,
        model.mse_,
        phi,
    )
    s = _tilted_pointing(demonstration)
    if s is None:
        return model
    pose = dmpplus.CartesianDMPPlus(model.n_kernels_).fit(
        demonstration.t, np.c_[demonstration.position, s]
    )
    logger.info(
        "learned the tilt of %r too (up to %.1f degrees from vertical): a pose DMP+ of %d kernels",
        demonstration.label,
        np.degrees(tilt(s).max()),
        pose.n_kernels_,
    )
    return pose


def _tilted_pointing(demonstration: Demonstration) -> np.ndarray | None:
    """The nozzle's pointing (n, 4) if the demonstration tilts it, else None (module notes)."""
    if demonstration.orientation is None:
        return None
    s = pointing(demonstration.orientation)
    return s if float(tilt(s).max()) > VERTICAL_TOLERANCE_RAD else None


def adapt(
    model: TaskModel, partial_demonstration: Demonstration, phi: float | None = None
) -> TaskModel:
    """Replace the stretch of ``model`` that ``partial_demonstration`` re-teaches.

    The stretch is found by :func:`~apprentice.robot.locate.locate`; :func:`dmpplus.insert`
    replaces it, re-learning only the kernels near the two junctions besides the new segment's
    own, whose number is chosen with the threshold ``phi`` (``dmpplus.insert``'s default when
    None); ``relearned_kernels_`` on the result lists them. On a pose model the segment's
    pointing (vertical if the partial demonstration recorded no orientation) is inserted with
    its path; a path model keeps the nozzle vertical.

    Raises
    ------
    ValueError
        If the partial demonstration does not start and end on the learned path.
    """
    t_start, t_end, gap = locate(model, partial_demonstration)
    t_new, path = partial_demonstration.t, partial_demonstration.position
    new: TaskModel
    if isinstance(model, dmpplus.CartesianDMPPlus):
        orientation = partial_demonstration.orientation
        s = np.tile([1.0, 0.0, 0.0, 0.0], (len(path), 1))
        y_new = np.c_[path, s if orientation is None else pointing(orientation)]
        new = dmpplus.insert(model, t_start, t_end, t_new, y_new, phi=phi, relative=False)
    else:
        if _tilted_pointing(partial_demonstration) is not None:
            logger.warning(
                "%r tilts the nozzle, but the task was taught with it vertical: only the path "
                "is re-taught (teach the whole task again to teach a tilt)",
                partial_demonstration.label,
            )
        new = dmpplus.insert(model, t_start, t_end, t_new, path, phi=phi, relative=False)
    relearned = np.asarray(new.relearned_kernels_)
    logger.info(
        "adapted with %r: replaced %.2f-%.2f s (end points %.2f mm off); re-learned %d of %d "
        "kernels (%d to %d)",
        partial_demonstration.label,
        t_start,
        t_end,
        gap,
        len(relearned),
        new.n_kernels_,
        relearned.min(),
        relearned.max(),
    )
    return new


def load_model(path: str | os.PathLike[str]) -> TaskModel:
    """The learned DMP+ (or pose DMP+) in a model file (what Learn and Adapt write).

    Raises
    ------
    ValueError
        If the file holds another kind of model (a classic DMP, say), or is not a model file.
    """
    model = dmpplus.load(path)
    if isinstance(model, dmpplus.CartesianDMPPlus):
        return model
    if not isinstance(model, dmpplus.DMPPlus):
        raise ValueError(f"{path}: a learned task needs a DMP+ model, found {type(model).__name__}")
    return model
