"""``apprentice chat``: talk to the robot apprentice, typed or from a script.

The session's input source and output sink are pluggable (:class:`InputSource`,
:class:`OutputSink`): typed lines and printed replies by default, a script file with
``--script``, and spoken input and output with ``--speech`` (from recordings or the microphone),
which :func:`apprentice.speech.chat_io.speech_io` provides.
"""

from __future__ import annotations

import argparse
import asyncio
import importlib
import sys
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Protocol, TextIO, runtime_checkable

from apprentice.speech.device import add_device_argument

__all__ = [
    "ConsoleInput",
    "InputSource",
    "OutputSink",
    "PrintSink",
    "add_arguments",
    "read_script",
    "run",
]


@runtime_checkable
class InputSource(Protocol):
    """Where the operator's lines come from.

    ``wait_for_robot``: whether each line waits for the robot's answer before the next is read
    (lines from files do; a live operator may talk over the robot).
    """

    wait_for_robot: bool

    def lines(self) -> AsyncIterator[str]:
        """The operator's utterances, as they come (ends when the operator is done)."""


@runtime_checkable
class OutputSink(Protocol):
    """Where the robot's sentences go."""

    def say(self, text: str) -> None:
        """Deliver one sentence (must not block for long: it runs on the bus loop)."""

    def close(self) -> None:
        """Finish delivering what was said (called once, when the session ends)."""


class ConsoleInput:
    """Lines typed on a terminal (or piped into stdin)."""

    wait_for_robot = False  # a person at the keyboard may talk over the robot

    def __init__(self, stream: TextIO | None = None, prompt: str = "> "):
        self.stream = stream or sys.stdin
        self.prompt = prompt

    async def lines(self) -> AsyncIterator[str]:
        interactive = self.stream.isatty()
        while True:
            if interactive:
                print(self.prompt, end="", flush=True)
            line = await asyncio.to_thread(self.stream.readline)
            if not line:
                return
            if line.strip():
                yield line.strip()


class PrintSink:
    """Prints the robot's sentences as ``robot: ...``."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream or sys.stdout

    def say(self, text: str) -> None:
        print(f"robot: {text}", file=self.stream, flush=True)

    def close(self) -> None:
        """Nothing is pending: each sentence was printed when said."""


def read_script(path: str | Path) -> list[str]:
    """The operator lines of a script: one per line; blank lines and ``#`` comments skipped.

    Raises
    ------
    FileNotFoundError, ValueError
        If the file is missing or holds no line.
    """
    lines = [line.strip() for line in Path(path).read_text(encoding="utf-8").splitlines()]
    lines = [line for line in lines if line and not line.startswith("#")]
    if not lines:
        raise ValueError(f"{path}: the script has no operator line")
    return lines


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice chat``."""
    parser.description = (
        "Talk to the robot apprentice. Type what you would say ('glue the head of the bear at "
        "20 mm/s in point mode', 'start teaching', 'stop'); 'help' lists what it understands. "
        "Without a robot attached, demonstrations are recorded paths and executions are "
        "played back on a clock, with the real DMP+ learning and the real knowledge base."
    )
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--script",
        metavar="FILE",
        help="run a scripted session (one operator line per line, '#' comments) "
        "and print the transcript",
    )
    source.add_argument(
        "--speech",
        action="store_true",
        help="spoken input and output (needs apprentice.speech.chat_io)",
    )
    parser.add_argument(
        "--speaker",
        metavar="FILE.mllr",
        help="with --speech: the operator's speaker transform (made by 'apprentice enrol')",
    )
    parser.add_argument(
        "--microphone",
        action="store_true",
        help="with --speech: listen to the microphone (the default when stdin "
        "is a terminal and an input device exists; otherwise WAV paths are "
        "read from stdin); while the robot speaks, only a stop order is "
        "taken from it (the microphone hears the loudspeaker), and a stop "
        "said over the robot's voice is not recognised unless "
        "--echo-cancel: keep the stop button at hand",
    )
    parser.add_argument(
        "--barge-in",
        action="store_true",
        help="with --microphone: take everything the operator says while the "
        "robot speaks (for a headset, or a microphone that does not hear "
        "the loudspeaker)",
    )
    parser.add_argument(
        "--echo-cancel",
        action="store_true",
        help="with --microphone (experimental): play the robot's voice and "
        "record through one duplex stream in a process of its own that "
        "cancels the robot's echo, so that a stop said over its voice is "
        "heard (11 of 18, benchmarks/bench_barge_in.py); it needs a machine "
        "that is not busy: under load the cancelling failed",
    )
    add_device_argument(parser)
    parser.add_argument(
        "--store",
        metavar="DIR",
        help="knowledge-base directory (default: the persistent default store)",
    )
    parser.add_argument(
        "--memory", action="store_true", help="use a throw-away in-memory knowledge base"
    )
    parser.add_argument(
        "--models", metavar="DIR", help="where learned models are written (default: <home>/models)"
    )
    parser.add_argument(
        "--demos",
        metavar="DIR",
        help="directory of recorded demonstration CSVs, labelled '<figurine>' or "
        "'<figurine>/<part>' (default: paths traced along the figurines)",
    )
    parser.add_argument(
        "--time-scale",
        type=float,
        default=0.02,
        metavar="S",
        help="playback clock: wall seconds per second of robot path (default 0.02; 0 = instantly)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the wording (default 0)")


def _config(args: argparse.Namespace):
    from apprentice.dialogue.session import SessionConfig
    from apprentice.knowledge import default_home, default_store_path
    from apprentice.skills import RecordedDemonstrations

    if args.time_scale < 0:
        raise ValueError(f"--time-scale must be >= 0, got {args.time_scale}")
    store = None if args.memory else (args.store or default_store_path())
    return SessionConfig(
        store=store,
        models_dir=args.models or (default_home() / "models"),
        demonstrations=RecordedDemonstrations.from_directory(args.demos) if args.demos else None,
        time_scale=args.time_scale,
        seed=args.seed,
        confirm_motion=args.speech,  # what was heard may be wrong: the go-ahead is asked first
    )


def _speech_io(args: argparse.Namespace) -> tuple[InputSource, OutputSink]:
    try:
        module = importlib.import_module("apprentice.speech.chat_io")
    except ImportError as exc:
        raise RuntimeError(
            f"spoken chat needs apprentice.speech.chat_io, which is not available here ({exc})"
        ) from exc
    return module.speech_io(args)


async def _interactive(config, source: InputSource, sink: OutputSink) -> None:
    from apprentice.dialogue.session import Session

    session = Session(config)
    session.listeners.append(sink.say)
    try:
        async with session:
            async for line in source.lines():
                await session.say(line, wait_for_robot=source.wait_for_robot)
                if session.state == "finished":
                    break
            await session.settle()
    finally:
        sink.close()


async def _scripted(config, lines: list[str]) -> list[tuple[str, str]]:
    from apprentice.dialogue.session import Session

    async with Session(config) as session:
        return await session.run_script(lines)


def run(args: argparse.Namespace) -> int:
    """Run the chat; returns the exit status."""
    try:
        for option, given in (("--speaker", args.speaker), ("--microphone", args.microphone),
                              ("--device", args.device)):  # fmt: skip
            if given and not args.speech:
                raise ValueError(f"{option} is an option of spoken input: add --speech")
        for option, given in (("--device", args.device), ("--barge-in", args.barge_in),
                              ("--echo-cancel", args.echo_cancel)):  # fmt: skip
            if given and not args.microphone:
                raise ValueError(f"{option} is an option of the microphone: add --microphone")
        config = _config(args)
        if args.script:
            transcript = asyncio.run(_scripted(config, read_script(args.script)))
            for who, text in transcript:
                print(f"{who}: {text}")
            return 0
        source, sink = _speech_io(args) if args.speech else (ConsoleInput(), PrintSink())
        asyncio.run(_interactive(config, source, sink))
        return 0
    except (ValueError, OSError, RuntimeError) as exc:  # OSError: missing files, timeouts
        print(f"apprentice chat: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
