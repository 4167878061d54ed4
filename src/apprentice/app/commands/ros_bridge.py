"""``apprentice ros-bridge --connect ENDPOINT``: the system on a ROS 1 master.

The bridge (:mod:`apprentice.app.ros_bridge`) needs rospy, which Debian ships for its own
Python, so this command runs it in a process of its own on that Python: the interpreter of
``.venv-ros`` (made by ``scripts/setup.sh`` from ``/usr/bin/python3`` with the system's site
packages, plus eclipse-zenoh), or ``$APPRENTICE_ROS_PYTHON``. That process replaces this one
(``exec``), so a signal sent to ``apprentice ros-bridge`` reaches the bridge.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import apprentice

__all__ = ["add_arguments", "ros_python", "run"]

SOURCE = Path(apprentice.__file__).resolve().parents[1]
"""The directory holding the ``apprentice`` package (put on the bridge's ``PYTHONPATH``)."""


#: a long-running service: its log goes to stderr too (app/logs.py)
SERVICE = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice ros-bridge``."""
    parser.description = (
        "Join the apprentice's Zenoh network and a ROS 1 master (ROS_MASTER_URI): publish "
        "/joint_states (sensor_msgs/JointState, 50 Hz), /apprentice/task_state (std_msgs/String, "
        "JSON, 1 Hz) and /apprentice/dialogue/prompt (std_msgs/String), take "
        "/apprentice/operator/utterance (std_msgs/String) and offer /apprentice/stop "
        "(std_srvs/Trigger). Runs on Debian's Python with rospy (.venv-ros, made by "
        "scripts/setup.sh, or $APPRENTICE_ROS_PYTHON) until interrupted; waits for the master "
        "if it is not up yet."
    )
    parser.add_argument(
        "--connect",
        action="append",
        required=True,
        metavar="ENDPOINT",
        help="a process of the system that listens there, e.g. tcp/127.0.0.1:7447",
    )


def ros_python() -> str:
    """The interpreter that has rospy and zenoh.

    Raises
    ------
    RuntimeError
        If there is none (the message says how to make it).
    """
    candidates = [os.environ.get("APPRENTICE_ROS_PYTHON"), SOURCE.parent / ".venv-ros/bin/python"]
    for candidate in candidates:
        if candidate and Path(candidate).exists():
            return str(candidate)
    raise RuntimeError(
        "no Python with rospy and zenoh: run scripts/setup.sh (it makes .venv-ros from "
        "/usr/bin/python3) or set APPRENTICE_ROS_PYTHON"
    )


def run(args: argparse.Namespace) -> int:
    """Replace this process with the bridge on Debian's Python (2 if there is none)."""
    try:
        python = ros_python()
    except RuntimeError as exc:
        print(f"apprentice ros-bridge: {exc}", file=sys.stderr)
        return 2
    argv = [python, "-m", "apprentice.app.ros_bridge"]
    for endpoint in args.connect:
        argv += ["--connect", endpoint]
    path = [str(SOURCE), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in path if p)}
    sys.stdout.flush()
    os.execve(python, argv, env)
