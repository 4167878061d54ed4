"""A playback controller that is stopped part-way, as by the operator (for the dialogue tests)."""

from __future__ import annotations

from apprentice.skills import RecordedDemonstrationController


class StopsPartWay(RecordedDemonstrationController):
    """The playback controller, stopped when an execution reaches phase ``at`` of its path.

    Parameters
    ----------
    at : float
        Phase of the path at which the stop comes.
    every_other : bool
        Stop only the first, third, ... execution (else every one while :attr:`armed`).

    Attributes
    ----------
    calls : list of (TaskParameters, float)
        Every execution's parameters and start phase, in order.
    armed : bool
        Whether the stop comes at all.
    """

    def __init__(self, at: float, every_other: bool = False):
        self.at, self.every_other, self.armed = at, every_other, True
        self.calls: list = []
        self._done, self._start_phase = 0.0, 0.0
        super().__init__()

    def produce(self, model, params, start_phase=0.0):
        self.calls.append((params, start_phase))
        self._start_phase = start_phase
        return super().produce(model, params, start_phase)

    @property
    def _progress(self) -> float:
        return self._done

    @_progress.setter
    def _progress(self, value: float) -> None:  # the playback sets it after every sample
        self._done = value
        due = self.armed and (not self.every_other or len(self.calls) % 2 == 1)
        if due and self._start_phase + value * (1 - self._start_phase) >= self.at:
            self._stop.set()
