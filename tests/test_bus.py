"""Tests of the message bus: topics, priorities, services, units, transports, messages."""

from __future__ import annotations

import asyncio
import doctest
import logging
import threading

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

import apprentice.bus
from apprentice.bus import (
    Bus,
    InProcessTransport,
    Priority,
    ServiceError,
    SubscriptionClosed,
    Unit,
)
from apprentice.messages import (
    TOPIC_TYPES,
    ActiveTask,
    Alarm,
    PartInfo,
    Prompt,
    RobotState,
    SkillEvent,
    StopRequest,
    StopResponse,
    TaskChanges,
    TaskPage,
    TaskParameters,
    TaskQuery,
    Utterance,
    ValidationReport,
    Violation,
    WorkpieceInfo,
    Workpieces,
    register_topic,
    services,
    topics,
)
from tests.waiting import until


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 5))


def state(**kw) -> RobotState:
    base = dict(stamp=0.0, heartbeat=0.0, joint_positions=(0.0,) * 7, joint_velocities=(0.0,) * 7)
    base.update(kw)
    return RobotState(**base)


@pytest.fixture(params=[False, True], ids=["objects", "json-wire"])
def transport(request):
    return InProcessTransport(serialise=request.param)


def test_module_docstring_example_runs():
    assert doctest.testmod(apprentice.bus).failed == 0


def test_handler_receives_messages_in_order(transport):
    async def main():
        got = []
        async with Bus(transport) as bus:
            bus.subscribe(topics.PROMPT, lambda m: got.append(m.text))
            for i in range(5):
                bus.publish(topics.PROMPT, Prompt(text=str(i)))
            await asyncio.sleep(0.01)
        return got

    assert run(main()) == ["0", "1", "2", "3", "4"]


def test_async_handler_and_several_subscribers(transport):
    async def main():
        a, b = [], []

        async def slow(m):
            await asyncio.sleep(0)
            a.append(m.text)

        async with Bus(transport) as bus:
            bus.subscribe(topics.PROMPT, slow)
            bus.subscribe(topics.PROMPT, lambda m: b.append(m.text))
            bus.publish(topics.PROMPT, Prompt(text="x"))
            bus.publish("other/topic", Prompt(text="not for them"))
            await asyncio.sleep(0.01)
        return a, b

    assert run(main()) == (["x"], ["x"])


def test_raising_subscriber_is_logged_and_does_not_kill_the_bus(caplog):
    async def main():
        good = []

        def bad(m):
            raise RuntimeError("boom")

        async with Bus() as bus:
            bad_sub = bus.subscribe(topics.PROMPT, bad)
            bus.subscribe(topics.PROMPT, lambda m: good.append(m.text))
            inline_bad = bus.subscribe(topics.PROMPT, bad, inline=True)
            bus.publish(topics.PROMPT, Prompt(text="1"))
            bus.publish(topics.PROMPT, Prompt(text="2"))
            await asyncio.sleep(0.01)
        return good, bad_sub.errors, inline_bad.errors

    good, errors, inline_errors = run(main())
    assert good == ["1", "2"]
    assert errors == 2 and inline_errors == 2
    assert "boom" in caplog.text


def test_urgent_messages_and_topic_priorities_preempt():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(
                {"test/normal": Priority.NORMAL, "test/high": Priority.HIGH, topics.ALARM: 0}
            )
            bus.publish("test/normal", Prompt(text="n1"))
            bus.publish("test/normal", Prompt(text="n2"))
            bus.publish("test/high", Prompt(text="h1"))
            bus.publish(topics.ALARM, Alarm(source="t", kind="k", message="stop!"))
            bus.publish("test/normal", Prompt(text="u", urgent=True))
            out = []
            for _ in range(5):
                d = await inbox.get()
                out.append((d.topic, getattr(d.message, "text", None), d.priority))
            return out

    out = run(main())
    assert [o[2] for o in out] == [100, 100, 10, 0, 0]
    assert out[0][0] == topics.ALARM  # urgent, first to arrive among the urgent ones
    assert [o[1] for o in out[1:]] == ["u", "h1", "n1", "n2"]


def test_discard_drops_stale_messages_below_priority():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe("t")
            for i in range(3):
                bus.publish("t", Prompt(text=str(i)))
            bus.publish("t", Prompt(text="stop", urgent=True))
            dropped = inbox.discard(below=Priority.URGENT)
            first = await inbox.get()
            return dropped, first.message.text, inbox.pending

    assert run(main()) == (3, "stop", 0)


def test_bounded_queue_drops_oldest_of_lowest_priority():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe("t", maxsize=3)
            bus.publish("t", Prompt(text="urgent", urgent=True))
            for i in range(5):
                bus.publish("t", Prompt(text=str(i)))
            texts = [inbox.get_nowait().message.text for _ in range(inbox.pending)]
            return texts, inbox.dropped

    assert run(main()) == (["urgent", "3", "4"], 3)


def test_close_ends_iteration_and_wakes_getter():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe("t")
            waiter = asyncio.ensure_future(inbox.get())
            await asyncio.sleep(0)
            inbox.close()
            with pytest.raises(SubscriptionClosed):
                await waiter
            bus.publish("t", Prompt(text="late"))  # no longer delivered
            return [d async for d in inbox]

    assert run(main()) == []


def test_publish_checks_registered_types():
    bus = Bus()
    with pytest.raises(TypeError, match="'robot/state' carries RobotState"):
        bus.publish(topics.ROBOT_STATE, Prompt(text="x"))
    with pytest.raises(TypeError, match="expected a Message"):
        bus.publish("any", {"text": "x"})


def test_handler_subscription_needs_a_loop_and_inline_needs_handler():
    bus = Bus()
    with pytest.raises(RuntimeError, match="running event loop"):
        bus.subscribe("t", print)
    with pytest.raises(ValueError, match="inline"):
        bus.subscribe("t", inline=True)
    with pytest.raises(ValueError, match="empty"):
        bus.subscribe([])


def test_publish_from_another_thread_reaches_the_loop():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.ROBOT_STATE)
            t = threading.Thread(
                target=lambda: [bus.publish(topics.ROBOT_STATE, state(stamp=i)) for i in range(10)]
            )
            t.start()
            t.join()
            return [(await inbox.get()).message.stamp for _ in range(10)]

    assert run(main()) == [float(i) for i in range(10)]


def test_services_sync_async_errors(transport):
    async def main():
        stops = []

        def stop(req: StopRequest) -> StopResponse:
            stops.append(req.reason)
            return StopResponse(stopped=True, message="ok")

        async def echo(req):
            await asyncio.sleep(0)
            return Prompt(text=req.text.upper())

        def broken(req):
            raise ValueError("bad request")

        async with Bus(transport) as bus:
            bus.advertise(services.ROBOT_STOP, stop)
            bus.advertise("echo", echo)
            bus.advertise("broken", broken)
            # a sync handler has acted before call_nowait returns
            fut = bus.call_nowait(services.ROBOT_STOP, StopRequest(reason="test", source="me"))
            assert stops == ["test"] and fut.done() and fut.result().stopped
            assert (await bus.call("echo", Prompt(text="hi"))).text == "HI"
            with pytest.raises(ServiceError, match="bad request"):
                await bus.call("broken", Prompt(text="x"))
            with pytest.raises(ServiceError, match="no unit serves"):
                await bus.call("missing", Prompt(text="x"))
            with pytest.raises(ValueError, match="already advertised"):
                bus.advertise("echo", echo)
            with pytest.raises(TypeError, match="carries StopRequest"):
                bus.call_nowait(services.ROBOT_STOP, Prompt(text="x"))

    run(main())


def test_service_call_times_out():
    async def main():
        async def never(req):
            await asyncio.sleep(10)

        async with Bus() as bus:
            bus.advertise("slow", never)
            with pytest.raises(TimeoutError):
                await bus.call("slow", Prompt(text="x"), timeout=0.05)

    run(main())


def test_call_from_another_thread():
    async def main():
        async def echo(req):
            return Prompt(text=req.text + "!")

        async with Bus() as bus:
            bus.advertise("echo", echo)
            fut = await asyncio.to_thread(bus.call_nowait, "echo", Prompt(text="hey"))
            return (await asyncio.wrap_future(fut)).text

    assert run(main()) == "hey!"


class Counter(Unit):
    def __init__(self, bus):
        super().__init__(bus)
        self.ticks = 0
        self.seen = []
        self.stopped_hook = False

    async def on_start(self):
        self.subscribe(topics.PROMPT, lambda m: self.seen.append(m.text))
        self.advertise("count", lambda req: Prompt(text=str(self.ticks)))
        self.every(0.01, self._tick)

    def _tick(self):
        self.ticks += 1
        if self.ticks == 2:
            raise RuntimeError("a bad tick is logged, ticking goes on")

    async def on_stop(self):
        self.stopped_hook = True


def test_unit_lifecycle_releases_everything():
    async def main():
        async with Bus() as bus:
            unit = Counter(bus)
            async with unit:
                assert unit.running
                await unit.start()  # idempotent
                bus.publish(topics.PROMPT, Prompt(text="a"))
                await asyncio.sleep(0.06)
                count = int((await bus.call("count", Prompt(text=""))).text)
            ticks_at_stop = unit.ticks
            await asyncio.sleep(0.03)
            bus.publish(topics.PROMPT, Prompt(text="after stop"))
            await asyncio.sleep(0)
            with pytest.raises(ServiceError):
                await bus.call("count", Prompt(text=""))
            await unit.stop()  # idempotent
            return unit, count, ticks_at_stop

    unit, count, ticks_at_stop = run(main())
    assert count >= 3 and unit.ticks == ticks_at_stop
    assert unit.seen == ["a"] and unit.stopped_hook and not unit.running


def test_a_units_stop_waits_for_its_worker_threads():
    # a cancelled task cannot stop a thread: the unit's stop returns only once it has returned,
    # so what the thread uses may be closed after the stop (the station's knowledge base)
    release, started, finished = threading.Event(), [], []

    def blocking(tag):
        started.append(tag)
        release.wait(10)
        finished.append(tag)
        return tag

    async def main():
        async with Bus() as bus:
            unit = Unit(bus)
            await unit.start()
            assert await unit.to_thread(lambda: threading.current_thread().name) != (
                threading.current_thread().name
            )
            for tag in ("a", "b"):
                unit.spawn(unit.to_thread(blocking, tag))
            await until(lambda: len(started) == 2, "both threads under way")
            stopping = asyncio.ensure_future(unit.stop())
            await asyncio.sleep(0.2)  # time for a stop that did not wait to return
            assert not stopping.done() and finished == []
            release.set()
            await asyncio.wait_for(stopping, 10)
            assert sorted(finished) == ["a", "b"]

    run(main())


def test_every_rejects_bad_period():
    async def main():
        async with Bus() as bus, Unit(bus) as unit:
            with pytest.raises(ValueError, match="period_s"):
                unit.every(0, lambda: None)

    run(main())


# --------------------------------------------------------------------------- messages

EXAMPLES = [
    TaskParameters(
        task="t",
        figurine="figurine_one",
        part="head",
        speed_mm_s=30,
        glue_type="point",
        point_spacing_mm=5,
    ),
    ActiveTask(stamp=1.0, seq=3, task="a", parameters=TaskParameters(task="a"), revision=2),
    TaskChanges(stamp=1.0, seq=0, changed=(TaskParameters(task="a"),), deleted=("b",), total=1),
    TaskQuery(figurine="figurine_one", offset=10, limit=5),
    TaskPage(tasks=(TaskParameters(task="a"),), total=7),
    Workpieces(
        stamp=1.0,
        workpieces=(
            WorkpieceInfo(
                name="cat", material="wood", aliases=("kitty",), parts=(PartInfo(name="head"),)
            ),
        ),
    ),
    state(tool_position=(0.1, 0.2, 0.3), glue_level_ml=12.5, safety_break=True),
    Alarm(source="watchdog", kind="heartbeat", message="late", details={"late_s": 0.2}),
    StopRequest(reason="r", source="s"),
    StopResponse(stopped=True),
    SkillEvent(skill="execute", event="progress", progress=0.5),
    Utterance(text="glue the head"),
    Prompt(text="Shall I glue the head?"),
    ValidationReport(ok=False, violations=(Violation(code="c", params={"a": 1}, text="t"),)),
]


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_messages_roundtrip_json(message):
    assert type(message).from_json(message.to_json()) == message


def test_messages_are_frozen_and_validated():
    p = TaskParameters(speed_mm_s=20)
    with pytest.raises(ValidationError):
        p.speed_mm_s = 30
    with pytest.raises(ValidationError, match="speed_mm_s"):
        TaskParameters(speed_mm_s=-1)
    with pytest.raises(ValidationError, match="glue_type"):
        TaskParameters(glue_type="spray")
    with pytest.raises(ValidationError, match="extra"):
        TaskParameters(colour="red")


def test_task_parameters_missing_and_merged():
    p = TaskParameters(figurine="figurine_one", glue_type="point")
    assert p.missing() == ["part", "speed_mm_s", "point_spacing_mm"]
    q = p.merged(TaskParameters(glue_type="continuous", part="head", speed_mm_s=20))
    assert q.missing() == [] and q.figurine == "figurine_one" and q.glue_type == "continuous"


def test_register_topic():
    class Frame(Prompt):
        pass

    register_topic("test/frame", Frame)
    register_topic("test/frame", Frame)  # same type again is fine
    assert TOPIC_TYPES["test/frame"] is Frame
    with pytest.raises(ValueError, match="already registered"):
        register_topic("test/frame", Prompt)
    with pytest.raises(TypeError):
        register_topic("test/other", dict)


@given(st.lists(st.tuples(st.sampled_from(["a", "b", "c"]), st.booleans()), max_size=40))
def test_property_inbox_order_is_priority_then_fifo(items):
    prio = {"a": 0, "b": 5, "c": -3}

    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(prio)
            for i, (topic, urgent) in enumerate(items):
                bus.publish(topic, Prompt(text=str(i), urgent=urgent))
            return [inbox.get_nowait() for _ in range(inbox.pending)]

    out = asyncio.run(main())
    expected = sorted(
        range(len(items)),
        key=lambda i: (-(100 if items[i][1] else prio[items[i][0]]), i),
    )
    assert [int(d.message.text) for d in out] == expected


def test_a_full_inbox_never_drops_an_urgent_message_for_a_less_urgent_one():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.PROMPT, maxsize=2)
            bus.publish(topics.PROMPT, Prompt(text="stop1", urgent=True))
            bus.publish(topics.PROMPT, Prompt(text="stop2", urgent=True))
            bus.publish(topics.PROMPT, Prompt(text="chatter"))
            return [inbox.get_nowait().message.text for _ in range(inbox.pending)], inbox.dropped

    texts, dropped = run(main())
    assert texts == ["stop1", "stop2"] and dropped == 1


def test_a_full_inbox_keeps_every_urgent_message_and_the_newest_normal_ones():
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.PROMPT, maxsize=2)
            for text in ("a", "b", "stop1", "c", "stop2", "stop3"):
                bus.publish(topics.PROMPT, Prompt(text=text, urgent=text.startswith("stop")))
            return [inbox.get_nowait().message.text for _ in range(inbox.pending)]

    # urgent messages are never dropped (they may exceed the bound); normal ones give way to them
    assert run(main()) == ["stop1", "stop2", "stop3"]


def test_an_inline_handler_has_run_when_publish_returns_in_any_thread():
    async def main():
        seen: list[int] = []
        late = 0
        async with Bus() as bus:
            bus.subscribe(
                topics.ROBOT_STATE, lambda m: seen.append(threading.get_ident()), inline=True
            )

            def publish_from_worker() -> int:
                missed = 0
                for i in range(200):
                    before = len(seen)
                    bus.publish(topics.ROBOT_STATE, state(stamp=float(i)))
                    missed += len(seen) == before
                return missed

            late = await asyncio.to_thread(publish_from_worker)
        return late, set(seen)

    late, threads = run(main())
    assert late == 0
    assert threading.get_ident() not in threads  # it ran in the publishing worker's thread


def test_late_ticks_are_summed_up_not_logged_one_by_one(caplog, monkeypatch):
    import apprentice.bus as bus_module

    clock = {"t": 100.0}
    monkeypatch.setattr(bus_module.time, "monotonic", lambda: clock["t"])
    unit = Unit(Bus(), name="busy")
    with caplog.at_level(logging.DEBUG, logger="apprentice.unit.busy"):
        unit.report_late("tick", 0.2, 1, logging.WARNING)  # the first: at once
        for k in range(30):  # a flood within the spell: nothing yet
            clock["t"] += 0.1
            unit.report_late("tick", 0.1 + 0.01 * k, 2, logging.DEBUG if k % 2 else logging.WARNING)
        assert len(caplog.records) == 1 and "ran 0.200 s late" in caplog.text
        clock["t"] += 3.0  # the spell is over: the next late tick writes the summary first
        unit.report_late("tick", 0.05, 0, logging.DEBUG)
    lines = [(r.levelname, r.getMessage()) for r in caplog.records]
    assert len(lines) == 3
    level, summary = lines[1]
    assert level == "WARNING"  # the most severe of the spell
    assert "30 more late tick(s)" in summary and "the worst 0.390 s late" in summary
    assert "60 tick(s) skipped" in summary
    assert lines[2][0] == "DEBUG" and "ran 0.050 s late" in lines[2][1]
