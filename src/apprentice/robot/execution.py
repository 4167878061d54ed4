"""What one Produce did: :class:`ExecutionResult`, and the tolerance Produce is held to.

A path's *phase* is the linear canonical system's :math:`s = t / (\\tau T) \\in [0, 1]`: with
linear decay it is proportional to time, so the sample of a plan at a phase does not depend on
the speed, and an execution stopped at phase ``s`` is resumed by producing the plan from ``s``
on -- at the same speed or another -- with the glue valve shut over what was already laid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from apprentice.robot.glue import GlueDeposit
from apprentice.robot.safety import Fault

__all__ = ["TRACKING_TOLERANCE_MM", "ExecutionResult", "first_sample"]

#: Stated tolerance of Produce: the executed tip stays within this of the plan, mm.
TRACKING_TOLERANCE_MM = 1.0


@dataclass(frozen=True)
class ExecutionResult:
    """What one Produce did.

    Attributes
    ----------
    t : array, shape (n,)
        Robot time of each executed cycle, s from the start of gluing.
    planned : array, shape (n_planned, 3)
        Planned tip positions (the DMP rollout), mm, one per cycle; ``n < n_planned`` when a
        fault ended the execution early.
    executed : array, shape (n, 3)
        Measured tip positions at the end of each cycle, mm.
    joints : array, shape (n, 7)
        Measured joint angles, rad.
    valve_open : array of bool, shape (n,)
    glue : GlueDeposit
    tau : float
        Temporal scaling used.
    speed_mm_s : float
        Requested mean tool speed.
    completed : bool
        False if a fault or a stop request ended the execution early.
    fault : Fault or None
    wall_seconds : float
        Wall-clock time of the gluing loop (for the real-time factor).
    first_sample : int
        Index in the whole path's plan of the first sample this execution planned (0, or
        where a resumed execution took up the path); ``planned`` is the plan from there on.
    path_samples : int
        Samples of the whole path's plan at this speed.
    """

    t: np.ndarray
    planned: np.ndarray
    executed: np.ndarray
    joints: np.ndarray
    valve_open: np.ndarray
    glue: GlueDeposit
    tau: float
    speed_mm_s: float
    completed: bool
    fault: Fault | None = None
    wall_seconds: float = 0.0
    first_sample: int = 0
    path_samples: int = 0

    @property
    def phase_start(self) -> float:
        """Phase :math:`s = t / (\\tau T)` in [0, 1] of the path where this execution began."""
        return _phase(self.first_sample, self._whole)

    @property
    def phase_end(self) -> float:
        """Phase of the first sample *not* executed: where a resumed execution takes up the
        path (1 when it was completed)."""
        if self.completed:
            return 1.0
        return _phase(self.first_sample + len(self.executed), self._whole)

    @property
    def _whole(self) -> int:
        return self.path_samples or self.first_sample + len(self.planned)

    @property
    def glue_used_ml(self) -> float:
        """Glue laid, ml."""
        return float(self.glue.volume_ml)

    @property
    def tracking_error_mm(self) -> np.ndarray:
        """Distance of each executed sample from its planned one, mm, shape (n,)."""
        return np.linalg.norm(self.executed - self.planned[: len(self.executed)], axis=1)

    @property
    def sim_seconds(self) -> float:
        """Robot time the gluing took, s."""
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def realtime_factor(self) -> float:
        """Robot seconds per wall second."""
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else float("inf")

    def summary(self) -> dict[str, Any]:
        """Key figures as plain numbers (for logs, events and reports)."""
        err = self.tracking_error_mm
        return {
            "completed": self.completed,
            "fault": None if self.fault is None else self.fault.kind,
            "samples": len(self.executed),
            "duration_s": round(self.sim_seconds, 3),
            "tau": round(self.tau, 4),
            "max_error_mm": round(float(err.max()), 4) if len(err) else 0.0,
            "rms_error_mm": round(float(np.sqrt(np.mean(err**2))), 4) if len(err) else 0.0,
            "glue_ml": round(self.glue.volume_ml, 4),
            "realtime_factor": round(self.realtime_factor, 1),
            "planned_samples": len(self.planned),
            "phase_start": round(self.phase_start, 6),
            "phase_end": round(self.phase_end, 6),
        }


def _phase(sample: int, n_samples: int) -> float:
    """The phase of sample ``sample`` of a plan of ``n_samples`` (linear in time, eq. of the
    linear canonical system)."""
    return min(sample / (n_samples - 1), 1.0) if n_samples > 1 else 1.0


def first_sample(start_phase: float, n_samples: int) -> int:
    """The sample of an ``n_samples`` plan at phase ``start_phase`` (the inverse of the phase).

    Raises
    ------
    ValueError
        If ``start_phase`` is not a number in [0, 1).
    """
    if not 0.0 <= start_phase < 1.0:
        raise ValueError(f"start_phase must be in [0, 1), got {start_phase!r}")
    return min(round(start_phase * (n_samples - 1)), n_samples - 1)
