"""The simulated iiwa on a dialogue session's bus: the LAP controller, its bus unit, the watchdog.

Used by ``apprentice station`` and ``apprentice chat --robot sim``::

    controller = sim_controller()
    source = KinaestheticDemonstrations(controller)
    config = SessionConfig(controller=controller, demonstrations=source)
    async with Session(config) as session, SimRobot(session.bus, controller) as robot:
        ...
"""

from __future__ import annotations

from apprentice.bus import Bus
from apprentice.robot.controller import LAPController
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.unit import RobotUnit
from apprentice.watchdog import Watchdog, WatchdogConfig

__all__ = ["HEARTBEAT_TIMEOUT_S", "SimRobot", "sim_controller"]

#: The watchdog's heartbeat timeout with the arm simulated in the same process, s (as the
#: demo's: on a loaded machine the whole process may pause longer than a real arm's 0.1 s).
HEARTBEAT_TIMEOUT_S = 0.5


def sim_controller(time_scale: float = 1.0) -> LAPController:
    """The LAP controller of a MuJoCo iiwa paced at ``time_scale`` wall seconds per second."""
    return LAPController(SimulatedIiwa(time_scale=time_scale))


class SimRobot:
    """The robot unit and the watchdog of a simulated arm (``async with``).

    ``heartbeat_timeout_s`` is the watchdog's (:data:`HEARTBEAT_TIMEOUT_S` by default).

    Attributes
    ----------
    robot : RobotUnit
    watchdog : Watchdog
    """

    def __init__(
        self,
        bus: Bus,
        controller: LAPController,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
    ) -> None:
        self.robot = RobotUnit(bus, controller)
        self.watchdog = Watchdog(bus, WatchdogConfig(heartbeat_timeout_s=heartbeat_timeout_s))

    @property
    def units(self) -> list:
        return [self.robot, self.watchdog]

    async def __aenter__(self) -> SimRobot:
        await self.robot.start()
        await self.watchdog.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.watchdog.stop()
        await self.robot.stop()
