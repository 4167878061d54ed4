"""Teaching by hand from the station: the operator drags the glue head in the workpiece view.

The page publishes where the pointer is on the workpiece (:class:`~.messages.HandTarget` on
``station/hand``, as often as the pointer moves). :class:`HandGuiding` is both the bus unit
that takes those targets and the skill server's :class:`~apprentice.skills.DemonstrationSource`:

* on the first target while the dialogue is in a teaching state, it starts a guiding session in
  a thread of its own: the arm turns compliant and a :class:`~apprentice.robot.teaching.LiveHand`
  pulls the nozzle tip towards the pointer in every physics step; the control cycle (50 Hz)
  checks, publishes and records the arm's measured joints
  (:meth:`~apprentice.robot.controller.LAPController.guide`);
* when the dialogue asks for the demonstration (the operator said or clicked "stop teaching"),
  :meth:`record` ends the session and returns what the arm did: its measured joints and their
  forward kinematics, never the pointer's path.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from apprentice.bus import Bus, Unit
from apprentice.robot.controller import LAPController, RobotFault
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.teaching import LiveHand
from apprentice.station.messages import HAND, HandTarget

__all__ = ["HandGuiding"]

log = logging.getLogger(__name__)

#: Controller states in which the arm may be taken by hand.
_FREE = ("idle", "stopped", "fault")


class HandGuiding(Unit):
    """The operator's hand on the simulated arm, and the demonstrations it gives.

    Parameters
    ----------
    bus : Bus
    controller : LAPController
        Of the simulated arm (paced in real time, so that the arm follows the pointer live).
    teaching : callable
        ``teaching() -> bool``: whether the dialogue is in teaching mode (or taking the
        demonstration just given). The arm is taken by hand only then, and only when the
        controller is not busy; a session ends (and its recording is dropped) if teaching mode
        ends without the demonstration being asked for (a cancel, a stop).
    hand : LiveHand, optional

    Attributes
    ----------
    recorded : list of Demonstration
        The demonstrations handed to the skill server, oldest first.
    """

    def __init__(
        self,
        bus: Bus,
        controller: LAPController,
        teaching: Callable[[], bool],
        hand: LiveHand | None = None,
        name: str = "hand",
    ) -> None:
        super().__init__(bus, name=name)
        self.controller = controller
        self.teaching = teaching
        self.hand = hand or LiveHand()
        self.recorded: list[Demonstration] = []
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._finish = threading.Event()
        self._result: Demonstration | None = None
        self._error: BaseException | None = None
        self._label = "station"

    async def on_start(self) -> None:
        self.subscribe(HAND, self.on_target, inline=True)

    async def on_stop(self) -> None:
        self._end_session()

    @property
    def guiding(self) -> bool:
        """Whether a guiding session runs now."""
        with self._lock:
            return self._thread is not None and self._thread.is_alive()

    def on_target(self, target: HandTarget) -> None:
        """Move the hand (and start a session on the first target in teaching mode)."""
        if not target.active:
            self.hand.release()
            return
        if not self.guiding:
            if not (self.teaching() and self.controller.status().state in _FREE):
                return
            self._start_session()
        self.hand.pull_to(target.x_mm, target.y_mm)

    def _start_session(self) -> None:
        with self._lock:
            self._finish.clear()
            self._result = self._error = None
            self._thread = threading.Thread(target=self._session, name="hand-guiding", daemon=True)
            self._thread.start()
        self.log.info("the operator took the glue head: the arm is compliant")

    def _session(self) -> None:
        def until() -> bool:
            return self._finish.is_set() or not self.teaching()

        try:
            result = self.controller.guide(self.hand, self._label, until)
            if self._finish.is_set():
                self._result = result
            else:
                self.log.info("teaching mode ended: the guided movement is dropped")
        except BaseException as exc:  # a fault or stop: record() reports it
            self._error = exc
            self.log.warning("hand guiding ended: %s", exc)
        finally:
            self.hand.release()

    def _end_session(self) -> None:
        self._finish.set()
        with self._lock:
            thread = self._thread
        if thread is not None:
            thread.join(timeout=5.0)

    # -- DemonstrationSource
    def record(self, label: str) -> Demonstration:
        """End the guiding session and return what the arm did, labelled ``label``.

        Raises
        ------
        KeyError
            If the operator has not guided the glue head since teaching began.
        RobotFault
            If a fault or a stop ended the session.
        """
        self._end_session()
        with self._lock:
            self._thread = None
            result, error = self._result, self._error
            self._result = self._error = None
        if isinstance(error, RobotFault):
            raise error
        if error is not None:
            raise RuntimeError(f"hand guiding failed: {error}") from error
        if result is None:
            raise KeyError(
                "you have not guided my glue head yet: drag it over the workpiece view, "
                "then say 'stop teaching'"
            )
        demo = Demonstration(
            t=result.t, position=result.position, joints=result.joints, label=label
        )
        self.recorded.append(demo)
        return demo
