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
               ``robot/stop``, Produce as the action ``robot/execute``
``watchdog``   the per-cycle health checks; beside ``robot`` they run in the robot's control
               thread (see :mod:`apprentice.bus` on what "inline" guarantees)
``knowledge``  the knowledge base: this process owns the store (opens and locks it) and
               answers the others' queries (``knowledge/query``, read by
               ``apprentice kb --connect``; :mod:`apprentice.knowledge.service`); its state
               publisher sends every task's parameters once a second
``skills``     the skill server; without ``robot`` here it drives the remote one
               (:class:`~apprentice.robot.remote.RemoteRobotController`); its executions are
               also the action ``skills/execute`` (:mod:`apprentice.skills.actions`)
``dialogue``   NLU and dialogue manager, the ``session/say`` service of remote chats, and the
               :class:`~apprentice.watchdog.RobotLink` that tells the operator when the robot's
               process is lost and back

``knowledge``, ``skills`` and ``dialogue`` go together: the skill server holds the knowledge
base, and the dialogue the skill server.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
from pathlib import Path

from apprentice.bus import Bus, Unit
from apprentice.messages import Message, register_service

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
_SESSION = frozenset({"knowledge", "skills", "dialogue"})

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
        Naming the unknown unit, or the incomplete knowledge/skills/dialogue group.
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ValueError("--units: no unit given")
    unknown = [n for n in names if n not in UNITS]
    if unknown:
        raise ValueError(f"--units: unknown unit {unknown[0]!r}; units: {', '.join(UNITS)}")
    chosen = set(names)
    if chosen & _SESSION and not _SESSION <= chosen:
        missing = sorted(_SESSION - chosen)
        raise ValueError(
            f"--units: knowledge, skills and dialogue run in one process (the skill server holds "
            f"the knowledge base); add {', '.join(missing)}"
        )
    return [n for n in UNITS if n in chosen]


async def serve(args: argparse.Namespace, stop: asyncio.Event) -> None:
    """Run the units of ``args`` until ``stop`` is set."""
    from apprentice.zenoh_transport import ZenohTransport

    units: list[str] = args.units
    name = args.name or "+".join(units)
    bus = Bus(ZenohTransport(listen=args.listen, connect=args.connect, name=name))
    await bus.start()
    started: list[Unit] = []
    try:
        async with contextlib.AsyncExitStack() as stack:
            for unit in _robot_units(bus, args):
                await unit.start()
                started.append(unit)
            if "dialogue" in units:
                await stack.enter_async_context(_session(bus, args))
            print(f"apprentice serve: {name} ready ({', '.join(units)})", flush=True)
            await stop.wait()
            log.info("stopping %s", name)
    finally:
        for unit in reversed(started):
            await unit.stop()
        await bus.stop()


def _robot_units(bus: Bus, args: argparse.Namespace) -> list[Unit]:
    units: list[Unit] = []
    if "robot" in args.units:
        from apprentice.robot.controller import LAPController
        from apprentice.robot.simulation import SimulatedIiwa
        from apprentice.robot.unit import RobotUnit

        if args.time_scale < 0:
            raise ValueError(f"--time-scale must be >= 0, got {args.time_scale}")
        units.append(RobotUnit(bus, LAPController(SimulatedIiwa(time_scale=args.time_scale))))
    if "watchdog" in args.units:
        from apprentice.watchdog import Watchdog, WatchdogConfig

        units.append(Watchdog(bus, WatchdogConfig(heartbeat_timeout_s=args.heartbeat_timeout)))
    return units


@contextlib.asynccontextmanager
async def _session(bus: Bus, args: argparse.Namespace):
    """The knowledge base, skill server and dialogue on ``bus``, with ``session/say``."""
    from apprentice.app.session import Session, SessionConfig
    from apprentice.knowledge import default_home, default_store_path
    from apprentice.knowledge.publisher import StatePublisher
    from apprentice.knowledge.service import KnowledgeService
    from apprentice.skills.actions import SkillActions
    from apprentice.watchdog import RobotLink

    extra: list[Unit] = [RobotLink(bus, timeout_s=args.link_timeout)]
    controller = None
    if "robot" not in args.units:
        from apprentice.robot.remote import RemoteRobotController

        controller = RemoteRobotController(bus, lost_after_s=max(1.0, 3 * args.link_timeout))
        extra.insert(0, controller.client)
    config = SessionConfig(
        store=None if args.memory else Path(args.store or default_store_path()),
        models_dir=Path(args.models) if args.models else default_home() / "models",
        controller=controller,
        seed=args.seed,
        extra_units=extra,
    )
    session = Session(config, bus=bus)
    async with session:

        async def say(request: SayRequest) -> SayReply:
            if request.wait_for_robot:
                replies = await session.say_scripted(request.text, request.next_line)
            else:
                replies = await session.say(request.text, wait_for_robot=False)
            return SayReply(replies=tuple(replies), state=session.state)

        bus.advertise(SAY_SERVICE, say)
        async with (
            KnowledgeService(bus, session.kb),
            StatePublisher(bus, session.kb),
            SkillActions(bus, session.skills),
        ):
            try:
                yield session
            finally:
                bus.unadvertise(SAY_SERVICE)
