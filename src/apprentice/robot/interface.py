"""The one small interface between the LAP controller and a robot arm.

Joint states come in, joint or Cartesian targets go out, one exchange per control cycle (50 Hz).
:class:`~apprentice.robot.simulation.SimulatedIiwa` implements it on MuJoCo; a driver for a real
iiwa would implement the same methods over the KUKA Fast Robot Interface (FRI) or a ROS
``iiwa_stack``: ``wait_cycle`` blocks until the next FRI packet, ``set_mode("compliant")`` is the
iiwa's joint-impedance mode with low stiffness (hand guiding), ``hold`` engages the brakes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np

__all__ = ["CONTROL_PERIOD", "JointState", "Mode", "RobotInterface"]

#: Control cycle of the controller, s (50 Hz).
CONTROL_PERIOD = 0.02

Mode = Literal["position", "compliant"]
"""``"position"``: follow joint targets (stiff joint impedance). ``"compliant"``: gravity-
compensated and damped only, so an operator can guide the arm by hand."""


@dataclass(frozen=True)
class JointState:
    """The measured state of the arm at one control cycle.

    Attributes
    ----------
    stamp : float
        Robot time, s.
    q : array, shape (7,)
        Joint angles, rad.
    qd : array, shape (7,)
        Joint velocities, rad/s.
    tau : array, shape (7,)
        Commanded joint torques, N m.
    tool_position : array, shape (3,)
        Nozzle tip in the workpiece frame, mm (forward kinematics of ``q``).
    safety_break : bool
        True while the safety circuit (emergency stop, light curtain, enabling switch) is open.
    """

    stamp: float
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tool_position: np.ndarray
    safety_break: bool = False


@runtime_checkable
class RobotInterface(Protocol):
    """What the controller needs from an arm (simulated or real)."""

    #: control cycle, s
    control_period: float
    #: joint position limits, rad, shape (7,) each
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    #: joint speed limits, rad/s, shape (7,)
    velocity_limit: np.ndarray

    def read_state(self) -> JointState:
        """The latest measured state."""
        ...

    def set_mode(self, mode: Mode) -> None:
        """Switch between position control and compliant hand guiding."""
        ...

    def command_joints(self, q: np.ndarray) -> None:
        """Joint target (rad, shape (7,)) to reach by the end of the next cycle."""
        ...

    def command_cartesian(self, position_mm: np.ndarray) -> None:
        """Nozzle tip target (mm, workpiece frame, shape (3,)), nozzle pointing down."""
        ...

    def wait_cycle(self) -> JointState:
        """Let one control cycle pass and return the state measured at its end."""
        ...

    def hold(self) -> None:
        """Stop now and hold the current position (brake)."""
        ...
