"""Insertion against batch learning on the figurines (the paper's Fig. 6 on the robot).

After Adapt, the learned task should be as good as one learned in a batch from a demonstration
of the whole new figurine. The reference both are measured on is the *combined demonstration*:
the first recording with the re-taught stretch replaced by the partial recording. Batch learning
fits it from scratch (:func:`dmpplus.select_n_kernels`); insertion edits the first model
(:func:`dmpplus.insert`). Both are scored by the MSE of eq. (7) against the combined
demonstration, and timed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

import dmpplus
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.locate import locate

__all__ = ["InsertionComparison", "combined_demonstration", "insertion_vs_batch"]


def combined_demonstration(
    demonstration: Demonstration, t_start: float, t_end: float, partial: Demonstration
) -> Demonstration:
    """``demonstration`` with the samples in ``[t_start, t_end]`` replaced by ``partial``'s.

    Both recordings must share one sampling step; the result is sampled at it.

    Raises
    ------
    ValueError
        If the two sampling steps differ by more than 1%.
    """
    dt = demonstration.duration / (demonstration.n_samples - 1)
    dt_partial = partial.duration / (partial.n_samples - 1)
    if abs(dt_partial - dt) > 0.01 * dt:
        raise ValueError(f"sampling steps differ: {dt} s and {dt_partial} s")
    k_a, k_b = round(t_start / dt), round(t_end / dt)
    position = np.vstack(
        [demonstration.position[:k_a], partial.position, demonstration.position[k_b + 1 :]]
    )
    t = np.arange(len(position)) * dt
    return Demonstration(t=t, position=position, label=f"{demonstration.label}+{partial.label}")


@dataclass(frozen=True)
class InsertionComparison:
    """Insertion and batch learning side by side.

    Attributes
    ----------
    reference : Demonstration
        The combined demonstration.
    inserted, batch : dmpplus.DMPPlus
        The two models.
    mse_inserted, mse_batch : float
        Their MSE against the reference, mm^2.
    seconds_inserted, seconds_batch : float
        Wall time of the insertion and of the batch fit (with its search for N).
    t_start, t_end : float
        Where the partial demonstration was inserted, s on the first model.
    partial_duration : float
        Duration of the inserted demonstration, s (it spans ``t_start`` to ``t_start +
        partial_duration`` on the reference).
    """

    reference: Demonstration
    inserted: dmpplus.DMPPlus
    batch: dmpplus.DMPPlus
    mse_inserted: float
    mse_batch: float
    seconds_inserted: float
    seconds_batch: float
    t_start: float
    t_end: float
    partial_duration: float

    def summary(self) -> dict:
        """The figures as plain numbers."""
        return {
            "mse_inserted_mm2": self.mse_inserted,
            "mse_batch_mm2": self.mse_batch,
            "kernels_inserted": int(self.inserted.n_kernels_),
            "kernels_batch": int(self.batch.n_kernels_),
            "relearned_kernels": len(self.inserted.relearned_kernels_),
            "seconds_inserted": self.seconds_inserted,
            "seconds_batch": self.seconds_batch,
        }


def insertion_vs_batch(
    model: dmpplus.DMPPlus,
    demonstration: Demonstration,
    partial: Demonstration,
    phi: float,
) -> InsertionComparison:
    """Insert ``partial`` into ``model`` and learn the combined demonstration in a batch.

    Parameters
    ----------
    model : dmpplus.DMPPlus
        Learned from ``demonstration``.
    demonstration : Demonstration
        The first, full demonstration.
    partial : Demonstration
        The re-taught stretch.
    phi : float
        MSE threshold, mm^2, for the batch fit and for the new segment's kernels.
    """
    t_start, t_end, _ = locate(model, partial)
    reference = combined_demonstration(demonstration, t_start, t_end, partial)
    start = time.perf_counter()
    inserted = dmpplus.insert(
        model, t_start, t_end, partial.t, partial.position, phi=phi, relative=False
    )
    seconds_inserted = time.perf_counter() - start
    start = time.perf_counter()
    batch = dmpplus.select_n_kernels(
        reference.t, reference.position, phi=phi, decay="linear", relative=False
    )
    seconds_batch = time.perf_counter() - start
    n = min(reference.n_samples, inserted.n_samples_)
    return InsertionComparison(
        reference=reference,
        inserted=inserted,
        batch=batch,
        mse_inserted=dmpplus.mse(reference.position[:n], inserted.rollout()[:n]),
        mse_batch=dmpplus.mse(reference.position, batch.rollout()),
        seconds_inserted=seconds_inserted,
        seconds_batch=seconds_batch,
        t_start=t_start,
        t_end=t_end,
        partial_duration=partial.duration,
    )
