"""STOP from the station stops the arm within one control cycle, whatever it is doing."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.app.station import Station, StationOptions
from apprentice.messages import Utterance, topics
from tests.station.conftest import GLUE_THE_BEAR, learned_bear_home


@pytest.mark.slow
def test_stop_halts_the_arm_within_one_control_cycle(tmp_path):
    store = learned_bear_home(tmp_path)
    options = StationOptions(
        port=0, rosbridge_port=0, home=tmp_path, store=store, models_dir=tmp_path / "models",
        speech=False, camera=False,
    )  # fmt: skip

    async def main():
        async with Station(options) as station:
            controller = station.controller
            robot = controller.robot
            cycles_after_stop = []
            stopped = asyncio.Event()
            wait_cycle = robot.wait_cycle

            def counted():
                if stopped.is_set():
                    cycles_after_stop.append(robot.time)
                return wait_cycle()

            robot.wait_cycle = counted
            station.session.bus.publish(topics.UTTERANCE, Utterance(text=GLUE_THE_BEAR))
            async with asyncio.timeout(60):  # the proposal, then its yes
                while station.session.state != "confirm":
                    await asyncio.sleep(0.01)
            station.session.bus.publish(topics.UTTERANCE, Utterance(text="yes"))
            async with asyncio.timeout(60):
                while (
                    controller.status().state != "executing" or controller.status().progress < 0.05
                ):
                    await asyncio.sleep(0.01)
            stop = next(s for s in station._services() if s.name == "/apprentice/stop")
            stopped.set()
            answer = stop.handler({})
            async with asyncio.timeout(10):
                while controller.status().state == "executing":
                    await asyncio.sleep(0.01)
            await asyncio.sleep(0.3)
            return answer, cycles_after_stop, controller.status(), controller.executions[-1]

    answer, cycles, status, execution = asyncio.run(main())
    assert answer["success"] is True
    assert len(cycles) <= 1  # the cycle under way when STOP came, and no other
    assert status.state == "stopped" and not execution.completed
    assert execution.fault.kind == "stop_request"
