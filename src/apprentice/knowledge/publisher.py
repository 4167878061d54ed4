"""The state publisher: every task's parameters from the knowledge base, once a second."""

from __future__ import annotations

import asyncio
import time

from apprentice.bus import Bus, Unit
from apprentice.knowledge.store import KnowledgeBase
from apprentice.messages import TaskParameterSnapshot, topics

__all__ = ["StatePublisher"]


class StatePublisher(Unit):
    """Publishes a :class:`~apprentice.messages.TaskParameterSnapshot` every ``period_s`` seconds.

    The snapshot holds the parameters of every task in the knowledge base, on
    :data:`topics.TASK_PARAMETERS`. The ticks are drift-free (:meth:`Unit.every`); the store is
    read in a worker thread so that a slow store (a remote endpoint) does not hold up the loop. A
    failed read is logged and that beat is skipped.

    Parameters
    ----------
    bus : Bus
    kb : KnowledgeBase
    period_s : float
        Time between two snapshots, s.

    Attributes
    ----------
    published : int
        Snapshots published since the start.
    """

    def __init__(
        self, bus: Bus, kb: KnowledgeBase, *, period_s: float = 1.0, name: str = "state_publisher"
    ) -> None:
        super().__init__(bus, name=name)
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        self.kb = kb
        self.period_s = period_s
        self.published = 0

    async def on_start(self) -> None:
        self.published = 0
        self.every(self.period_s, self.publish_once, name="snapshot")

    async def publish_once(self) -> TaskParameterSnapshot:
        """Read every task's parameters and publish them now; returns the snapshot."""
        stamp = time.time()
        tasks = await asyncio.to_thread(self.kb.all_task_parameters)
        snapshot = TaskParameterSnapshot(stamp=stamp, seq=self.published, tasks=tuple(tasks))
        self.bus.publish(topics.TASK_PARAMETERS, snapshot)
        self.published += 1
        return snapshot
