"""The robot on the bus: robot state out at 50 Hz, the ``robot/stop`` service in.

:class:`RobotUnit` connects a :class:`~apprentice.robot.controller.LAPController` to a
:class:`~apprentice.bus.Bus`: the controller publishes every control cycle's
:class:`~apprentice.messages.RobotState` on ``robot/state`` while it moves the arm; between skills
and whenever no cycle has published for one period, a thread of the unit publishes the arm's
state on the same topic, so that the state stream -- the watchdog's heartbeat -- never pauses,
whatever the event loop or the skill is busy with (a real arm's controller streams its state the
same way, independently of the dialogue); and
``robot/stop`` requests reach the controller's per-cycle stop check.
"""

from __future__ import annotations

import threading

from apprentice.bus import Bus, Unit
from apprentice.messages import services, topics
from apprentice.robot.controller import LAPController

__all__ = ["RobotUnit"]


class RobotUnit(Unit):
    """Bus unit of the robot side.

    Parameters
    ----------
    bus : Bus
    controller : LAPController
        Its ``publish`` is set to publish on ``robot/state``.
    idle_period_s : float
        Period of the resting-state publication, s.
    """

    def __init__(
        self, bus: Bus, controller: LAPController, idle_period_s: float = 0.02, name: str = "robot"
    ) -> None:
        super().__init__(bus, name=name)
        if not idle_period_s > 0:
            raise ValueError(f"idle_period_s must be > 0, got {idle_period_s!r}")
        self.controller = controller
        self.idle_period_s = float(idle_period_s)
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None

    async def on_start(self) -> None:
        self.controller.publish = lambda state: self.bus.publish(topics.ROBOT_STATE, state)
        self.advertise(services.ROBOT_STOP, self.controller.handle_stop)
        self._halt.clear()
        self._thread = threading.Thread(target=self._stream, name=f"{self.name}-state", daemon=True)
        self._thread.start()

    def _stream(self) -> None:
        while not self._halt.wait(self.idle_period_s):
            try:
                self.controller.publish_idle_state(self.idle_period_s)
            except Exception:  # a bad state must not end the stream
                self.log.exception("publishing the resting state failed")

    async def on_stop(self) -> None:
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        self.controller.publish = None
