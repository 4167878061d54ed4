"""The robot's state as the bus carries it: a :class:`~apprentice.messages.RobotState` per cycle."""

from __future__ import annotations

from apprentice.messages import RobotState
from apprentice.robot.interface import JointState
from apprentice.robot.kinematics import Kinematics

__all__ = ["robot_state"]


def robot_state(
    state: JointState,
    kinematics: Kinematics,
    glue_level_ml: float,
    executing: bool,
    now: float,
) -> RobotState:
    """The bus message of one measured state.

    Parameters
    ----------
    state : JointState
        What the arm measured.
    kinematics : Kinematics
        Turns the tip position from the workpiece frame (mm) into the base frame (m).
    glue_level_ml : float
        Glue left in the cartridge.
    executing : bool
        Whether the arm is gluing (the watchdog's tracking checks apply).
    now : float
        Stamp and heartbeat, s of ``time.monotonic()``.
    """
    x, y, z = (float(v) for v in kinematics.to_base(state.tool_position))
    return RobotState(
        stamp=now,
        heartbeat=now,
        joint_positions=tuple(float(v) for v in state.q),
        joint_velocities=tuple(float(v) for v in state.qd),
        tool_position=(x, y, z),
        safety_break=bool(state.safety_break),
        glue_level_ml=glue_level_ml,
        executing=executing,
    )
