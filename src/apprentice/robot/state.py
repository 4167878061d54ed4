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
    stamp: float,
    heartbeat: float,
    valve_open: bool = False,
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
    stamp : float
        When the message is sent, s of ``time.monotonic()``.
    heartbeat : float
        When the control loop last completed a cycle (or the resting arm was last read), same
        clock: only the loop moves it, so it falls behind ``stamp`` when the loop stalls.
    valve_open : bool
        Whether the glue valve is open at this cycle.
    """
    x, y, z = (float(v) for v in kinematics.to_base(state.tool_position))
    return RobotState(
        stamp=stamp,
        heartbeat=heartbeat,
        joint_positions=tuple(float(v) for v in state.q),
        joint_velocities=tuple(float(v) for v in state.qd),
        tool_position=(x, y, z),
        safety_break=bool(state.safety_break),
        glue_level_ml=glue_level_ml,
        executing=executing,
        valve_open=bool(valve_open),
    )
