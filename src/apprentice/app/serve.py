"""Some of the system's units in this process, on a Zenoh network (``apprentice serve``).

A robot cell runs its parts on several computers. Each ``apprentice serve`` process runs the
units named by ``--units`` on a bus whose transport is
:class:`~apprentice.zenoh_transport.ZenohTransport`; the processes find each other through
``--listen`` and ``--connect`` endpoints::

    apprentice serve --units robot,watchdog --listen tcp/127.0.0.1:7447
    apprentice serve --units knowledge,skills,dialogue --connect tcp/127.0.0.1:7447
    apprentice chat --connect tcp/127.0.0.1:7447 --script session.txt

The units:

``robot``      the simulated iiwa and its LAP controller
               (:class:`~apprentice.robot.unit.RobotUnit`): robot state at 50 Hz,
               ``robot/stop``, Produce as the action ``robot/execute``, kinaesthetic teaching
               (the hand guiding the compliant arm) as the action ``robot/teach``, and Learn
               and Adapt (``robot/learn``, ``robot/adapt``): models are learned beside the arm
               and kept there too
``watchdog``   the per-cycle health checks; beside ``robot`` they run in the robot's control
               thread (see :mod:`apprentice.bus` on what "inline" guarantees)
``knowledge``  the knowledge base: this process owns the store (opens and locks it) and
               answers the others' queries and signed updates (``knowledge/query``,
               ``knowledge/update``; :mod:`apprentice.knowledge.service`); its state
               publisher sends every task's parameters once a second
``skills``     the skill server; it drives the robot through the action ``robot/execute``
               (:class:`~apprentice.robot.remote.RemoteRobotController`), reads and writes the
               knowledge base over the bus when ``knowledge`` is elsewhere, serves its methods
               to a dialogue elsewhere (``skills/call``, :mod:`apprentice.skills.remote`), and
               its executions are also the action ``skills/execute``
               (:mod:`apprentice.skills.actions`)
``dialogue``   NLU and dialogue manager, the ``session/say`` service of remote chats, and the
               :class:`~apprentice.watchdog.RobotLink` that tells the operator when the robot's
               process is lost and back; with ``skills`` elsewhere it drives them through
               :class:`~apprentice.skills.remote.RemoteSkills`

Any grouping works, each unit alone included: what crosses processes goes over the bus
(knowledge queries and updates, skill calls, actions, topics). Start the process of
``knowledge`` first (the others wait up to a minute for it), and the skills' before the
dialogue's. Writes to the knowledge base from another process are signed with the user's
token (``$APPRENTICE_HOME/token``): the processes of one cell run as one user, or share it.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator
from pathlib import Path
from typing import TYPE_CHECKING

from apprentice.bus import Bus, Unit
from apprentice.messages import Message, register_service
from apprentice.skills import Skills, SkillServer

if TYPE_CHECKING:
    from apprentice.app.session import Session
    from apprentice.knowledge import KnowledgeBase
    from apprentice.robot.remote import RemoteDemonstrations, RemoteRobotController

__all__ = [
    "SAY_SERVICE",
    "UNITS",
    "SayReply",
    "SayRequest",
    "parse_units",
    "serve",
]

log = logging.getLogger(__name__)

#: every unit ``--units`` knows, in the order they start
UNITS = ("robot", "watchdog", "knowledge", "skills", "dialogue")

SAY_SERVICE = "session/say"
"""One operator line to the dialogue of a serving process; the reply is what the robot said."""


class SayRequest(Message):
    """Request on :data:`SAY_SERVICE`.

    Attributes
    ----------
    text : str
        The operator's line.
    next_line : str
        The line that follows in a script: when it is a stop order, the reply comes as soon as
        the robot moves, so that the stop interrupts it (as :meth:`Session.run_script` does).
    wait_for_robot : bool
        Whether to wait until the robot has finished what the line started.
    """

    text: str
    next_line: str = ""
    wait_for_robot: bool = True


class SayReply(Message):
    """Reply on :data:`SAY_SERVICE`: the robot's sentences, and the dialogue's state after."""

    replies: tuple[str, ...] = ()
    state: str = ""


register_service(SAY_SERVICE, SayRequest, SayReply)


def parse_units(text: str) -> list[str]:
    """The units named in ``text`` (comma-separated), in start order.

    Raises
    ------
    ValueError
        Naming the unknown unit.
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ValueError("--units: no unit given")
    unknown = [n for n in names if n not in UNITS]
    if unknown:
        raise ValueError(f"--units: unknown unit {unknown[0]!r}; units: {', '.join(UNITS)}")
    return [n for n in UNITS if n in names]


async def serve(args: argparse.Namespace, stop: asyncio.Event) -> None:
    """Run the units of ``args`` until ``stop`` is set."""
    from apprentice.zenoh_transport import ZenohTransport

    units: list[str] = args.units
    name = args.name or "+".join(units)
    bus = Bus(ZenohTransport(listen=args.listen, connect=args.connect, name=name))
    await bus.start()
    try:
        async with contextlib.AsyncExitStack() as stack:
            for unit in _robot_units(bus, args):
                await stack.enter_async_context(unit)
            kb = (
                _knowledge(stack, args)
                if {"knowledge", "skills", "dialogue"} & set(units)
                else None
            )
            if kb is not None and "knowledge" in units:
                await _serve_knowledge(stack, bus, kb)
            server: Skills | None = None
            if kb is not None and "skills" in units and "dialogue" not in units:
                server = await _skill_server(stack, bus, args, kb)
            if kb is not None and "dialogue" in units:
                session = await stack.enter_async_context(_session(bus, args, kb))
                server = session.skills if "skills" in units else None
            if isinstance(server, SkillServer):
                await _serve_skills(stack, bus, server)
            print(f"apprentice serve: {name} ready ({', '.join(units)})", flush=True)
            await stop.wait()
            log.info("stopping %s", name)
    finally:
        await bus.stop()


def _robot_units(bus: Bus, args: argparse.Namespace) -> list[Unit]:
    units: list[Unit] = []
    if "robot" in args.units:
        from apprentice.robot.controller import LAPController
        from apprentice.robot.simulation import SimulatedIiwa
        from apprentice.robot.unit import RobotUnit

        if args.time_scale < 0:
            raise ValueError(f"--time-scale must be >= 0, got {args.time_scale}")
        from apprentice.robot.kinaesthetic import KinaestheticDemonstrations

        controller = LAPController(SimulatedIiwa(time_scale=args.time_scale))
        hand = KinaestheticDemonstrations(controller, seed=args.seed)
        units.append(
            RobotUnit(bus, controller, record=hand.record, models_dir=_models(args) / "robot")
        )
    if "watchdog" in args.units:
        from apprentice.watchdog import Watchdog, WatchdogConfig

        units.append(Watchdog(bus, WatchdogConfig(heartbeat_timeout_s=args.heartbeat_timeout)))
    return units


def _endpoints(args: argparse.Namespace) -> list[str]:
    """Where this process's own clients (knowledge base, skills) reach the others."""
    return list(args.connect or args.listen)


def _knowledge(stack: contextlib.AsyncExitStack, args: argparse.Namespace) -> KnowledgeBase:
    """The knowledge base: opened here with ``knowledge``, else reached over the bus."""
    from apprentice.auth import load_or_create_token
    from apprentice.knowledge import KnowledgeBase, default_store_path

    if "knowledge" in args.units:
        kb = (
            KnowledgeBase.in_memory()
            if args.memory
            else KnowledgeBase.open(Path(args.store or default_store_path()))
        )
    else:
        from apprentice.knowledge.service import BusBackend

        backend = BusBackend(_endpoints(args), timeout=args.wait, token=load_or_create_token())
        kb = KnowledgeBase(backend)
    stack.callback(kb.close)
    return kb


async def _serve_knowledge(stack: contextlib.AsyncExitStack, bus: Bus, kb: KnowledgeBase) -> None:
    from apprentice.auth import load_or_create_token
    from apprentice.knowledge.publisher import StatePublisher
    from apprentice.knowledge.service import KnowledgeService

    await stack.enter_async_context(KnowledgeService(bus, kb, token=load_or_create_token()))
    await stack.enter_async_context(StatePublisher(bus, kb))


def _remote_robot(bus: Bus, args: argparse.Namespace) -> RemoteRobotController:
    from apprentice.robot.remote import RemoteRobotController

    return RemoteRobotController(bus, lost_after_s=max(1.0, 3 * args.link_timeout))


async def _skill_server(
    stack: contextlib.AsyncExitStack, bus: Bus, args: argparse.Namespace, kb: KnowledgeBase
) -> SkillServer:
    """A skill server without the dialogue: the robot through the bus, the outlines from the
    knowledge base."""
    import functools

    from apprentice.skills import TracedDemonstrations, workpiece_outline

    robot = _remote_robot(bus, args)
    await stack.enter_async_context(robot.client)
    demonstrations = _taught_on_arm(bus, args)
    if demonstrations is not None:
        await stack.enter_async_context(demonstrations.client)
    source = demonstrations or TracedDemonstrations(functools.partial(workpiece_outline, kb))
    return SkillServer(robot, kb, source, _models(args), bus=bus)


def _taught_on_arm(bus: Bus, args: argparse.Namespace) -> RemoteDemonstrations | None:
    """With ``--demonstrations arm``, the source that has the robot's process record them."""
    if args.demonstrations != "arm":
        return None
    from apprentice.robot.remote import RemoteDemonstrations

    return RemoteDemonstrations(bus, lost_after_s=max(1.0, 3 * args.link_timeout))


async def _serve_skills(stack: contextlib.AsyncExitStack, bus: Bus, server: SkillServer) -> None:
    from apprentice.skills import SkillService
    from apprentice.skills.actions import SkillActions

    await stack.enter_async_context(SkillService(bus, server))
    await stack.enter_async_context(SkillActions(bus, server))


def _models(args: argparse.Namespace) -> Path:
    from apprentice.knowledge import default_home

    return Path(args.models) if args.models else default_home() / "models"


@contextlib.asynccontextmanager
async def _session(bus: Bus, args: argparse.Namespace, kb: KnowledgeBase) -> AsyncIterator[Session]:
    """The dialogue (and the skill server, with ``skills``) on ``bus``, with ``session/say``."""
    from apprentice.app.session import Session, SessionConfig
    from apprentice.watchdog import RobotLink

    extra: list[Unit] = [RobotLink(bus, timeout_s=args.link_timeout)]
    controller = remote = demonstrations = None
    if "skills" in args.units:
        controller = _remote_robot(bus, args)
        extra.insert(0, controller.client)
        demonstrations = _taught_on_arm(bus, args)
        if demonstrations is not None:
            extra.insert(0, demonstrations.client)
    else:
        from apprentice.skills import RemoteSkills

        remote = await asyncio.to_thread(RemoteSkills, bus, _endpoints(args), timeout=args.wait)
    config = SessionConfig(
        models_dir=_models(args),
        controller=controller,
        demonstrations=demonstrations,
        seed=args.seed,
        extra_units=extra,
        knowledge=kb,
        skills=remote,
    )
    session = Session(config, bus=bus)
    try:
        async with session:

            async def say(request: SayRequest) -> SayReply:
                if request.wait_for_robot:
                    replies = await session.say_scripted(request.text, request.next_line)
                else:
                    replies = await session.say(request.text, wait_for_robot=False)
                return SayReply(replies=tuple(replies), state=session.state)

            bus.advertise(SAY_SERVICE, say)
            try:
                yield session
            finally:
                bus.unadvertise(SAY_SERVICE)
    finally:
        if remote is not None:
            remote.close()
