"""Learn and Adapt, the model-building steps of the LAP controller, free of MuJoCo.

* **Learn** -- a full demonstration becomes a DMP+ with linear decay; the number of kernels is the
  smallest whose reproduction MSE is below ``phi`` (:func:`dmpplus.select_n_kernels`).
* **Adapt** -- a partial demonstration (only a new segment, e.g. a new head) is located on the
  learned path by matching its first and last points to the learned trajectory
  (:func:`~apprentice.robot.locate.locate`), and inserted there with :func:`dmpplus.insert`,
  which re-learns only the kernels around the two junctions.

Every robot controller learns and adapts by them, through :class:`LearnAdapt`:
:class:`~apprentice.robot.controller.LAPController` on the simulated iiwa, the skill server's
playback controller without a robot, and the controller of an arm in another process.
"""

from __future__ import annotations

import logging
import os

import numpy as np

import dmpplus
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.locate import locate

__all__ = ["DEFAULT_PHI", "LearnAdapt", "adapt", "learn", "load_model"]

logger = logging.getLogger(__name__)

#: Default MSE threshold of Learn, mm^2 (an RMS reproduction error of about 0.2 mm).
DEFAULT_PHI = 0.05


def learn(demonstration: Demonstration, phi: float = DEFAULT_PHI) -> dmpplus.DMPPlus:
    """A linear-decay DMP+ of the tool path, with the fewest kernels that reach ``phi``.

    Parameters
    ----------
    demonstration : Demonstration
        A full demonstration (uniformly sampled, e.g. at 50 Hz).
    phi : float
        MSE threshold, mm^2.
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
    return model


def adapt(
    model: dmpplus.DMPPlus, partial_demonstration: Demonstration, phi: float | None = None
) -> dmpplus.DMPPlus:
    """Replace the stretch of ``model`` that ``partial_demonstration`` re-teaches.

    The stretch is found by :func:`~apprentice.robot.locate.locate`; :func:`dmpplus.insert`
    replaces it, re-learning only the kernels near the two junctions besides the new segment's
    own, whose number is chosen with the threshold ``phi`` (``dmpplus.insert``'s default when
    None); ``relearned_kernels_`` on the result lists them.

    Raises
    ------
    ValueError
        If the partial demonstration does not start and end on the learned path.
    """
    t_start, t_end, gap = locate(model, partial_demonstration)
    new = dmpplus.insert(
        model,
        t_start,
        t_end,
        partial_demonstration.t,
        partial_demonstration.position,
        phi=phi,
        relative=False,
    )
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


def load_model(path: str | os.PathLike[str]) -> dmpplus.DMPPlus:
    """The learned DMP+ in a model file (what Learn and Adapt write).

    Raises
    ------
    ValueError
        If the file holds another kind of model (a classic DMP, say), or is not a model file.
    """
    model = dmpplus.load(path)
    if not isinstance(model, dmpplus.DMPPlus):
        raise ValueError(f"{path}: a learned task needs a DMP+ model, found {type(model).__name__}")
    return model


class LearnAdapt:
    """Learn and Adapt of a robot controller, by :func:`learn` and :func:`adapt`.

    A controller class derives from it and adds Produce, stop and status.

    Attributes
    ----------
    phi : float or None
        Threshold of Adapt's new segment, mm^2 (None: :func:`dmpplus.insert`'s default).
    """

    phi: float | None = DEFAULT_PHI

    def learn(self, demonstration: Demonstration, phi: float = DEFAULT_PHI) -> dmpplus.DMPPlus:
        """A linear-decay DMP+ of the tool path with the fewest kernels that reach ``phi``
        (mm^2), by :func:`learn`."""
        return learn(demonstration, phi)

    def adapt(
        self, model: dmpplus.DMPPlus, partial_demonstration: Demonstration
    ) -> dmpplus.DMPPlus:
        """Replace the stretch of ``model`` that ``partial_demonstration`` re-teaches, by
        :func:`adapt` with :attr:`phi`.

        Raises
        ------
        ValueError
            If the partial demonstration does not start and end on the learned path.
        """
        return adapt(model, partial_demonstration, phi=self.phi)
