"""The simulated iiwa for a dialogue session: the LAP controller and the watchdog's timeout.

Used by ``apprentice station`` and ``apprentice chat --robot sim``; the session puts the arm on
its bus and starts the watchdog itself (:class:`apprentice.app.session.Session`)::

    with open_knowledge(store) as kb:
        controller = sim_controller(kb=kb)
        source = KinaestheticDemonstrations(controller)
        config = SessionConfig(knowledge=kb, controller=controller, demonstrations=source,
                               watchdog=WatchdogConfig(heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S))
        async with Session(config) as session:
            ...
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from apprentice.robot.controller import LAPController
from apprentice.robot.figurines import figurine
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.skills import workpiece_outline

if TYPE_CHECKING:
    from apprentice.knowledge import KnowledgeBase

__all__ = ["HEARTBEAT_TIMEOUT_S", "sim_controller"]

#: The watchdog's heartbeat timeout with the arm simulated in the same process, s (as the
#: demo's: on a loaded machine the whole process may pause longer than a real arm's 0.1 s).
HEARTBEAT_TIMEOUT_S = 0.5


def sim_controller(time_scale: float = 1.0, kb: KnowledgeBase | None = None) -> LAPController:
    """The LAP controller of a MuJoCo iiwa paced at ``time_scale`` wall seconds per second.

    Its glue valve opens along the outlines of the workpieces of ``kb`` (those added to it
    included); without one, along the shipped figurines'.
    """
    outline = figurine if kb is None else functools.partial(workpiece_outline, kb)
    return LAPController(SimulatedIiwa(time_scale=time_scale), outline=outline)
