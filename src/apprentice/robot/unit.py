"""The robot on the bus: robot state out at 50 Hz, the ``robot/stop`` service in.

:class:`RobotUnit` connects a :class:`~apprentice.robot.controller.LAPController` to a
:class:`~apprentice.bus.Bus`: the controller publishes every control cycle's
:class:`~apprentice.messages.RobotState` on ``robot/state`` while it moves the arm, the unit
publishes the resting arm's state on the same topic between skills (so the watchdog's liveness
check always sees a heartbeat), and ``robot/stop`` requests reach the controller's per-cycle
stop check.
"""

from __future__ import annotations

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

    async def on_start(self) -> None:
        self.controller.publish = lambda state: self.bus.publish(topics.ROBOT_STATE, state)
        self.advertise(services.ROBOT_STOP, self.controller.handle_stop)
        self.every(self.idle_period_s, self.controller.publish_idle_state, name="idle_state")

    async def on_stop(self) -> None:
        self.controller.publish = None
