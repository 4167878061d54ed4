"""The robot on the bus, with the system's watchdog listening."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.bus import Bus
from apprentice.messages import RobotState, StopRequest, TaskParameters, services, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import figurine
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator
from apprentice.robot.unit import RobotUnit
from apprentice.watchdog import Watchdog


def _head_model(controller):
    op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
    t = [0.02 * k for k in range(int(op.duration / 0.02) + 1)]
    return controller.learn(Demonstration(t=t, position=op.intended(t)), phi=0.05)


def test_idle_heartbeat_stop_service_and_watchdog():
    async def scenario():
        sim = SimulatedIiwa()
        controller = LAPController(sim)
        async with Bus() as bus:
            states: list[RobotState] = []
            bus.subscribe(topics.ROBOT_STATE, states.append, inline=True)
            robot = RobotUnit(bus, controller)
            watchdog = Watchdog(bus)
            await robot.start()
            await watchdog.start()
            await asyncio.sleep(0.25)
            assert len(states) >= 5 and not watchdog.alarms  # a steady heartbeat at rest
            assert not states[-1].executing
            response = await bus.call(services.ROBOT_STOP, StopRequest(reason="t", source="test"))
            assert response.stopped and "not moving" in response.message
            # an execution in a worker thread, as the skill server runs it
            model = _head_model(controller)
            params = TaskParameters(
                figurine="figurine_one", part="head", speed_mm_s=60.0, glue_type="continuous"
            )
            before = len(states)
            result = await asyncio.to_thread(controller.produce, model, params)
            await asyncio.sleep(0.05)
            assert result.completed and not watchdog.alarms
            assert sum(s.executing for s in states[before:]) >= len(result.executed)
            # the safety circuit opens while the arm rests: the watchdog raises the alarm
            sim.safety_break = True
            await asyncio.sleep(0.1)
            assert [a.kind for a in watchdog.alarms] == ["safety_break"]
            assert watchdog.stop_requests == 1
            await watchdog.stop()
            await robot.stop()
            assert controller.publish is None

    asyncio.run(scenario())


def test_bad_period():
    with pytest.raises(ValueError, match="idle_period_s"):
        RobotUnit(Bus(), LAPController(SimulatedIiwa()), idle_period_s=0)
