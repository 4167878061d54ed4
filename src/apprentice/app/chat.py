"""The chat: a :class:`~apprentice.app.session.Session` fed by an input source, heard by a sink.

The session's input source and output sink are pluggable (:class:`InputSource`,
:class:`OutputSink`): typed lines and printed replies by default, a script file, and spoken
input and output (from recordings or the microphone), which
:func:`apprentice.speech.chat_io.speech_io` provides. ``apprentice chat``
(:mod:`apprentice.app.commands.chat`) chooses them from its arguments.
"""

from __future__ import annotations

import asyncio
import sys
from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager, nullcontext
from pathlib import Path
from typing import Protocol, TextIO, runtime_checkable

from apprentice.app.session import Session, SessionConfig

#: What runs beside a session: ``attach(session)`` is an async context manager.
Attach = Callable[[Session], AbstractAsyncContextManager]

__all__ = [
    "Attach",
    "ConsoleInput",
    "InputSource",
    "OutputSink",
    "PrintSink",
    "read_script",
    "run_interactive",
    "run_scripted",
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


async def run_interactive(
    config: SessionConfig, source: InputSource, sink: OutputSink, attach: Attach | None = None
) -> None:
    """Run a live session: each line from ``source`` is said, each reply goes to ``sink``.

    ``attach(session)``, if given, is an async context manager that runs beside the session (the
    units of a front end).
    """
    session = Session(config)
    session.listeners.append(sink.say)
    try:
        async with session, _attached(session, attach):
            async for line in source.lines():
                await session.say(line, wait_for_robot=source.wait_for_robot)
                if session.state == "finished":
                    break
            await session.settle()
    finally:
        sink.close()


async def run_scripted(
    config: SessionConfig, lines: list[str], attach: Attach | None = None
) -> list[tuple[str, str]]:
    """Run a scripted session; returns its transcript, ``(speaker, text)`` in order."""
    async with Session(config) as session, _attached(session, attach):
        return await session.run_script(lines)


def _attached(session: Session, attach: Attach | None) -> AbstractAsyncContextManager:
    return attach(session) if attach is not None else nullcontext()
