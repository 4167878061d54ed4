"""A robot controller without a robot: real DMP+ learning and adaptation, played on a clock."""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from apprentice.messages import TaskParameters
from apprentice.robot import learning
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.execution import first_sample
from apprentice.robot.learning import DEFAULT_PHI
from apprentice.robot.task_model import TaskModel, default_times, tool_path

__all__ = ["PlaybackResult", "RecordedDemonstrationController"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlaybackResult:
    """What one playback of a learned path did.

    Attributes
    ----------
    t : array, shape (n,)
        Times of the played samples, s.
    planned : array, shape (n_planned, 3)
        The whole planned path (the DMP+ rollout at the requested speed), mm.
    played : int
        Number of samples played before the end or a stop.
    tau : float
        Temporal scaling (> 1 is slower than the demonstration).
    speed_mm_s : float
        Requested mean tool speed.
    completed : bool
        False if a stop ended the playback early.
    first : int
        Index of the first sample played (0, or where a resumed playback took up the path).
    """

    t: np.ndarray
    planned: np.ndarray
    played: int
    tau: float
    speed_mm_s: float
    completed: bool
    first: int = 0

    @property
    def glue_used_ml(self) -> float:
        """No glue head is attached to a playback: 0."""
        return 0.0

    @property
    def path_length_mm(self) -> float:
        """Length of the path played, mm."""
        p = self.planned[self.first : self.first + self.played]
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0

    def summary(self) -> dict[str, Any]:
        """JSON-friendly figures of the playback."""
        return {
            "completed": self.completed,
            "samples": self.played,
            "planned_samples": len(self.planned) - self.first,
            "phase_start": round(self.first / max(len(self.planned) - 1, 1), 6),
            "phase_end": 1.0
            if self.completed
            else round((self.first + self.played) / max(len(self.planned) - 1, 1), 6),
            "tau": round(self.tau, 4),
            "speed_mm_s": self.speed_mm_s,
            "path_length_mm": round(self.path_length_mm, 1),
            "duration_s": round(
                float(self.t[self.first + self.played - 1] - self.t[self.first])
                if self.played
                else 0.0,
                3,
            ),
        }


class RecordedDemonstrationController:
    """A :class:`RobotController` without a robot: real DMP+ learning, adaptation and rollout.

    * learn: :func:`dmpplus.select_n_kernels` (linear decay) on the demonstration's tool path;
    * adapt: the partial demonstration is located on the learned path by matching its end points
      (``apprentice.robot.locate.locate``, the LAP controller's own rule), then inserted with
      :func:`dmpplus.insert`;
    * produce: the model is rolled out at the requested speed by temporal scaling,
      :math:`\\tau = \\bar v_{demo} / v` (the mean speed of the learned path over the requested
      one), and the samples are *played* on a clock ``time_scale`` times real time (0: as fast
      as possible), checking for a stop request at every sample.

    Parameters
    ----------
    time_scale : float
        Wall-clock seconds per second of path time during playback, >= 0.
    """

    def __init__(self, time_scale: float = 0.0):
        if not (isinstance(time_scale, int | float) and time_scale >= 0):
            raise ValueError(f"time_scale must be a number >= 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._state = "idle"
        self._progress = 0.0

    def learn(self, demonstration: Demonstration, phi: float = DEFAULT_PHI) -> TaskModel:
        """Fit the smallest DMP+ (linear decay) reproducing the demonstration within ``phi``."""
        return learning.learn(demonstration, phi)

    def adapt(self, model: TaskModel, partial_demonstration: Demonstration) -> TaskModel:
        """Insert the partial demonstration where its end points meet the learned path.

        Raises
        ------
        ValueError
            If the partial demonstration does not start and end on the learned path.
        """
        return learning.adapt(model, partial_demonstration)

    def plan(self, model: TaskModel, speed_mm_s: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Times (n,), positions (n, 3) and tau of the rollout at mean speed ``speed_mm_s``."""
        if not (isinstance(speed_mm_s, int | float) and speed_mm_s > 0):
            raise ValueError(f"speed_mm_s must be > 0, got {speed_mm_s!r}")
        path = tool_path(model)
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        tau = (length / model.duration_) / float(speed_mm_s)
        t = tau * default_times(model)
        return t, tool_path(model, t=t, tau=tau), tau

    def produce(
        self, model: TaskModel, params: TaskParameters, start_phase: float = 0.0
    ) -> PlaybackResult:
        """Roll the model out at ``params.speed_mm_s`` and play it from phase ``start_phase``
        (in [0, 1); a stopped playback's ``phase_end`` resumes it); returns early on stop."""
        if params.speed_mm_s is None:
            raise ValueError("params.speed_mm_s must be set to produce a movement")
        t, planned, tau = self.plan(model, params.speed_mm_s)
        first = first_sample(start_phase, len(t))
        self._stop.clear()
        self._set("executing", 0.0)
        start = time.monotonic()
        played = 0
        for k in range(first, len(t)):
            if self._stop.is_set():
                break
            if self.time_scale:
                delay = start + (t[k] - t[first]) * self.time_scale - time.monotonic()
                if delay > 0 and self._stop.wait(delay):
                    break
            played = k - first + 1
            self._progress = played / (len(t) - first)
        completed = first + played == len(t)
        self._set("idle" if completed else "stopped", self._progress)
        return PlaybackResult(
            t=t,
            planned=planned,
            played=played,
            tau=tau,
            speed_mm_s=float(params.speed_mm_s),
            completed=completed,
            first=first,
        )

    def stop(self, reason: str = "operator request") -> None:
        """Ask a running playback to stop at its next sample (any thread)."""
        log.info("stop requested: %s", reason)
        self._stop.set()
        with self._lock:
            if self._state == "executing":
                self._state = "stopping"

    def status(self) -> dict[str, Any]:
        """``{"state": "idle" | "executing" | "stopping" | "stopped", "progress": float}``."""
        with self._lock:
            return {
                "state": self._state,
                "progress": round(self._progress, 4),
                "robot": "none (recorded demonstrations)",
            }

    def _set(self, state: str, progress: float) -> None:
        with self._lock:
            self._state = state
            self._progress = progress
