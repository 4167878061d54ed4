"""Live parameters: parsing, bounds, clear messages; the control unit's rates and units."""

from __future__ import annotations

import asyncio
import logging

import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.bus import Bus, Unit
from apprentice.messages import Prompt, topics
from apprentice.station.control import ControlUnit, LogRelay, Parameter, ParameterError


def _param(kind="float", lo=0.0, hi=1.0):
    box = {"v": 0.5}
    return Parameter("nlu", "threshold", kind, lambda: box["v"], lambda v: box.update(v=v), lo,
                     hi), box  # fmt: skip


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-10, max_value=10))
def test_a_value_is_applied_iff_it_is_within_the_bounds(value):
    p, box = _param()
    if 0.0 <= value <= 1.0:
        assert p.apply(value) == value == box["v"]
    else:
        with pytest.raises(ParameterError, match=r"nlu\.threshold must be at"):
            p.apply(value)
        assert box["v"] == 0.5  # a refused value changes nothing


@pytest.mark.parametrize(
    ("kind", "raw", "message"),
    [("float", "fast", "must be a number, not 'fast'"), ("float", "nan", "finite number"),
     ("int", "2.5", "whole number"), ("bool", "maybe", "true or false")],
)  # fmt: skip
def test_bad_values_are_named_in_one_sentence(kind, raw, message):
    p, _ = _param(kind, None, None)
    with pytest.raises(ParameterError, match=message):
        p.apply(raw)


def test_text_values_are_parsed():
    assert _param("bool", None, None)[0].apply("on") is True
    assert _param("int", 0, 10)[0].apply("7") == 7


def test_the_setters_own_refusal_is_reported():
    def refuse(_value):
        raise ValueError("the period must divide the tick")

    p = Parameter("x", "p", "float", lambda: 1.0, refuse)
    with pytest.raises(ParameterError, match=r"x\.p: the period must divide"):
        p.apply(2)


def test_status_counts_topic_rates_and_reports_units():
    async def main():
        async with Bus() as bus:
            other = Unit(bus, name="other")
            p, _ = _param()
            control = ControlUnit(bus, lambda: [other, control], [p],
                                  lambda: ("greeting", {}, []), period_s=10.0)  # fmt: skip
            async with control:
                await other.start()
                await asyncio.sleep(0.3)  # the ticker's own first beat is done
                await control.publish_once()  # the start of a counting period
                for _ in range(5):
                    bus.publish(topics.PROMPT, Prompt(text="x"))
                status = await control.publish_once()
                await other.stop()
                again = await control.publish_once()
                with pytest.raises(ParameterError, match=r"no parameter nlu\.beam"):
                    control.set_parameter("nlu", "beam", 1)
                return status, again

    status, again = asyncio.run(main())
    assert status.topics["dialogue/prompt"] > 0
    states = {u["name"]: u["state"] for u in status.units}
    assert states == {"other": "running", "control": "running"}
    assert {u["name"]: u["state"] for u in again.units}["other"] == "stopped"
    assert [p["name"] for u in status.units if u["name"] == "nlu" for p in u["parameters"]] == []


def test_the_log_relay_keeps_and_publishes_records():
    async def main():
        async with Bus() as bus:
            got = []
            bus.subscribe("station/log", got.append, inline=True)
            relay = LogRelay(bus)
            logger = logging.getLogger("apprentice.test_relay")
            logger.addHandler(relay)
            logger.setLevel(logging.INFO)
            try:
                logger.warning("glue level low: %d ml", 3)
            finally:
                logger.removeHandler(relay)
            await asyncio.sleep(0)
            return got, relay

    got, relay = asyncio.run(main())
    assert [(r.level, r.text) for r in got] == [("WARNING", "glue level low: 3 ml")]
    assert list(relay.recent) == got


def test_units_report_failures_of_their_tasks_ticks_and_heartbeats():
    class Dying(Unit):
        async def on_start(self) -> None:
            self.spawn(self._die(), name="work")

        async def _die(self) -> None:
            raise RuntimeError("the decoder crashed")

    class Flaky(Unit):
        broken = True

        async def on_start(self) -> None:
            self.every(0.02, self._tick, name="beat")

        def _tick(self) -> None:
            if self.broken:
                raise OSError("no device")

    async def main():
        async with Bus() as bus:
            dying, flaky, robot = (
                Dying(bus, name="dying"),
                Flaky(bus, name="flaky"),
                Unit(bus, name="robot"),
            )
            control = ControlUnit(bus, lambda: [dying, flaky, robot], [],
                                  lambda: ("greeting", {}, []), period_s=10.0,
                                  heartbeats={"robot": (topics.PROMPT, 0.2)})  # fmt: skip
            async with control, dying, flaky, robot:
                await asyncio.sleep(0.1)
                first = {u.name: control.unit_state(u) for u in (dying, flaky, robot)}
                await asyncio.sleep(0.2)
                silent = control.unit_state(robot)
                bus.publish(topics.PROMPT, Prompt(text="beat"))
                flaky.broken = False
                await asyncio.sleep(0.1)
                again = {u.name: control.unit_state(u) for u in (flaky, robot)}
            return first, silent, again

    first, silent, again = asyncio.run(main())
    assert first["dying"][0] == "failed" and "the decoder crashed" in first["dying"][1]
    assert first["flaky"] == ("failed", "beat: OSError('no device')")
    assert first["robot"] == ("running", "")  # within its 0.2 s
    assert silent[0] == "failed" and silent[1].startswith("nothing on dialogue/prompt for ")
    assert again == {"flaky": ("running", ""), "robot": ("running", "")}
