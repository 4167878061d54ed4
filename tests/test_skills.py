"""The skill server over the recorded-demonstration controller, the real DMP+ and the real KB."""

from __future__ import annotations

import asyncio
import threading
import time

import numpy as np
import pytest

import dmpplus
from apprentice.bus import Bus
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import SkillEvent, TaskParameters, topics
from apprentice.robot.figurines import figurine
from apprentice.skills import (
    DEFAULT_PHI,
    RecordedDemonstrationController,
    RecordedDemonstrations,
    RobotController,
    SkillServer,
    task_name,
)
from tests.waiting import wait_until

PARAMS = TaskParameters(
    figurine="figurine_one", part="outline", speed_mm_s=20.0, glue_type="continuous"
)


@pytest.fixture(scope="module")
def demos() -> RecordedDemonstrations:
    # the bear's "head" re-demonstration shows the rabbit's long-eared head
    return RecordedDemonstrations.synthetic(heads_from={"figurine_one": "figurine_two"})


@pytest.fixture
def server(tmp_path, demos):
    kb = KnowledgeBase.open(tmp_path / "kb")
    yield SkillServer(RecordedDemonstrationController(), kb, demos, tmp_path / "models")
    kb.close()


def _lap_controller():
    from apprentice.robot.controller import LAPController  # the robot side's implementation
    from apprentice.robot.simulation import SimulatedIiwa

    return LAPController(SimulatedIiwa())


@pytest.mark.parametrize(
    "make", [RecordedDemonstrationController, _lap_controller], ids=["playback", "lap"]
)
def test_the_server_drives_each_controller_through_the_whole_protocol(tmp_path, demos, make):
    # real calls of every protocol method: a controller whose stop() took no reason, or whose
    # produce() returned no completed/glue_used_ml/summary(), fails here
    controller = make()
    assert isinstance(controller, RobotController)
    kb = KnowledgeBase.open(tmp_path / "kb")
    try:
        server = SkillServer(controller, kb, demos, tmp_path / "models")
        task = "glue_the_head_alone"
        taught = server.teach(task, demos.record("figurine_one/head"), PARAMS)
        assert taught.ok, taught.message
        glue_before = kb.glue_level_ml()
        done = server.execute(task, PARAMS.model_copy(update={"task": task}))
        assert done.ok, done.message
        assert done.details["completed"] is True and done.details["samples"] > 1
        laid = done.details.get("glue_ml", 0.0)
        assert kb.glue_level_ml() == pytest.approx(max(0.0, glue_before - laid), abs=1e-3)
        assert (laid > 0) == (make is _lap_controller)  # the playback has no glue head
        assert server.stop("the test is over").ok
        assert server.status()["controller"]["state"] in ("idle", "stopped")
    finally:
        kb.close()


def test_synthetic_demonstrations_are_closed_outlines(demos):
    assert demos.labels == [
        "figurine_one",
        "figurine_one/head",
        "figurine_two",
        "figurine_two/head",
    ]
    outline = demos.record("figurine_one")
    assert np.allclose(outline.position[0], outline.position[-1], atol=1e-6)
    assert np.allclose(np.diff(outline.t), 1 / 50)
    with pytest.raises(KeyError, match="recorded: "):
        demos.record("figurine_nine")


def test_csv_directory_source_round_trips(tmp_path, demos):
    for label in demos.labels:
        demos.record(label).save_csv(tmp_path / f"{label.replace('/', '_')}.csv")
    loaded = RecordedDemonstrations.from_directory(tmp_path)
    assert loaded.labels == demos.labels
    with pytest.raises(FileNotFoundError):
        RecordedDemonstrations.from_directory(tmp_path / "empty")


def test_teach_registers_the_model_in_the_knowledge_base(tmp_path, server, demos):
    task = task_name("figurine_one")
    outcome = server.teach(task, demos.record("figurine_one"), PARAMS)
    assert outcome.ok, outcome.message
    assert outcome.details["mse_mm2"] < DEFAULT_PHI
    learned = server.kb.get_learned_task(task)
    assert learned.n_kernels == outcome.details["n_kernels"]
    model = dmpplus.load(learned.model_path)
    assert dmpplus.mse(demos.record("figurine_one").position, model.rollout()) < DEFAULT_PHI
    server.kb.close()  # the learned task survives a restart of the store
    with KnowledgeBase.open(tmp_path / "kb") as again:
        assert again.get_learned_task(task).model_path == learned.model_path


def test_adapt_replaces_only_the_head(server, demos):
    task = task_name("figurine_one")
    server.teach(task, demos.record("figurine_one"), PARAMS)
    before = server._model(task).rollout()
    outcome = server.adapt(task, demos.record("figurine_one/head"))
    assert outcome.ok, outcome.message
    relearned = outcome.details["relearned_kernels"]
    assert 0 < len(relearned) < outcome.details["n_kernels"]
    after = server._model(task).rollout()
    # the new path now runs over the rabbit's long ears and still along the bear's body
    rabbit_head = figurine("figurine_two").path_3d("head")
    nearest = np.min(np.linalg.norm(rabbit_head[:, None] - after[None], axis=2), axis=1)
    assert np.max(nearest) < 4.0  # (the insertion's own reproduction error is ~2 mm)
    assert after[:, 1].max() > before[:, 1].max() + 10  # the ears stand higher
    assert np.linalg.norm(after[0] - before[0]) < 1.0
    # reloading from the knowledge base gives the adapted model
    server.load(task)
    assert np.allclose(server._model(task).rollout(), after)


def test_execute_plays_at_the_requested_speed(server, demos):
    task = task_name("figurine_one")
    server.teach(task, demos.record("figurine_one"), PARAMS)
    slow = server.execute(task, PARAMS)
    fast = server.execute(task, PARAMS.model_copy(update={"speed_mm_s": 40.0}))
    assert slow.ok and fast.ok
    for outcome, speed in ((slow, 20.0), (fast, 40.0)):
        d = outcome.details
        assert d["path_length_mm"] / d["duration_s"] == pytest.approx(speed, rel=0.02)
    # the details round tau to 4 decimals
    assert slow.details["tau"] == pytest.approx(2 * fast.details["tau"], abs=2e-4)


def test_execute_is_refused_when_validation_fails(server, demos):
    task = task_name("figurine_one")
    server.teach(task, demos.record("figurine_one"), PARAMS)
    bad = PARAMS.model_copy(
        update={"glue_type": "point", "speed_mm_s": 80.0, "point_spacing_mm": 5.0}
    )
    outcome = server.execute(task, bad)
    assert not outcome.ok
    assert [v.code for v in outcome.report.violations] == ["speed_out_of_range"]
    assert "outside the range" in outcome.message


def test_unknown_task_fails_with_a_clear_message(server):
    outcome = server.execute(
        "glue_figurine_two", PARAMS.model_copy(update={"figurine": "figurine_two"})
    )
    assert not outcome.ok and "no learned task 'glue_figurine_two'" in outcome.message
    assert server.last_outcome("execute") is outcome


def test_stop_interrupts_a_running_playback(tmp_path, demos):
    controller = RecordedDemonstrationController(time_scale=0.05)  # 30 s of path in 1.5 s
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        server = SkillServer(controller, kb, demos, tmp_path / "models")
        task = task_name("figurine_one")
        server.teach(task, demos.record("figurine_one"), PARAMS)
        result = {}
        worker = threading.Thread(target=lambda: result.update(o=server.execute(task, PARAMS)))
        started = time.monotonic()
        worker.start()
        wait_until(lambda: controller.status()["progress"] >= 0.2, "a fifth of the path played")
        server.stop("test")
        worker.join(5)
        outcome = result["o"]
        assert not outcome.ok and outcome.details["stopped"]
        assert 0 < outcome.details["samples"] < outcome.details["planned_samples"]
        assert time.monotonic() - started < 1.2
        assert controller.status()["state"] == "stopped"


def test_a_stop_between_request_and_start_cancels_the_execution(server, demos):
    task = task_name("figurine_one")
    server.teach(task, demos.record("figurine_one"), PARAMS)
    seen = server.stops
    server.stop("operator")
    outcome = server.execute(task, PARAMS, stops_seen=seen)
    assert not outcome.ok and outcome.details["stopped"] and outcome.details["samples"] == 0


def test_skill_events_are_published(tmp_path, demos):
    async def main():
        async with Bus() as bus:
            events = []
            bus.subscribe(topics.SKILL_EVENTS, events.append, inline=True)
            with KnowledgeBase.open(tmp_path / "kb") as kb:
                server = SkillServer(
                    RecordedDemonstrationController(), kb, demos, tmp_path / "models", bus=bus
                )
                server.teach("glue_figurine_one", demos.record("figurine_one"), PARAMS)
                server.load("glue_figurine_two")
            await asyncio.sleep(0)
            return events

    events = asyncio.run(main())
    assert all(isinstance(e, SkillEvent) for e in events)
    assert [(e.skill, e.event) for e in events] == [
        ("teach", "started"),
        ("teach", "done"),
        ("load", "started"),
        ("load", "failed"),
    ]


def test_constructor_errors(tmp_path, demos):
    with KnowledgeBase.in_memory() as kb:
        with pytest.raises(TypeError, match="RobotController"):
            SkillServer(object(), kb, demos, tmp_path)
        with pytest.raises(TypeError, match="record"):
            SkillServer(RecordedDemonstrationController(), kb, object(), tmp_path)
    with pytest.raises(ValueError, match="time_scale"):
        RecordedDemonstrationController(time_scale=-1)
    with pytest.raises(ValueError, match="speed_mm_s"):
        RecordedDemonstrationController().plan(None, 0)


def test_an_unexpected_controller_error_is_a_failed_outcome(server, demos, monkeypatch):
    task = task_name("figurine_one")
    server.teach(task, demos.record("figurine_one"), PARAMS)

    def broken(model, params, start_phase=0.0):
        raise TypeError("a bug in the controller")

    monkeypatch.setattr(server.controller, "produce", broken)
    outcome = server.execute(task, PARAMS)
    assert not outcome.ok and outcome.message == "TypeError: a bug in the controller"
    assert server.last_outcome("execute") is outcome
