"""The station joined to a system that runs in other processes (``apprentice station --connect``).

The dialogue, the skill server, the knowledge base and the arm run under ``apprentice serve``;
the station's process holds only its own units (telemetry, camera, speech, the servers) on a
Zenoh bus. :class:`RemoteSystem` is what the station needs of the others, through the bus only:

* the arm's geometry for the telemetry and the camera, from the cell's model (the arm itself is
  seen through ``robot/state``, which the camera renders);
* the task's parameters from the state publisher's beat (``knowledge/active_task``);
* STOP: the dialogue's urgent stop (``gui/command``) and the robot's ``robot/stop`` service;
* the workpieces and the learned tasks, read from the knowledge unit's ``knowledge/query``
  (:class:`~apprentice.knowledge.service.BusBackend`);
* :attr:`RemoteSystem.robot`, the robot as a unit of the control page, alive while its state
  stream is (the control unit's heartbeat).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from apprentice.bus import Bus, Unit
from apprentice.dialogue.frame import GUI_TOPIC, GuiCommand
from apprentice.messages import (
    ActiveTask,
    StopRequest,
    StopResponse,
    TaskParameters,
    services,
    topics,
)

__all__ = ["RemoteSystem", "RemoteUnit"]

#: How long STOP waits for the robot's process to answer, s (the stop itself acts at once).
STOP_TIMEOUT_S = 2.0


class RemoteUnit(Unit):
    """A unit of another process as the control page lists it: it runs while this process is
    connected, and is failed when its heartbeat topic goes silent
    (:class:`~apprentice.station.control.ControlUnit`'s ``heartbeats``)."""


class RemoteSystem(Unit):
    """The rest of the system, in other processes, as the station sees it.

    Parameters
    ----------
    bus : Bus
        A bus on the system's Zenoh network.
    connect : sequence of str
        The system's endpoints (for the knowledge base's reads, which have a bus of their own).
    """

    def __init__(self, bus: Bus, connect: Sequence[str], name: str = "system") -> None:
        super().__init__(bus, name=name)
        from apprentice.robot.kinematics import Kinematics
        from apprentice.robot.model import build_model

        self.connect = list(connect)
        self.kinematics = Kinematics(build_model())
        self.robot = RemoteUnit(bus, name="robot")
        self.task: ActiveTask | None = None
        self._kb: Any = None

    async def on_start(self) -> None:
        self.subscribe(topics.ACTIVE_TASK, self._on_beat, inline=True)

    async def on_stop(self) -> None:
        if self._kb is not None:
            await self.to_thread(self._kb.close)
            self._kb = None

    def _on_beat(self, beat: ActiveTask) -> None:
        self.task = beat

    def params(self) -> TaskParameters:
        """The active task's parameters as the knowledge base stores them (empty before the
        first beat, or when no task is active)."""
        beat = self.task
        return beat.parameters if beat is not None and beat.parameters else TaskParameters()

    async def stop_robot(self, reason: str) -> str:
        """Stop the arm: the dialogue's urgent stop and the robot's own ``robot/stop``.

        Returns
        -------
        str
            The robot's answer.

        Raises
        ------
        TimeoutError, ServiceError
            If the robot's process does not answer (the dialogue's stop has gone out anyway).
        """
        self.bus.publish(GUI_TOPIC, GuiCommand(command="stop", urgent=True))
        request = StopRequest(reason=reason, source="station")
        reply: StopResponse = await self.bus.call(
            services.ROBOT_STOP, request, timeout=STOP_TIMEOUT_S
        )
        return reply.message

    async def tasks(self) -> tuple[Any, dict[str, list[str]], list[str]]:
        """``(knowledge base, figurine -> parts, learned task names)``, read over the bus.

        Raises
        ------
        StoreUnavailable
            If no process serves the knowledge base.
        """
        return await self.to_thread(self._read_tasks)

    def _read_tasks(self) -> tuple[Any, dict[str, list[str]], list[str]]:
        if self._kb is None:
            from apprentice.knowledge import KnowledgeBase
            from apprentice.knowledge.service import BusBackend

            self._kb = KnowledgeBase(BusBackend(self.connect))
        kb = self._kb
        figurines = {f["name"]: sorted(f["parts"]) for f in kb.figurines()}
        return kb, figurines, [t.name for t in kb.learned_tasks()]
