"""The control loop: joint targets streamed one per cycle, every measured state checked.

Every cycle, the measured state is checked against :class:`~.safety.SafetyLimits` and against a
pending stop request before the next command goes out: a fault or a stop holds the arm in the
cycle it is seen. Each measured state is handed to ``on_state`` (the controller publishes it).

The loop's *heartbeat* is :attr:`ControlLoop.last_cycle`, the time a control cycle last
completed; only :meth:`ControlLoop.beat`, called by the loop after each exchange with the arm,
moves it. Whatever else publishes the robot's state while the loop runs (the unit's stream that
keeps the bus's state topic alive) sends this heartbeat as it is, so a stalled loop shows as a
heartbeat that falls behind the stamps, and the watchdog stops the arm.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

from apprentice.robot.interface import JointState, RobotInterface
from apprentice.robot.safety import Fault, SafetyLimits

__all__ = ["ControlLoop"]

logger = logging.getLogger(__name__)

#: faults of a measurement that cannot be trusted: it is not recorded as executed
_UNTRUSTED = frozenset({"invalid_state", "stale_state"})


class ControlLoop:
    """Streams targets to an arm and watches it; a stop may be requested from any thread.

    Parameters
    ----------
    robot : RobotInterface
    limits : SafetyLimits
    on_state : callable
        ``on_state(state, executing, valve_open)`` for every measured state (``valve_open``: the
        glue valve at that cycle, as :meth:`run` was given it); ``executing`` is false once a
        fault is seen.
    """

    def __init__(
        self,
        robot: RobotInterface,
        limits: SafetyLimits,
        on_state: Callable[[JointState, bool, bool], None],
    ) -> None:
        self.robot = robot
        self.limits = limits
        self.on_state = on_state
        self._stop = threading.Event()
        self._stop_reason = ""
        self._running = False
        #: ``time.monotonic()`` when a control cycle last completed (None before the first)
        self.last_cycle: float | None = None

    # -- the heartbeat
    @property
    def running(self) -> bool:
        """Whether control cycles are being run now (inside :meth:`run` or :meth:`cycling`)."""
        return self._running

    @contextmanager
    def cycling(self) -> Iterator[None]:
        """Mark a stretch of control cycles run elsewhere (teaching runs its own cycles)."""
        self._running = True
        self.beat()
        try:
            yield
        finally:
            self._running = False

    def beat(self) -> float:
        """Record that a control cycle has just completed; returns its time (monotonic, s)."""
        self.last_cycle = time.monotonic()
        return self.last_cycle

    # -- stop requests
    def request_stop(self, reason: str) -> None:
        """Ask the loop to hold the arm at its next cycle (thread-safe)."""
        self._stop_reason = reason
        self._stop.set()

    def clear_stop(self) -> None:
        """Forget an earlier stop request (a new skill begins)."""
        self._stop.clear()

    @property
    def stop_requested(self) -> bool:
        """Whether a stop request is pending."""
        return self._stop.is_set()

    def stop_fault(self, stamp: float) -> Fault:
        """The :class:`Fault` that a pending stop request becomes."""
        return Fault("stop_request", f"Stopped: {self._stop_reason}.", stamp)

    # -- the loop
    def check(self, state: JointState, previous: JointState | None) -> Fault | None:
        """The fault of one measured state: a broken limit, else a pending stop, else None."""
        fault = self.limits.check(state, previous)
        if fault is None and self._stop.is_set():
            fault = self.stop_fault(state.stamp)
        return fault

    def run(
        self,
        targets: np.ndarray,
        executing: bool,
        records: list[JointState] | None = None,
        on_progress: Callable[[float], None] | None = None,
        valve: np.ndarray | None = None,
    ) -> Fault | None:
        """Stream joint targets, one per cycle, checking every measured state.

        Parameters
        ----------
        targets : array, shape (n, 7)
            Joint angles, rad.
        executing : bool
            Whether these cycles are gluing (passed on to ``on_state``).
        records : list, optional
            Every measured state is appended to it, except one that is malformed, not finite
            or stale (not a measurement of the arm).
        on_progress : callable, optional
            Called with the fraction done every 25 cycles.
        valve : array of bool, shape (n,), optional
            The glue valve at each target (passed on to ``on_state``); shut if not given.

        Returns
        -------
        Fault or None
            What ended the loop early (the arm is then held), or None when every target was sent.
        """
        with self.cycling():
            return self._run(targets, executing, records, on_progress, valve)

    def _run(self, targets, executing, records, on_progress, valve) -> Fault | None:
        previous = self.robot.read_state()
        for k, q in enumerate(targets):
            if self._stop.is_set():
                self.robot.hold()
                return self.stop_fault(previous.stamp)
            self.robot.command_joints(q)
            state = self.robot.wait_cycle()
            self.beat()
            fault = self.limits.check(state, previous)
            if records is not None and (fault is None or fault.kind not in _UNTRUSTED):
                records.append(state)
            ok = fault is None
            self.on_state(state, executing and ok, ok and valve is not None and bool(valve[k]))
            if fault is not None:
                self.robot.hold()
                logger.warning("fault at t=%.3f s: %s -- arm stopped", state.stamp, fault.message)
                return fault
            if on_progress is not None and k % 25 == 0:
                on_progress(k / len(targets))
            previous = state
        return None
