"""``apprentice chat --connect ENDPOINT``: talk to a system running in other processes.

The dialogue runs in an ``apprentice serve --units knowledge,skills,dialogue`` process; this
front end only carries the operator's lines to it and its sentences back, over Zenoh:

* with ``--script FILE``, each line goes to the ``session/say`` service, which answers when the
  system has reacted (and the robot has finished, unless the next line stops it); the
  transcript is printed as by the local chat;
* typed, each line is published on ``operator/utterance`` and every sentence the system says on
  ``dialogue/prompt`` is printed as it comes.
"""

from __future__ import annotations

import argparse
import asyncio

from apprentice.app.serve import SAY_SERVICE, SayReply, SayRequest
from apprentice.bus import Bus
from apprentice.messages import Utterance, topics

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


async def _typed(connect: list[str], source, sink, wait_s: float = 30.0) -> None:
    async with _bus(connect) as bus:
        await bus.transport.wait_for_service(SAY_SERVICE, timeout=wait_s)
        bus.subscribe(topics.PROMPT, lambda prompt: sink.say(prompt.text), inline=True)
        try:
            async for line in source.lines():
                bus.publish(topics.UTTERANCE, Utterance(text=line, source="keyboard"))
            await asyncio.sleep(0.5)  # the last replies
        finally:
            sink.close()


def run_remote(args: argparse.Namespace, lines: list[str] | None, source=None, sink=None) -> int:
    """Run ``chat --connect``: the script's ``lines``, or typed lines from ``source``."""
    if lines is not None:
        transcript = asyncio.run(scripted_remote(args.connect, lines))
        for who, text in transcript:
            print(f"{who}: {text}", flush=True)
        return 0
    asyncio.run(_typed(args.connect, source, sink))
    return 0
