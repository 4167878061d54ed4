"""The system in three processes over Zenoh: robot, dialogue, chat (slow: real processes)."""

from __future__ import annotations

import pytest

from tests.app.processes import Process
from tests.app.test_session import SCRIPT, STEPS, assert_in_order
from tests.knowledge.netutil import free_port

pytestmark = pytest.mark.slow


def _robot(endpoint: str) -> Process:
    return Process(
        ["serve", "--units", "robot,watchdog", "--listen", endpoint, "--time-scale", "0.1"]
    )


def _session(endpoint: str, tmp_path) -> Process:
    return Process(
        [
            "serve",
            "--units",
            "knowledge,skills,dialogue",
            "--connect",
            endpoint,
            "--store",
            str(tmp_path / "kb"),
            "--models",
            str(tmp_path / "models"),
        ]
    )


def test_the_scripted_gluing_session_completes_across_three_processes(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    script = tmp_path / "session.txt"
    script.write_text(SCRIPT)
    robot, session = _robot(endpoint), _session(endpoint, tmp_path)
    try:
        robot.wait_for("ready")
        session.wait_for("ready")
        chat = Process(["chat", "--connect", endpoint, "--script", str(script)])
        assert chat.stop_after(300) == 0, chat.output
        out = chat.output
        assert "did not get" not in out and "did not understand" not in out
        assert "operator: hello" in out
        assert_in_order(out, STEPS)
        assert "Alarm" not in out
        executions = [line for line in robot.lines if "produced" in line]
        assert len(executions) == 3  # the robot's process glued: twice whole, once stopped
    finally:
        session.stop()
        robot.stop()
