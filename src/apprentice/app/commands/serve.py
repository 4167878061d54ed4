"""``apprentice serve --units LIST``: some units in this process (:mod:`apprentice.app.serve`)."""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys

from apprentice.app.serve import UNITS, parse_units, serve

__all__ = ["add_arguments", "add_network_arguments", "run"]


#: a long-running service: its log goes to stderr too (app/logs.py)
SERVICE = True


def _units_argument(text: str) -> list[str]:
    try:
        return parse_units(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--units: ")) from None


def add_network_arguments(parser: argparse.ArgumentParser, *, listen: bool = True) -> None:
    """``--listen`` / ``--connect``: the Zenoh endpoints of this process."""
    if listen:
        parser.add_argument(
            "--listen",
            action="append",
            default=[],
            metavar="ENDPOINT",
            help="accept connections of the other processes here, e.g. tcp/127.0.0.1:7447 "
            "(repeatable)",
        )
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="connect to a process that listens there, e.g. tcp/127.0.0.1:7447 (repeatable; "
        "retried until it answers, and again after it restarts)",
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice serve``."""
    parser.description = (
        "Run some of the apprentice's units in this process; the processes talk over Zenoh. "
        "For instance 'serve --units robot,watchdog --listen tcp/127.0.0.1:7447' next to the "
        "arm and 'serve --units knowledge,skills,dialogue --connect tcp/127.0.0.1:7447' on a "
        "server (or each of those three in a process of its own), then 'apprentice chat "
        "--connect tcp/127.0.0.1:7447'. Runs until interrupted "
        "(Ctrl-C or SIGTERM)."
    )
    parser.add_argument(
        "--units",
        required=True,
        type=_units_argument,
        metavar="LIST",
        help=f"comma-separated units to run here, of: {', '.join(UNITS)}, in any grouping "
        "(start the knowledge unit's process first, then the skills', then the dialogue's)",
    )
    add_network_arguments(parser)
    parser.add_argument("--name", help="this process's name on the network (default: its units)")
    parser.add_argument(
        "--wait",
        type=float,
        default=60.0,
        metavar="S",
        help="how long to wait for the knowledge unit, and for the skills, of other processes "
        "(default 60 s)",
    )
    robot = parser.add_argument_group("robot and watchdog")
    robot.add_argument(
        "--time-scale",
        type=float,
        default=1.0,
        metavar="S",
        help="wall seconds per simulated second of the arm (default 1: real time; 0: as fast "
        "as the computer allows)",
    )
    robot.add_argument(
        "--heartbeat-timeout",
        type=float,
        default=0.5,
        metavar="S",
        help="the watchdog's heartbeat timeout beside the robot (default 0.5 s)",
    )
    robot.add_argument(
        "--link-timeout",
        type=float,
        default=0.3,
        metavar="S",
        help="how long the dialogue's process waits for a robot state before it takes the "
        "robot's process as lost and tells the operator (default 0.3 s)",
    )
    session = parser.add_argument_group("knowledge, skills and dialogue")
    where = session.add_mutually_exclusive_group()
    where.add_argument(
        "--store", metavar="DIR", help="knowledge-base directory (this process owns it)"
    )
    where.add_argument(
        "--memory", action="store_true", help="a throw-away in-memory knowledge base"
    )
    session.add_argument(
        "--models",
        metavar="DIR",
        help="where learned models are written (the robot's process keeps its own in DIR/robot)",
    )
    session.add_argument(
        "--demonstrations",
        choices=("traced", "arm"),
        default="traced",
        help="where the skill server's demonstrations come from: 'traced' (default) along the "
        "workpieces' outlines; 'arm': taught by hand on the robot process's simulated arm "
        "(the action robot/teach records what the arm measured)",
    )
    session.add_argument("--seed", type=int, default=0, help="seed of the wording (default 0)")


def run(args: argparse.Namespace) -> int:
    """Serve until interrupted; 0 on a clean stop, 2 on a bad argument or a failed start."""
    try:
        return asyncio.run(_main(args))
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"apprentice serve: {exc}", file=sys.stderr)
        return 2


async def _main(args: argparse.Namespace) -> int:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    await serve(args, stop)
    return 0
