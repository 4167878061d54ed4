"""The state publisher on a real bus and a real store."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.bus import Bus
from apprentice.knowledge.publisher import StatePublisher
from apprentice.messages import TaskParameters, TaskParameterSnapshot, topics


def test_publishes_every_task_periodically_and_sees_changes(kb):
    kb.set_task_parameters("a", TaskParameters(figurine="figurine_one", speed_mm_s=10))

    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.TASK_PARAMETERS)
            publisher = StatePublisher(bus, kb, period_s=0.05)
            async with publisher:
                first = (await inbox.get()).message
                kb.set_task_parameters("b", TaskParameters(glue_type="point"))
                kb.set_task_parameters("a", TaskParameters(speed_mm_s=30))
                second = (await inbox.get()).message
                third = (await inbox.get()).message
            return first, second, third, publisher.published

    first, second, third, n = asyncio.run(asyncio.wait_for(main(), 5))
    assert isinstance(first, TaskParameterSnapshot) and first.seq == 0
    assert [t.task for t in first.tasks] == ["a"] and first.tasks[0].speed_mm_s == 10
    assert [t.task for t in third.tasks] == ["a", "b"] and third.tasks[0].speed_mm_s == 30
    assert second.seq == 1 and third.seq == 2 and n >= 3
    assert 0.03 < third.stamp - second.stamp < 0.2


def test_a_failing_store_read_skips_a_beat_and_goes_on(kb, caplog):
    calls = {"n": 0}
    real = kb.all_task_parameters

    def flaky():
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("store hiccup")
        return real()

    kb.all_task_parameters = flaky

    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.TASK_PARAMETERS)
            async with StatePublisher(bus, kb, period_s=0.02):
                return (await inbox.get()).message

    snapshot = asyncio.run(asyncio.wait_for(main(), 5))
    assert snapshot.seq == 0 and calls["n"] >= 2
    assert "store hiccup" in caplog.text


def test_period_must_be_positive(kb):
    with pytest.raises(ValueError, match="period_s"):
        StatePublisher(Bus(), kb, period_s=0)
