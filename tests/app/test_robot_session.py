"""The dialogue system driving the simulated arm; a fault mid-execution reaches the operator."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.app.session import Session, SessionConfig
from apprentice.robot.controller import LAPController
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.skills import RecordedDemonstrations
from apprentice.watchdog import WatchdogConfig


@pytest.mark.slow
def test_safety_break_during_gluing_is_told_to_the_operator(tmp_path):
    async def scenario():
        sim = SimulatedIiwa()
        controller = LAPController(sim)
        config = SessionConfig(
            models_dir=tmp_path / "models",
            demonstrations=RecordedDemonstrations.synthetic(),
            controller=controller,
            watchdog=WatchdogConfig(heartbeat_timeout_s=0.5),
        )
        async with Session(config) as session:
            watchdog = session.watchdog  # the session runs one wherever it drives the arm
            publish, count = controller.publish, [0]

            def publish_and_break(state):
                if state.executing:
                    count[0] += 1
                    if count[0] == 400:  # the light curtain is crossed while gluing
                        sim.safety_break = True
                publish(state)

            controller.publish = publish_and_break
            for line in (
                "the bear",
                "the outline",
                "continuous",
                "20 mm/s",
                "yes",
                "I'm done",
                "yes",
            ):
                await session.say(line)
            replies = await session.say("yes")  # glue it
        return replies, controller, watchdog

    replies, controller, watchdog = asyncio.run(scenario())
    text = " ".join(replies)
    assert "safety circuit" in text.lower()
    assert [a.kind for a in watchdog.alarms][:1] == ["safety_break"]
    execution = controller.executions[-1]
    assert not execution.completed and execution.fault.kind == "safety_break"
    assert 0 < len(execution.executed) < len(execution.planned)
