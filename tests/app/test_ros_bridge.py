"""The ROS bridge against a real ROS 1 master, with the ROS command-line tools as the client."""

from __future__ import annotations

import os
import re
import shutil
import time

import pytest

from apprentice.app import ros_bridge
from apprentice.app.commands.ros_bridge import ros_python
from apprentice.messages import ActiveTask, StopRequest, StopResponse, Utterance, services, topics
from apprentice.robot.demonstration import JOINT_NAMES
from tests.app.processes import Process
from tests.knowledge.netutil import free_port


def test_the_bridge_speaks_the_units_wire_format():
    assert ros_bridge.JOINT_NAMES == JOINT_NAMES
    assert ros_bridge.UTTERANCE_SCHEMA == Utterance.schema_name()
    assert ros_bridge.STOP_REQUEST_SCHEMA == StopRequest.schema_name()
    assert ros_bridge.STOP_RESPONSE_SCHEMA == StopResponse.schema_name()
    assert ros_bridge.ACTIVE_TASK == topics.ACTIVE_TASK
    assert ros_bridge.ROBOT_STATE == topics.ROBOT_STATE and ros_bridge.PROMPT == topics.PROMPT
    assert ros_bridge.UTTERANCE == topics.UTTERANCE and ros_bridge.ROBOT_STOP == services.ROBOT_STOP
    assert "apprentice.messages.ActiveTask" == ActiveTask.schema_name()
    # what the bridge sends parses as the units' types
    Utterance.model_validate({"text": "hello", "source": "ros", "confidence": 1.0})
    StopRequest.model_validate({"reason": "r", "source": "ros-bridge", "urgent": True})


def _wait_subscribed(ros, topic: str, timeout: float = 30.0) -> None:
    """Wait until a ``rostopic`` node subscribes to ``topic`` on the master."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        info = ros("rostopic", "info", topic)
        info.stop_after(30)
        subscribers = info.output.partition("Subscribers:")[2]
        if "/rostopic_" in subscribers:
            return
        time.sleep(0.2)
    raise AssertionError(f"nobody subscribed to {topic}")


def _ros_missing() -> str:
    """What of ROS is missing here ("" if nothing)."""
    try:
        ros_python()
    except RuntimeError as exc:
        return str(exc)
    return "" if shutil.which("roscore") else "roscore is not on the PATH"


def _require_ros() -> None:
    """Skip without ROS on a developer's machine; fail in CI (``$CI`` set), where
    scripts/setup.sh installs it, so that a broken set-up is not a silent skip."""
    missing = _ros_missing()
    if missing and os.environ.get("CI"):
        pytest.fail(f"ROS is missing in CI: {missing} (scripts/setup.sh installs it)")
    if missing:
        pytest.skip(f"{missing} (scripts/setup.sh)")


def test_a_missing_ros_fails_in_ci_and_skips_elsewhere(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="ROS is missing in CI"):
        _require_ros()
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception):
        _require_ros()


@pytest.mark.slow
def test_ros_tools_see_the_robot_the_dialogue_and_stop_it(tmp_path):
    _require_ros()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    ros_port = free_port()
    env = {"ROS_MASTER_URI": f"http://127.0.0.1:{ros_port}", "ROS_HOME": str(tmp_path / "ros")}

    def ros(*argv: str) -> Process:
        return Process(list(argv), env=env, program=None)

    started: list[Process] = []
    try:
        master = ros("roscore", "-p", str(ros_port))
        started.append(master)
        robot = Process(["serve", "--units", "robot,watchdog", "--listen", endpoint])
        started.append(robot)
        session = Process(
            [
                "serve",
                "--units",
                "knowledge,skills,dialogue",
                "--connect",
                endpoint,
                "--memory",
                "--models",
                str(tmp_path / "models"),
            ]
        )
        started.append(session)
        master.wait_for("started core service")
        robot.wait_for("ready")
        session.wait_for("ready")
        bridge = Process(["ros-bridge", "--connect", endpoint], env=env)
        started.append(bridge)
        bridge.wait_for("ready")

        joint = ros("rostopic", "echo", "-n", "1", "/joint_states")
        assert joint.stop_after(60) == 0, joint.output
        assert "lbr_iiwa_joint_7" in joint.output and "position:" in joint.output
        rate = ros("rostopic", "hz", "-w", "100", "/joint_states")
        line = rate.wait_for("average rate", timeout=30)
        rate.stop()
        hz = float(re.search(r"average rate: ([\d.]+)", rate.lines[line]).group(1))
        assert 35 < hz < 65, rate.output  # 50 Hz, on a loaded machine

        tasks = ros("rostopic", "echo", "-n", "1", "/apprentice/task_state")
        assert tasks.stop_after(60) == 0, tasks.output
        # the beat's JSON, as rostopic prints a long string (escaped and folded)
        for field in ("seq", "stamp", "task", "parameters", "revision"):
            assert f'\\"{field}\\":' in tasks.output, tasks.output

        prompt = ros("rostopic", "echo", "-n", "1", "/apprentice/dialogue/prompt")
        _wait_subscribed(ros, "/apprentice/dialogue/prompt")
        said = ros("rostopic", "pub", "-1", "/apprentice/operator/utterance", "std_msgs/String",
                   "data: 'which tasks do you know?'")  # fmt: skip
        assert said.stop_after(60) == 0, said.output
        assert prompt.stop_after(60) == 0, prompt.output
        assert "data:" in prompt.output

        stop = ros("rosservice", "call", "/apprentice/stop")
        assert stop.stop_after(60) == 0, stop.output
        assert "success: True" in stop.output and "not moving" in stop.output
        assert any("stop requested: /apprentice/stop called" in line for line in robot.lines)
    finally:
        for process in reversed(started):
            process.stop()
