"""Produce as an action across processes' buses: the simulated iiwa behind Zenoh."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from apprentice.bus import Bus
from apprentice.messages import TaskParameters
from apprentice.robot.controller import LAPController
from apprentice.robot.remote import RemoteRobotController
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.unit import RobotUnit
from apprentice.zenoh_transport import ZenohTransport
from tests.knowledge.netutil import free_port

PARAMS = TaskParameters(
    figurine="figurine_one", part="head", speed_mm_s=60.0, glue_type="continuous"
)


async def _robot_and_client(time_scale: float = 0.0):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    robot_bus = Bus(ZenohTransport(listen=[endpoint], name="robot"))
    skills_bus = Bus(ZenohTransport(connect=[endpoint], name="skills"))
    await robot_bus.start()
    await skills_bus.start()
    controller = LAPController(SimulatedIiwa(time_scale=time_scale))
    robot = RobotUnit(robot_bus, controller)
    remote = RemoteRobotController(skills_bus)
    await robot.start()
    await remote.client.start()
    await skills_bus.transport.wait_for_service("robot/execute/goal")
    return robot_bus, skills_bus, robot, remote, controller


async def _close(robot_bus, skills_bus, robot, remote):
    await remote.client.stop()
    await robot.stop()
    await skills_bus.stop()
    await robot_bus.stop()


async def _executing(remote: RemoteRobotController, fraction: float) -> asyncio.Future:
    """Start a Produce of the head in a worker thread; return once ``fraction`` of it is done."""
    model = await asyncio.to_thread(remote.learn, _head_model_demo(), 0.05)
    job = asyncio.ensure_future(asyncio.to_thread(remote.produce, model, PARAMS))
    async with asyncio.timeout(60):
        while remote.status()["progress"] < fraction:
            await asyncio.sleep(0.01)
    return job


def test_produce_runs_on_the_remote_arm_and_reports_progress():
    async def main():
        # paced (0.25 wall s per s) so the execution lasts several feedback periods (0.1 s):
        # unpaced, an idle machine can finish it before the first feedback after the start
        robot_bus, skills_bus, robot, remote, controller = await _robot_and_client(0.25)
        try:
            model = await asyncio.to_thread(remote.learn, _head_model_demo(), 0.05)
            progress: list[float] = []

            async def watch():
                while True:
                    progress.append(remote.status()["progress"])
                    await asyncio.sleep(0.02)

            watcher = asyncio.ensure_future(watch())
            result = await asyncio.to_thread(remote.produce, model, PARAMS)
            watcher.cancel()
            return result, progress, controller.executions
        finally:
            await _close(robot_bus, skills_bus, robot, remote)

    result, progress, executions = asyncio.run(asyncio.wait_for(main(), 120))
    assert result.completed and len(executions) == 1 and executions[0].completed
    assert result.summary()["samples"] == len(executions[0].executed)
    assert result.glue_used_ml == pytest.approx(executions[0].glue_used_ml, abs=1e-3)
    assert any(0 < p < 1 for p in progress)  # feedback streamed while it executed


def test_stop_cancels_the_remote_execution_half_way():
    async def main():
        robot_bus, skills_bus, robot, remote, controller = await _robot_and_client(0.25)
        try:
            job = await _executing(remote, 0.2)
            remote.stop("test stop")
            return await job, controller.executions
        finally:
            await _close(robot_bus, skills_bus, robot, remote)

    result, executions = asyncio.run(asyncio.wait_for(main(), 120))
    assert not result.completed and executions[0].fault.kind == "stop_request"
    assert 0 < result.summary()["samples"] < len(executions[0].planned)


def test_a_robot_that_falls_silent_fails_the_execution():
    async def main():
        robot_bus, skills_bus, robot, remote, _ = await _robot_and_client(0.25)
        try:
            job = await _executing(remote, 0.1)
            await robot_bus.transport.stop()  # the robot's process leaves the network
            with pytest.raises(RuntimeError, match="stopped answering"):
                await job
        finally:
            await _close(robot_bus, skills_bus, robot, remote)

    asyncio.run(asyncio.wait_for(main(), 120))


def _head_model_demo():
    from apprentice.robot.demonstration import Demonstration
    from apprentice.robot.figurines import figurine
    from apprentice.robot.teaching import VirtualOperator

    op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
    t = [0.02 * k for k in range(int(op.duration / 0.02) + 1)]
    return Demonstration(t=t, position=op.intended(t))


def test_teaching_and_learning_happen_in_the_robot_process_which_keeps_the_model(tmp_path):
    """robot/teach records the simulated arm guided by the hand; robot/learn learns there (the
    same model as learning here) and keeps it; an unknown label is a KeyError."""
    from apprentice.robot import learning
    from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
    from apprentice.robot.remote import RemoteDemonstrations

    async def main():
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        async with (
            Bus(ZenohTransport(listen=[endpoint], name="robot")) as robot_bus,
            Bus(ZenohTransport(connect=[endpoint], name="skills")) as skills_bus,
        ):
            controller = LAPController(SimulatedIiwa(time_scale=0.0))
            hand = KinaestheticDemonstrations(controller)
            arm = RobotUnit(robot_bus, controller, record=hand.record, models_dir=tmp_path)
            remote = RemoteRobotController(skills_bus)
            demos = RemoteDemonstrations(skills_bus)
            async with arm, remote.client, demos.client:
                await skills_bus.transport.wait_for_service("robot/teach/goal")
                demo = await asyncio.to_thread(demos.record, "figurine_one/head")
                model = await asyncio.to_thread(remote.learn, demo, 0.05)
                with pytest.raises(KeyError, match="cannot demonstrate"):
                    await asyncio.to_thread(demos.record, "figurine_nine")
                with pytest.raises(RuntimeError, match="worker thread"):
                    remote.learn(demo, 0.05)  # on the bus's loop it would block it
            return demo, model, hand.recorded

    demo, model, recorded = asyncio.run(asyncio.wait_for(main(), 120))
    assert len(recorded) == 1  # the arm's own recording, the one that crossed
    assert np.array_equal(demo.position, recorded[0].position)
    assert np.array_equal(demo.joints, recorded[0].joints)
    local = learning.learn(demo, 0.05)
    assert model.n_kernels_ == local.n_kernels_
    assert np.allclose(model.rollout(), local.rollout())
    kept = sorted(p.name for p in tmp_path.iterdir())
    assert len(kept) == 2 and sum(n.endswith(".demo.csv") for n in kept) == 1
    assert sum(n.endswith(".json") for n in kept) == 1
