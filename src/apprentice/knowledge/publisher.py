"""The state publisher: what the other units need to know of the knowledge base, once a second.

With thousands of learned tasks, sending every task's parameters every second costs a store read
that grows with the repertoire (about 20 ms per 1,000 tasks) and floods every subscriber with
what it already has. The publisher sends instead, on each beat:

* :class:`~apprentice.messages.ActiveTask` on ``knowledge/active_task``, **every beat**: the task
  the cell is working on (the last one a skill taught, adapted, loaded or executed, as seen on
  ``skills/events``, or :attr:`StatePublisher.active_task` set by hand) with its parameters;
* :class:`~apprentice.messages.TaskChanges` on ``knowledge/task_changes``, **only when tasks were
  written** since the last beat: the tasks added or changed and the names deleted;
* :class:`~apprentice.messages.Workpieces` on ``knowledge/workpieces`` at the start and **when a
  workpiece changed** (the NLU reloads its vocabulary from it);

and it serves ``knowledge/tasks`` (:class:`~apprentice.messages.TaskQuery` ->
:class:`~apprentice.messages.TaskPage`): any one task by name, or a page of them, for a subscriber
that starts late or saw a gap in ``TaskChanges.seq``.

What changed is read from the knowledge base's journal of its own writes
(:class:`~apprentice.knowledge.changes.ChangeLog`): only the tasks written are read again. A raw
SPARQL update may have changed anything, so after one the publisher reads every task once and
sends the difference from what it sent before.
"""

from __future__ import annotations

import time

from apprentice.bus import Bus, Unit
from apprentice.knowledge.changes import Changes
from apprentice.knowledge.store import KnowledgeBase
from apprentice.messages import (
    ActiveTask,
    PartInfo,
    SkillEvent,
    TaskChanges,
    TaskPage,
    TaskParameters,
    TaskQuery,
    WorkpieceInfo,
    Workpieces,
    services,
    topics,
)

__all__ = ["StatePublisher", "workpieces"]

#: skills whose events make their task the active one
_ACTIVATING_SKILLS = frozenset({"teach", "adapt", "load", "execute"})


def workpieces(kb: KnowledgeBase) -> Workpieces:
    """Every workpiece of ``kb`` as a :class:`~apprentice.messages.Workpieces` message."""
    return Workpieces(
        stamp=time.time(),
        workpieces=tuple(
            WorkpieceInfo(
                name=f["name"],
                label=f["label"],
                material=f["material"],
                aliases=tuple(f["aliases"]),
                parts=tuple(PartInfo(name=p, path_length_mm=n) for p, n in f["lengths"].items()),
            )
            for f in kb.figurines()
        ),
    )


class StatePublisher(Unit):
    """Publishes the active task every ``period_s`` seconds and the changes when there are some.

    The ticks are drift-free (:meth:`Unit.every`); the store is read in a worker thread so that a
    slow store (a remote endpoint) does not hold up the loop. A failed read is logged and that
    beat is skipped; what it missed is sent on the next one.

    Parameters
    ----------
    bus : Bus
    kb : KnowledgeBase
    period_s : float
        Time between two beats, s.

    Attributes
    ----------
    active_task : str or None
        The task reported on every beat.
    published : int
        Beats published since the start.
    """

    def __init__(
        self, bus: Bus, kb: KnowledgeBase, *, period_s: float = 1.0, name: str = "state_publisher"
    ) -> None:
        super().__init__(bus, name=name)
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        self.kb = kb
        self.period_s = period_s
        self.active_task: str | None = None
        self.published = 0
        self._changes_sent = 0
        self._revision = 0
        self._known: dict[str, TaskParameters] = {}
        self._workpieces: tuple[WorkpieceInfo, ...] = ()

    async def on_start(self) -> None:
        self.published = self._changes_sent = 0
        self._revision = self.kb.changes.revision
        self._known = await self.to_thread(self._read_all)
        message = await self.to_thread(workpieces, self.kb)
        self._workpieces = message.workpieces
        self.bus.publish(topics.WORKPIECES, message)
        self.subscribe(topics.SKILL_EVENTS, self._on_skill_event, inline=True)
        self.advertise(services.TASKS, self._serve)
        self.every(self.period_s, self.publish_once, name="beat")

    def _on_skill_event(self, event: SkillEvent) -> None:
        if event.skill in _ACTIVATING_SKILLS and event.task and event.event != "failed":
            self.active_task = event.task

    async def publish_once(self) -> ActiveTask:
        """Send what changed since the last beat, then the active task; returns the latter."""
        stamp = time.time()
        changes = self.kb.changes.since(self._revision)
        if not changes.empty:
            await self.to_thread(self._catch_up, changes, stamp)
        task = self.active_task
        parameters = await self.to_thread(self.kb.get_task_parameters, task) if task else None
        beat = ActiveTask(
            stamp=stamp,
            seq=self.published,
            task=task,
            parameters=parameters,
            revision=changes.revision,
        )
        self.bus.publish(topics.ACTIVE_TASK, beat)
        self.published += 1
        return beat

    def _read_all(self) -> dict[str, TaskParameters]:
        return {p.task: p for p in self.kb.all_task_parameters() if p.task is not None}

    def _catch_up(self, changes: Changes, stamp: float) -> None:
        """Read what ``changes`` names (every task if it may be any) and publish the difference.

        Runs in a worker thread; :meth:`Bus.publish` hands the messages to the loop.
        """
        if changes.tasks is None:
            now = self._read_all()
            names = set(now) | set(self._known)
        else:
            names = set(changes.tasks)
            now = {n: p for n in names if (p := self.kb.get_task_parameters(n)) is not None}
        changed = tuple(now[n] for n in sorted(names) if n in now and self._known.get(n) != now[n])
        deleted = tuple(sorted(n for n in names if n not in now and n in self._known))
        if changes.workpieces:
            message = workpieces(self.kb)
            if message.workpieces != self._workpieces:
                self._workpieces = message.workpieces
                self.bus.publish(topics.WORKPIECES, message)
        for name in deleted:
            del self._known[name]
        self._known.update({p.task: p for p in changed if p.task is not None})
        self._revision = changes.revision
        if changed or deleted:
            self.bus.publish(
                topics.TASK_CHANGES,
                TaskChanges(
                    stamp=stamp,
                    seq=self._changes_sent,
                    changed=changed,
                    deleted=deleted,
                    revision=changes.revision,
                    total=len(self._known),
                ),
            )
            self._changes_sent += 1

    async def _serve(self, query: TaskQuery) -> TaskPage:
        return await self.to_thread(self._answer, query)

    def _answer(self, query: TaskQuery) -> TaskPage:
        if query.name is not None:
            found = self.kb.get_task_parameters(query.name)
            return TaskPage(tasks=(found,) if found else (), total=1 if found else 0)
        tasks = self.kb.all_task_parameters(
            figurine=query.figurine, limit=query.limit, offset=query.offset
        )
        return TaskPage(tasks=tuple(tasks), total=self.kb.count_tasks(figurine=query.figurine))
