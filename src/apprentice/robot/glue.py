"""Glue on the workpiece: where the nozzle laid it while executing a path.

The nozzle dispenses while the glue valve is open. A **continuous** bead is the executed tip path
wherever the valve was open, projected on the workpiece surface; **point** glue is a dot every
``spacing`` millimetres of executed arc length. The volume used comes from the bead's cross-section
(a 3 mm wide half-round bead) or the dot volume.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = ["BEAD_WIDTH_MM", "DOT_VOLUME_ML", "GlueDeposit", "deposit"]

#: Width of a continuous bead, mm.
BEAD_WIDTH_MM = 3.0
#: Volume of one glue dot, ml.
DOT_VOLUME_ML = 0.01
_BEAD_ML_PER_MM = (
    np.pi * (BEAD_WIDTH_MM / 2) ** 2 / 2 / 1000.0
)  # half-round cross-section, mm^3 -> ml


@dataclass(frozen=True)
class GlueDeposit:
    """The glue laid by one execution, in the workpiece frame (mm, on the surface z = 0).

    Attributes
    ----------
    glue_type : {"continuous", "point"}
    beads : list of array, shape (n_i, 2)
        Continuous beads (polylines), one per stretch the valve was open.
    dots : array, shape (n_dots, 2)
        Glue dots.
    volume_ml : float
        Glue used.
    spacing_mm : float or None
        Dot spacing (point glue).
    """

    glue_type: Literal["continuous", "point"]
    beads: list[np.ndarray] = field(default_factory=list)
    dots: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    volume_ml: float = 0.0
    spacing_mm: float | None = None

    @property
    def length_mm(self) -> float:
        """Total bead length, mm (0 for point glue)."""
        return float(sum(np.linalg.norm(np.diff(b, axis=0), axis=1).sum() for b in self.beads))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [a, b) of the True runs of ``mask``."""
    padded = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(int)))
    return list(zip(edges[::2], edges[1::2], strict=True))


def deposit(
    executed_mm: np.ndarray,
    valve_open: np.ndarray,
    glue_type: Literal["continuous", "point"],
    spacing_mm: float | None = None,
) -> GlueDeposit:
    """The glue laid along an executed tip path.

    Parameters
    ----------
    executed_mm : array, shape (n_samples, 3)
        Measured nozzle tip positions, workpiece frame, mm.
    valve_open : array of bool, shape (n_samples,)
        Whether the valve was open at each sample.
    glue_type : {"continuous", "point"}
    spacing_mm : float, optional
        Distance between dots (required for point glue), mm.

    Raises
    ------
    ValueError
        On mismatched shapes, an unknown ``glue_type`` or a missing/non-positive spacing.
    """
    executed = np.asarray(executed_mm, dtype=float)
    valve = np.asarray(valve_open, dtype=bool)
    if executed.ndim != 2 or executed.shape[1] != 3 or valve.shape != (len(executed),):
        raise ValueError(
            f"executed_mm must be (n, 3) and valve_open (n,); got {executed.shape}, {valve.shape}"
        )
    if glue_type == "continuous":
        beads = [executed[a:b, :2].copy() for a, b in _runs(valve) if b - a >= 2]
        volume = sum(np.linalg.norm(np.diff(b, axis=0), axis=1).sum() for b in beads)
        return GlueDeposit("continuous", beads=beads, volume_ml=float(volume * _BEAD_ML_PER_MM))
    if glue_type != "point":
        raise ValueError(f"glue_type must be 'continuous' or 'point', got {glue_type!r}")
    if spacing_mm is None or not spacing_mm > 0:
        raise ValueError(f"point glue needs spacing_mm > 0, got {spacing_mm!r}")
    dots = []
    for a, b in _runs(valve):
        xy = executed[a:b, :2]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        at = np.arange(0.0, s[-1] + 1e-9, spacing_mm)
        dots.append(np.column_stack([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])]))
    dots_arr = np.vstack(dots) if dots else np.zeros((0, 2))
    return GlueDeposit(
        "point", dots=dots_arr, volume_ml=len(dots_arr) * DOT_VOLUME_ML, spacing_mm=spacing_mm
    )
