"""The dialogue manager on the bus.

One inbox merges the four input topics by priority (alarms, skill events and stop orders are
urgent and jump the queue; a stop also drops the operator's requests queued before it), long
skills run in worker threads, and prompts go out on ``topics.PROMPT``.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from apprentice.bus import Bus, Priority, Subscription, Unit
from apprentice.dialogue.frame import FRAME_TOPIC, GUI_TOPIC
from apprentice.dialogue.manager import DialogueManager
from apprentice.dialogue.nlg import NLG
from apprentice.messages import Prompt, topics
from apprentice.skills import SkillOutcome, Skills

__all__ = ["DialogueUnit"]


class DialogueUnit(Unit):
    """The dialogue manager on the bus.

    Inputs, in one inbox by priority: watchdog alarms (``topics.ALARM``) and skill events
    (``topics.SKILL_EVENTS``), urgent; GUI buttons (``GUI_TOPIC``), high; NLU frames
    (``FRAME_TOPIC``), normal -- a stop frame or the GUI's stop button is urgent. When an urgent
    message stops the robot, the operator's requests still queued are dropped. Skills run in
    worker threads; their outcome comes back as the skill server's event. Prompts are published on
    ``topics.PROMPT``.

    Parameters
    ----------
    bus : Bus
    skills : SkillServer or RemoteSkills
        Must publish its events on the same bus.
    nlg : NLG, optional
    """

    def __init__(self, bus: Bus, skills: Skills, nlg: NLG | None = None, name: str = "dialogue"):
        if skills.bus is not bus:
            raise ValueError("the skill server must publish its events on the dialogue's bus")
        super().__init__(bus, name=name)
        self.manager = DialogueManager(
            skills, nlg, runner=self._run_skill, on_say=self._publish_prompt
        )
        self.inbox: Subscription | None = None
        self.inflight = 0

    def _publish_prompt(self, text: str) -> None:
        self.bus.publish(topics.PROMPT, Prompt(text=text))

    def _run_skill(self, skill: str, function: Callable[..., SkillOutcome], *args: Any) -> None:
        self.inflight += 1
        task = self.spawn(self.to_thread(function, *args), name=skill)
        task.add_done_callback(self._skill_finished)

    def _skill_finished(self, _task: asyncio.Task[Any]) -> None:
        self.inflight -= 1

    @property
    def idle(self) -> bool:
        """Nothing queued and no skill running."""
        return self.inflight == 0 and (self.inbox is None or self.inbox.pending == 0)

    async def on_start(self) -> None:
        # skill events are queued as urgent too: what the robot did is never dropped with the
        # operator's stale requests when a stop pre-empts them
        self.inbox = self.subscribe(
            {
                topics.ALARM: Priority.URGENT,
                topics.SKILL_EVENTS: Priority.URGENT,
                GUI_TOPIC: Priority.HIGH,
                FRAME_TOPIC: Priority.NORMAL,
            },
            name="dialogue-inbox",
        )
        self.spawn(self._consume(self.inbox), name="inbox")
        self.manager.start()

    async def on_stop(self) -> None:
        # a skill under way runs in a worker thread, which the stop waits for: the arm is
        # stopped so that an execution ends at its next cycle instead of running to its end
        if self.inflight:
            self.log.info("stopping: %d skill(s) under way, stopping the robot", self.inflight)
            self.manager.skills.stop("the dialogue is stopping")

    async def _consume(self, inbox: Subscription) -> None:
        async for delivery in inbox:
            try:
                self.manager.handle(delivery.message)
            except Exception:
                self.log.exception(
                    "the dialogue manager failed on a %s message", type(delivery.message).__name__
                )
            if delivery.priority >= Priority.URGENT and self.manager.state == "stopped":
                dropped = inbox.discard(Priority.URGENT)
                if dropped:
                    self.log.info("stop: dropped %d message(s) queued before it", dropped)
