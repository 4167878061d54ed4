"""The state publisher on a real bus and a real store: active task, changes, workpieces, service."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.bus import Bus
from apprentice.knowledge.publisher import StatePublisher
from apprentice.messages import (
    ActiveTask,
    SkillEvent,
    TaskChanges,
    TaskParameters,
    TaskQuery,
    Workpieces,
    services,
    topics,
)


async def _next(inbox, timeout=5.0):
    return (await asyncio.wait_for(inbox.get(), timeout)).message


def test_beats_carry_the_active_task_and_changes_come_only_when_there_are_some(kb):
    kb.set_task_parameters("a", TaskParameters(figurine="figurine_one", speed_mm_s=10))

    async def main():
        async with Bus() as bus:
            beats = bus.subscribe(topics.ACTIVE_TASK)
            changes = bus.subscribe(topics.TASK_CHANGES)
            publisher = StatePublisher(bus, kb, period_s=0.05)
            async with publisher:
                first = await _next(beats)
                bus.publish(topics.SKILL_EVENTS, SkillEvent(skill="load", event="done", task="a"))
                await asyncio.sleep(0)
                kb.set_task_parameters("b", TaskParameters(glue_type="point"))
                kb.set_task_parameters("a", TaskParameters(speed_mm_s=30))
                change = await _next(changes)
                while (beat := await _next(beats)).task != "a":
                    pass
                for _ in range(3):  # quiet beats: no change message
                    await _next(beats)
                quiet = changes.pending
                kb.delete_task("b")
                deletion = await _next(changes)
            return first, change, beat, quiet, deletion

    first, change, beat, quiet, deletion = asyncio.run(asyncio.wait_for(main(), 10))
    assert isinstance(first, ActiveTask) and first.seq == 0 and first.task is None
    assert isinstance(change, TaskChanges) and change.seq == 0 and change.total == 2
    assert [t.task for t in change.changed] == ["a", "b"] and change.changed[0].speed_mm_s == 30
    assert beat.parameters.speed_mm_s == 30 and beat.parameters.figurine == "figurine_one"
    assert quiet == 0
    assert deletion.seq == 1 and deletion.deleted == ("b",) and deletion.changed == ()
    assert deletion.total == 1


def test_a_raw_sparql_update_is_found_by_a_full_comparison(kb):
    kb.set_task_parameters("a", TaskParameters(speed_mm_s=10))
    kb.set_task_parameters("b", TaskParameters(speed_mm_s=10))

    async def main():
        async with Bus() as bus:
            changes = bus.subscribe(topics.TASK_CHANGES)
            async with StatePublisher(bus, kb, period_s=0.03):
                kb.update(
                    "DELETE { ap:task_b ap:speedMmS ?s } INSERT { ap:task_b ap:speedMmS 12.5 }"
                    " WHERE { ap:task_b ap:speedMmS ?s }"
                )
                return await _next(changes)

    change = asyncio.run(asyncio.wait_for(main(), 5))
    assert [(t.task, t.speed_mm_s) for t in change.changed] == [("b", 12.5)]


def test_a_new_workpiece_is_published_once(kb):
    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.WORKPIECES)
            beats = bus.subscribe(topics.ACTIVE_TASK)
            async with StatePublisher(bus, kb, period_s=0.03):
                start = await _next(inbox)
                kb.add_figurine("cat", {"outline": 500.0, "head": 200.0}, material="wood")
                added = await _next(inbox)
                kb.set_task_parameters("x", TaskParameters(speed_mm_s=20))
                for _ in range(3):
                    await _next(beats)
                return start, added, inbox.pending

    start, added, pending = asyncio.run(asyncio.wait_for(main(), 5))
    assert isinstance(start, Workpieces)
    assert {w.name for w in start.workpieces} == {"figurine_one", "figurine_two"}
    cat = {w.name: w for w in added.workpieces}["cat"]
    assert cat.material == "wood" and {(p.name, p.path_length_mm) for p in cat.parts} == {
        ("outline", 500.0),
        ("head", 200.0),
    }
    assert pending == 0  # a task change does not resend the workpieces


def test_the_service_answers_one_task_or_a_page(kb):
    kb.add_learned_tasks(
        (
            f"t{i:02d}",
            f"/m/t{i}.json",
            TaskParameters(figurine=("figurine_one", "figurine_two")[i % 2]),
        )
        for i in range(30)
    )

    async def main():
        async with Bus() as bus, StatePublisher(bus, kb, period_s=10):
            one = await bus.call(services.TASKS, TaskQuery(name="t07"))
            none = await bus.call(services.TASKS, TaskQuery(name="nope"))
            page = await bus.call(
                services.TASKS, TaskQuery(figurine="the rabbit", offset=5, limit=4)
            )
            return one, none, page

    one, none, page = asyncio.run(asyncio.wait_for(main(), 5))
    assert [t.task for t in one.tasks] == ["t07"] and one.tasks[0].figurine == "figurine_two"
    assert none.tasks == () and none.total == 0
    assert [t.task for t in page.tasks] == ["t11", "t13", "t15", "t17"] and page.total == 15


def test_a_failing_store_read_skips_a_beat_and_goes_on(kb, caplog):
    calls = {"n": 0}
    real = kb.get_task_parameters

    def flaky(name):
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("store hiccup")
        return real(name)

    kb.set_task_parameters("a", TaskParameters(speed_mm_s=10))
    kb.get_task_parameters = flaky

    async def main():
        async with Bus() as bus:
            inbox = bus.subscribe(topics.ACTIVE_TASK)
            publisher = StatePublisher(bus, kb, period_s=0.02)
            publisher.active_task = "a"
            async with publisher:
                return await _next(inbox)

    beat = asyncio.run(asyncio.wait_for(main(), 5))
    assert beat.seq == 0 and beat.parameters.speed_mm_s == 10 and calls["n"] >= 2
    assert "store hiccup" in caplog.text


def test_period_must_be_positive(kb):
    with pytest.raises(ValueError, match="period_s"):
        StatePublisher(Bus(), kb, period_s=0)
