"""``apprentice station``: the whole system on the simulated iiwa, and its web station."""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

from apprentice.app.languages import add_language_arguments, operator_language

__all__ = ["add_arguments", "run"]


#: a long-running service: its log goes to stderr too (app/logs.py)
SERVICE = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice station``."""
    parser.description = (
        "Start the whole apprentice -- bus, knowledge base, dialogue, skill server, the MuJoCo "
        "iiwa with its LAP controller, watchdog, speech -- and serve the operator station: the "
        "operator page (conversation, STOP, teaching by dragging the glue head, the live cell, "
        "live graphs) and the control page (/control: units, parameters, logs, topics). The "
        "pages talk to the system through a rosbridge v2 endpoint that any rosbridge client "
        "can use. It prints the page's address with the access token (kept in "
        "$APPRENTICE_HOME/token); writes need it. With --lang es the operator types Spanish and "
        "the robot answers in Spanish, on the page and in espeak-ng's Spanish voice (spoken "
        "Spanish cannot be recognised offline: the push-to-talk says so). Ctrl-C stops it."
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to serve on (default 127.0.0.1: this machine only; 0.0.0.0 serves the "
        "network, which lets anyone who has the token drive the robot)",
    )
    parser.add_argument("--port", type=int, default=8080, help="web port (default 8080)")
    parser.add_argument(
        "--rosbridge-port", type=int, default=9090, help="rosbridge v2 port (default 9090)"
    )
    parser.add_argument(
        "--store", metavar="DIR", help="knowledge-base directory (default: <home>/kb)"
    )
    parser.add_argument(
        "--memory", action="store_true", help="use a throw-away in-memory knowledge base"
    )
    parser.add_argument(
        "--models", metavar="DIR", help="where learned models are written (default <home>/models)"
    )
    parser.add_argument(
        "--teacher",
        choices=("hand", "virtual"),
        default="hand",
        help="who guides the arm in teaching mode: 'hand', the operator dragging the glue head "
        "in the page (default), or 'virtual', a simulated operator tracing the figurine",
    )
    parser.add_argument("--no-speech", action="store_true", help="no microphone, no voice")
    parser.add_argument("--no-camera", action="store_true", help="no live picture of the cell")
    parser.add_argument(
        "--fps", type=float, default=15.0, help="camera frames per second at most (default 15)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the wording (default 0)")
    add_language_arguments(parser)  # --lang es: typed Spanish in, Spanish text and voice out


def _options(args: argparse.Namespace):
    from apprentice.app.station import StationOptions
    from apprentice.home import default_home
    from apprentice.knowledge import default_store_path

    for name in ("port", "rosbridge_port"):
        value = getattr(args, name)
        if not 0 <= value <= 65535:
            raise ValueError(f"--{name.replace('_', '-')} must be a port (0-65535), got {value}")
    if not 0 < args.fps <= 30:
        raise ValueError(f"--fps must be in (0, 30], got {args.fps}")
    if args.memory and args.store:
        raise ValueError("--memory and --store exclude each other")
    home = default_home()
    return StationOptions(
        host=args.host,
        port=args.port,
        rosbridge_port=args.rosbridge_port,
        home=home,
        store=None if args.memory else Path(args.store or default_store_path()),
        models_dir=Path(args.models) if args.models else home / "models",
        teacher=args.teacher,
        speech=not args.no_speech,
        camera=not args.no_camera,
        fps=args.fps,
        seed=args.seed,
        language=operator_language(args) if args.lang != "en" else None,
    )


async def _serve(options) -> None:
    from apprentice.app.station import Station

    async with Station(options) as station:
        print(f"operator station: {station.url}#token={station.token}", flush=True)
        print(f"control interface: {station.url}control", flush=True)
        print(f"rosbridge v2: {station.rosbridge_url}", flush=True)
        await station.run_until_signalled()
        print("stopping the station", flush=True)


def run(args: argparse.Namespace) -> int:
    """Run the station until interrupted; returns the exit status."""
    try:
        asyncio.run(_serve(_options(args)))
        return 0
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"apprentice station: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
