"""The bus over Zenoh: two buses on a loopback TCP port behave as one bus, typed and checked."""

from __future__ import annotations

import asyncio
import json
import threading

import pytest
import zenoh

from apprentice import wire
from apprentice.bus import Bus, Priority, ServiceError
from apprentice.messages import (
    Alarm,
    Prompt,
    RobotState,
    StopRequest,
    StopResponse,
    Utterance,
    services,
    topics,
)
from apprentice.watchdog import Watchdog
from apprentice.zenoh_transport import ZenohTransport
from tests.knowledge.netutil import free_port


def run(coro, timeout: float = 20.0):
    return asyncio.run(asyncio.wait_for(coro, timeout))


def state(**kw) -> RobotState:
    base = dict(stamp=0.0, heartbeat=0.0, joint_positions=(0.0,) * 7, joint_velocities=(0.0,) * 7)
    base.update(kw)
    return RobotState(**base)


class Pair:
    """Two buses, one listening and one connecting, on a free loopback port."""

    async def __aenter__(self):
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.a = Bus(ZenohTransport(listen=[self.endpoint], name="a"))
        self.b = Bus(ZenohTransport(connect=[self.endpoint], name="b"))
        await self.a.start()
        await self.b.start()
        return self

    async def __aexit__(self, *exc):
        await self.b.stop()
        await self.a.stop()


def test_topics_cross_with_their_types_and_stay_in_order_within_a_topic():
    async def main():
        async with Pair() as p:
            inbox = p.b.subscribe({topics.PROMPT: Priority.NORMAL, topics.ROBOT_STATE: 0})
            local = p.a.subscribe(topics.PROMPT)
            await p.a.transport.wait_for_subscriber(topics.PROMPT)
            await p.a.transport.wait_for_subscriber(topics.ROBOT_STATE)
            sent = Prompt(text="hello")
            p.a.publish(topics.PROMPT, sent)
            for i in range(20):
                p.a.publish(topics.ROBOT_STATE, state(stamp=float(i)))
            got = [(await inbox.get()).message for _ in range(21)]
            mine = (await local.get()).message
            return sent, got, mine

    sent, got, mine = run(main())
    assert mine is sent  # within the process: the very object, as in-process
    prompts = [m for m in got if isinstance(m, Prompt)]
    states = [m for m in got if isinstance(m, RobotState)]
    assert prompts == [sent] and prompts[0] is not sent  # across: an equal copy, of its type
    # in order within a topic (two topics' messages may interleave in either order)
    assert [m.stamp for m in states] == [float(i) for i in range(20)]


def test_an_urgent_message_overtakes_queued_ones_across_processes():
    async def main():
        async with Pair() as p:
            inbox = p.b.subscribe(topics.PROMPT)
            await p.a.transport.wait_for_subscriber(topics.PROMPT)
            for i in range(5):
                p.a.publish(topics.PROMPT, Prompt(text=f"chatter{i}"))
            p.a.publish(topics.PROMPT, Prompt(text="stop", urgent=True))
            async with asyncio.timeout(5):
                while inbox.pending < 6:
                    await asyncio.sleep(0.01)
            return [inbox.get_nowait().message.text for _ in range(6)]

    texts = run(main())
    assert texts[0] == "stop" and texts[1:] == [f"chatter{i}" for i in range(5)]


def test_services_across_processes_sync_async_and_errors():
    async def main():
        async with Pair() as p:
            stops = []

            def stop(req: StopRequest) -> StopResponse:
                stops.append((req.reason, threading.current_thread() is threading.main_thread()))
                return StopResponse(stopped=True, message="stopped")

            async def echo(req: Prompt) -> Prompt:
                await asyncio.sleep(0.01)
                return Prompt(text=req.text.upper())

            def broken(req):
                raise ValueError("bad request")

            p.a.advertise(services.ROBOT_STOP, stop)
            p.a.advertise("echo", echo)
            p.a.advertise("broken", broken)
            await p.b.transport.wait_for_service("broken")
            response = await p.b.call(services.ROBOT_STOP, StopRequest(reason="r", source="t"))
            echoed = await p.b.call("echo", Prompt(text="hi"))
            from_thread = await asyncio.to_thread(
                lambda: p.b.call_nowait("echo", Prompt(text="thread")).result(5)
            )
            with pytest.raises(ServiceError, match="bad request"):
                await p.b.call("broken", Prompt(text="x"))
            with pytest.raises(ServiceError, match="no unit serves"):
                await p.b.call("missing", Prompt(text="x"))
            return response, echoed, from_thread, stops

    response, echoed, from_thread, stops = run(main())
    assert isinstance(response, StopResponse) and response.stopped
    assert echoed == Prompt(text="HI") and from_thread == Prompt(text="THREAD")
    assert stops == [("r", False)]  # run in the transport's thread, not the loop's


def test_a_malformed_message_is_dropped_and_the_bus_goes_on(caplog):
    async def main():
        async with Pair() as p:
            inbox = p.b.subscribe(topics.UTTERANCE)
            await p.a.transport.wait_for_subscriber(topics.UTTERANCE)
            session = p.a.transport.session
            key = wire.topic_key(topics.UTTERANCE)
            utterance = Utterance.schema_name()
            for payload, schema in (
                ("{not json", utterance),
                (json.dumps({"text": "x", "confidence": 7.0}), utterance),  # out of range
                (Prompt(text="x").to_json(), Prompt.schema_name()),  # wrong type for the topic
                (Utterance(text="x").to_json(), None),  # no schema
            ):
                encoding = wire.encoding_of(schema) if schema else "text/plain"
                session.put(key, payload, encoding=zenoh.Encoding(encoding))
            p.a.publish(topics.UTTERANCE, Utterance(text="good"))
            good = (await inbox.get()).message
            return good, p.b.transport.rejected, inbox.pending

    good, rejected, pending = run(main())
    assert good == Utterance(text="good") and rejected == 4 and pending == 0
    assert "dropped a message from the network" in caplog.text


def test_the_watchdog_stops_a_remote_robot_through_the_service():
    async def main():
        async with Pair() as p:
            stops: list[str] = []
            p.a.advertise(
                services.ROBOT_STOP,
                lambda r: stops.append(r.reason) or StopResponse(stopped=True),
            )
            alarms = p.a.subscribe(topics.ALARM)
            watchdog = Watchdog(p.b)
            async with watchdog:
                await p.a.transport.wait_for_subscriber(topics.ROBOT_STATE)
                await p.b.transport.wait_for_service(services.ROBOT_STOP)
                p.a.publish(topics.ROBOT_STATE, state(glue_level_ml=0.1))
                alarm = (await alarms.get()).message
                async with asyncio.timeout(5):
                    while not stops:
                        await asyncio.sleep(0.01)
            return alarm, stops

    alarm, stops = run(main())
    assert isinstance(alarm, Alarm) and alarm.kind == "glue_supply"
    assert len(stops) == 1 and "glue" in stops[0]
