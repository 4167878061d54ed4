"""``apprentice chat --connect ENDPOINT``: talk to a system running in other processes.

The dialogue runs in an ``apprentice serve --units knowledge,skills,dialogue`` process; this
front end only carries the operator's lines to it and its sentences back, over Zenoh:

* with ``--script FILE``, each line goes to the ``session/say`` service, which answers when the
  system has reacted (and the robot has finished, unless the next line stops it); the
  transcript is printed as by the local chat;
* typed, each line is published on ``operator/utterance`` and every sentence the system says on
  ``dialogue/prompt`` is printed as it comes;
* spoken (``--speech``), the recogniser runs here, in the operator's process, and each line it
  hears goes out as a typed one does -- or, from recordings (whose lines wait for the robot, as
  the local spoken chat does), to ``session/say``; the robot's sentences are spoken here.
"""

from __future__ import annotations

import argparse
import asyncio
from typing import TYPE_CHECKING

from apprentice.app.serve import SAY_SERVICE, SayReply, SayRequest
from apprentice.bus import Bus
from apprentice.messages import Prompt, Utterance, topics

if TYPE_CHECKING:
    from apprentice.app.chat import InputSource, OutputSink

__all__ = ["run_remote", "scripted_remote"]

#: how long a scripted line may take, robot work included, s
LINE_TIMEOUT_S = 600.0


def _bus(connect: list[str]) -> Bus:
    from apprentice.zenoh_transport import ZenohTransport

    return Bus(ZenohTransport(connect=connect, name="chat", service_timeout_s=LINE_TIMEOUT_S))


async def scripted_remote(
    connect: list[str], lines: list[str], wait_s: float = 30.0
) -> list[tuple[str, str]]:
    """Say the script's lines to the remote dialogue; the transcript.

    Raises
    ------
    TimeoutError
        If no process serves the dialogue within ``wait_s`` seconds.
    """
    async with _bus(connect) as bus:
        await bus.transport.wait_for_service(SAY_SERVICE, timeout=wait_s)
        transcript: list[tuple[str, str]] = []
        for k, line in enumerate(lines):
            following = lines[k + 1] if k + 1 < len(lines) else ""
            transcript.append(("operator", line))
            reply: SayReply = await bus.call(
                SAY_SERVICE, SayRequest(text=line, next_line=following)
            )
            transcript.extend(("robot", text) for text in reply.replies)
        return transcript


async def _live(
    connect: list[str], source: InputSource, sink: OutputSink, wait_s: float = 30.0
) -> None:
    """Carry ``source``'s lines to the remote dialogue and its sentences to ``sink``."""
    async with _bus(connect) as bus:
        await bus.transport.wait_for_service(SAY_SERVICE, timeout=wait_s)

        async def speak(prompt: Prompt) -> None:  # a synthesiser must not hold up the bus
            await asyncio.to_thread(sink.say, prompt.text)

        bus.subscribe(topics.PROMPT, speak, name="speaker")
        try:
            async for line in source.lines():
                if not source.wait_for_robot:
                    bus.publish(topics.UTTERANCE, Utterance(text=line, source="keyboard"))
                    continue
                reply: SayReply = await bus.call(SAY_SERVICE, SayRequest(text=line))
                if reply.state == "finished":
                    break
            await asyncio.sleep(0.5)  # the last replies
        finally:
            sink.close()


def run_remote(
    args: argparse.Namespace,
    lines: list[str] | None,
    source: InputSource | None = None,
    sink: OutputSink | None = None,
) -> int:
    """Run ``chat --connect``: the script's ``lines``, or the lines of ``source`` (typed or
    spoken) with the replies to ``sink``."""
    if lines is not None:
        transcript = asyncio.run(scripted_remote(args.connect, lines))
        for who, text in transcript:
            print(f"{who}: {text}", flush=True)
        return 0
    if source is None or sink is None:
        raise ValueError("chat --connect needs a script, or an input and an output")
    asyncio.run(_live(args.connect, source, sink))
    return 0
