"""A whole dialogue system in one process: bus, knowledge base, skill server, NLU and manager.

:class:`Session` wires the units together and talks to them through the bus the way any other
front end would (utterances in, prompts out), so the chat window, the scripted sessions and the
tests all exercise the real path: ``operator/utterance`` -> NLU -> ``dialogue/frame`` ->
dialogue manager -> skill server -> controller, with skill events and prompts back on the bus.
"""

from __future__ import annotations

import asyncio
import functools
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from apprentice.bus import Bus, Unit
from apprentice.dialogue.nlg import NLG
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.nlu_unit import NLUUnit
from apprentice.dialogue.unit import DialogueUnit
from apprentice.dialogue.vocabulary import Vocabulary
from apprentice.messages import Prompt, Utterance, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.unit import RobotUnit
from apprentice.skills import (
    DemonstrationSource,
    RecordedDemonstrationController,
    RemoteSkills,
    RobotController,
    Skills,
    SkillServer,
    TracedDemonstrations,
    workpiece_outline,
)
from apprentice.watchdog import Watchdog, WatchdogConfig

if TYPE_CHECKING:
    from apprentice.knowledge import KnowledgeBase

__all__ = ["Session", "SessionConfig", "open_knowledge"]

log = logging.getLogger(__name__)


def open_knowledge(store: str | os.PathLike | None) -> KnowledgeBase:
    """The persistent knowledge base in directory ``store``, or an in-memory one for None."""
    from apprentice.knowledge import KnowledgeBase

    return KnowledgeBase.open(Path(store)) if store else KnowledgeBase.in_memory()


@dataclass
class SessionConfig:
    """How to build a :class:`Session`.

    Attributes
    ----------
    store : path-like or None
        Directory of the persistent knowledge base; None for an in-memory one.
    models_dir : path-like
        Where learned models are written.
    demonstrations : DemonstrationSource or None
        Source of demonstrations; by default traced along the workpieces' outlines (the
        shipped figurines' and those stored with workpieces added to the knowledge base).
    controller : RobotController or None
        The robot controller; by default :class:`RecordedDemonstrationController`. An arm
        (:class:`~apprentice.robot.controller.LAPController`) opens its glue valve along the
        outlines it was made with: the composition root opens the knowledge base, gives it here
        as ``knowledge`` and the arm its workpieces' outlines
        (:func:`apprentice.app.sim.sim_controller`).
    time_scale : float
        Playback clock of the default controller (wall seconds per path second).
    seed : int
        Seed of the NLG's choice of paraphrases.
    extra_units : list of Unit
        Further units started with the session (a state publisher ...).
    watchdog : WatchdogConfig
        The watchdog's thresholds. Wherever the session drives an arm (an
        :class:`~apprentice.robot.controller.LAPController`), it puts the arm on the bus
        (:class:`~apprentice.robot.unit.RobotUnit`) and starts a
        :class:`~apprentice.watchdog.Watchdog` with them, before anything else.
    nlu, nlg : NLU, NLG or None
        The operator's language: by default the English NLU and NLG; for another language a
        :class:`~apprentice.dialogue.nlu.translated.TranslatingNLU` and a
        :class:`~apprentice.dialogue.nlg_localised.LocalisedNLG`.
    knowledge : KnowledgeBase or None
        An open knowledge base to use instead of opening ``store`` (one reached over the bus,
        :class:`~apprentice.knowledge.service.BusBackend`); the session does not close it.
    skills : RemoteSkills or None
        The skill server of another process; then the session builds none (``controller`` and
        ``demonstrations`` are not used) and runs the dialogue only.
    """

    store: str | os.PathLike | None = None
    models_dir: str | os.PathLike = "models"
    demonstrations: DemonstrationSource | None = None
    controller: RobotController | None = None
    time_scale: float = 0.0
    seed: int = 0
    extra_units: list = field(default_factory=list)
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    nlu: NLU | None = None
    nlg: NLG | None = None
    knowledge: KnowledgeBase | None = None
    skills: RemoteSkills | None = None


class Session:
    """The running dialogue system (use ``async with Session(config) as s``).

    Parameters
    ----------
    config : SessionConfig
    nlu : NLU, optional
    bus : Bus, optional
        A started bus to put the units on (one whose transport reaches other processes); by
        default the session makes an in-process bus of its own.

    Attributes
    ----------
    transcript : list of (str, str)
        ``("operator" | "robot", text)`` in order.
    watchdog : Watchdog or None
        The watchdog of the arm, when the session drives one.
    arm_units : list of Unit
        The arm's :class:`~apprentice.robot.unit.RobotUnit` and the watchdog (empty without an
        arm).
    """

    def __init__(self, config: SessionConfig, nlu: NLU | None = None, bus: Bus | None = None):
        self.config = config
        self._nlu = nlu
        self.transcript: list[tuple[str, str]] = []
        self._own_bus = bus is None
        self.bus = Bus() if bus is None else bus  # a bus of its own is started on entering
        self.units: list[Unit] = []
        self.listeners: list[Callable[[str], None]] = []
        self.watchdog: Watchdog | None = None
        self.arm_units: list[Unit] = []

    async def __aenter__(self) -> Session:
        cfg = self.config
        # opening the store and reading it are done in a worker thread: the loop runs on
        if cfg.knowledge is not None:
            self.kb = cfg.knowledge
        else:
            self.kb = await asyncio.to_thread(open_knowledge, cfg.store)
        if self._own_bus:
            await self.bus.start()
        self.bus.subscribe(topics.PROMPT, self._on_prompt, inline=True, name="transcript")
        self.skills: Skills = cfg.skills or self._skill_server()
        nlu = self._nlu or cfg.nlu
        vocabulary = await asyncio.to_thread(self.vocabulary)
        self.nlu_unit = NLUUnit(self.bus, nlu, vocabulary=vocabulary)
        self.dialogue = DialogueUnit(self.bus, self.skills, cfg.nlg or NLG(seed=cfg.seed))
        self.units = [*self.arm_units, self.nlu_unit, self.dialogue, *cfg.extra_units]
        try:
            for unit in self.units:
                await unit.start()
            await self.settle()
        except BaseException:
            await self.__aexit__(None, None, None)
            raise
        return self

    def _skill_server(self) -> SkillServer:
        """The skill server of this process, on the configured controller."""
        cfg = self.config
        controller = cfg.controller or RecordedDemonstrationController(time_scale=cfg.time_scale)
        outlines = functools.partial(workpiece_outline, self.kb)
        if isinstance(controller, LAPController):
            self.watchdog = Watchdog(self.bus, cfg.watchdog)
            self.arm_units = [RobotUnit(self.bus, controller), self.watchdog]
        return SkillServer(
            controller,
            self.kb,
            cfg.demonstrations or TracedDemonstrations(outlines),
            Path(cfg.models_dir),
            bus=self.bus,
        )

    async def __aexit__(self, *exc) -> None:
        for unit in reversed(self.units):
            await unit.stop()
        if self._own_bus:
            await self.bus.stop()
        if self.config.knowledge is None:
            self.kb.close()

    def vocabulary(self) -> Vocabulary:
        """The domain vocabulary with the knowledge base's workpieces as they are now."""
        from apprentice.knowledge.publisher import workpieces

        return Vocabulary.from_workpieces(workpieces(self.kb).workpieces)

    def reload_vocabulary(self) -> None:
        """Publish the knowledge base's workpieces, so that the NLU (and any recogniser
        listening on ``knowledge/workpieces``) understands those added since the start."""
        from apprentice.knowledge.publisher import workpieces

        self.bus.publish(topics.WORKPIECES, workpieces(self.kb))

    def _on_prompt(self, prompt: Prompt) -> None:
        self.transcript.append(("robot", prompt.text))
        for listener in self.listeners:
            listener(prompt.text)

    @property
    def state(self) -> str:
        """The dialogue manager's state."""
        return self.dialogue.manager.state

    def busy(self, wait_for_robot: bool = True) -> bool:
        """Whether messages are still in flight (or, if ``wait_for_robot``, a skill runs)."""
        if self.nlu_unit.pending or (self.dialogue.inbox and self.dialogue.inbox.pending):
            return True
        return wait_for_robot and self.dialogue.inflight > 0

    async def settle(self, wait_for_robot: bool = True, timeout: float = 120.0) -> None:
        """Wait until the system has reacted to everything sent (see :meth:`busy`).

        Raises
        ------
        TimeoutError
            If it is still busy after ``timeout`` seconds.
        """
        async with asyncio.timeout(timeout):
            await asyncio.sleep(0)
            while self.busy(wait_for_robot):
                await asyncio.sleep(0.002)
            await asyncio.sleep(0)

    async def say(self, text: str, wait_for_robot: bool = True) -> list[str]:
        """Send one operator line; return what the robot said in reply."""
        start = len(self.transcript)
        self.transcript.append(("operator", text))
        self.bus.publish(topics.UTTERANCE, Utterance(text=text, source="script"))
        await self.settle(wait_for_robot)
        return [t for who, t in self.transcript[start:] if who == "robot"]

    async def run_script(self, lines: list[str]) -> list[tuple[str, str]]:
        """Say each line in turn.

        After a line the script waits until the robot has finished what it started (an
        execution, a learning), except when the *next* line is a stop order: a scripted operator
        interrupts a running execution the way a real one would.
        """
        for k, line in enumerate(lines):
            await self.say_scripted(line, lines[k + 1] if k + 1 < len(lines) else "")
        await self.settle()
        return self.transcript

    async def say_scripted(self, line: str, following: str = "") -> list[str]:
        """Say one line of a script whose next line is ``following``; what the robot said.

        Waits until the robot has finished what the line started, unless ``following`` is a
        stop order: then only until the robot moves, so that the stop interrupts it.
        """
        interrupt = bool(following) and self.nlu_unit.nlu.parse(following).intent == "stop"
        replies = await self.say(line, wait_for_robot=not interrupt)
        if interrupt:
            await self.until_moving()
        return replies

    async def until_moving(self, fraction: float = 0.25, timeout: float = 30.0) -> None:
        """Wait until a skill runs in a worker thread and, if the controller reports its
        progress, until ``fraction`` of it is done (so that the stop finds it half-way)."""
        async with asyncio.timeout(timeout):
            while self.dialogue.inflight == 0 and self.busy(False):
                await asyncio.sleep(0.002)
            while self.dialogue.inflight:
                status = self.skills.status()["controller"]
                if status.get("state") == "executing" and status.get("progress", 1.0) >= fraction:
                    return
                await asyncio.sleep(0.002)
