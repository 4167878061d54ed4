"""The simulated iiwa for a dialogue session: the LAP controller and the watchdog's timeout.

Used by ``apprentice station`` and ``apprentice chat --robot sim``; the session puts the arm on
its bus and starts the watchdog itself (:class:`apprentice.app.session.Session`)::

    controller = sim_controller()
    source = KinaestheticDemonstrations(controller)
    config = SessionConfig(controller=controller, demonstrations=source,
                           watchdog=WatchdogConfig(heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S))
    async with Session(config) as session:
        ...
"""

from __future__ import annotations

from apprentice.robot.controller import LAPController
from apprentice.robot.simulation import SimulatedIiwa

__all__ = ["HEARTBEAT_TIMEOUT_S", "sim_controller"]

#: The watchdog's heartbeat timeout with the arm simulated in the same process, s (as the
#: demo's: on a loaded machine the whole process may pause longer than a real arm's 0.1 s).
HEARTBEAT_TIMEOUT_S = 0.5


def sim_controller(time_scale: float = 1.0) -> LAPController:
    """The LAP controller of a MuJoCo iiwa paced at ``time_scale`` wall seconds per second."""
    return LAPController(SimulatedIiwa(time_scale=time_scale))
