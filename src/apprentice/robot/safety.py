"""Per-cycle safety checks of the robot side: joint limits, speed, the safety circuit.

The LAP controller runs :meth:`SafetyLimits.check` on every measured state, before it sends the
next command; a fault stops the arm in the same control cycle. The system's watchdog (which
watches :class:`~apprentice.messages.RobotState` on the bus and may call the ``robot/stop``
service) is a second, independent line of defence on top of this one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from apprentice.robot.interface import JointState
from apprentice.robot.simulation import VELOCITY_LIMIT

__all__ = ["Fault", "FaultKind", "SafetyLimits"]

FaultKind = Literal["joint_limit", "velocity_limit", "safety_break", "stop_request"]


@dataclass(frozen=True)
class Fault:
    """Why the arm was stopped.

    Attributes
    ----------
    kind : {"joint_limit", "velocity_limit", "safety_break", "stop_request"}
        The kind, named as in :class:`apprentice.messages.Alarm`.
    message : str
        An English sentence for the operator.
    stamp : float
        Robot time of the state that showed the fault, s.
    details : dict
        The values behind it (joint index, value, limit ...).
    """

    kind: FaultKind
    message: str
    stamp: float
    details: dict = field(default_factory=dict)


@dataclass
class SafetyLimits:
    """Limits checked every control cycle.

    Parameters
    ----------
    joint_lower, joint_upper : array, shape (7,)
        Joint position limits, rad (default: the iiwa's hard limits minus ``margin``).
    velocity_limit : array, shape (7,)
        Joint speed limits, rad/s (default: the data-sheet values).
    max_tool_speed : float
        Largest nozzle tip speed, mm/s (a gluing cell's collaborative limit: 250 mm/s).
    margin : float
        Distance from the hard joint limits at which a joint-limit fault is raised, rad.
    """

    joint_lower: np.ndarray | None = None
    joint_upper: np.ndarray | None = None
    velocity_limit: np.ndarray = field(default_factory=lambda: VELOCITY_LIMIT.copy())
    max_tool_speed: float = 250.0
    margin: float = 0.01

    @classmethod
    def for_robot(cls, robot, **kwargs) -> SafetyLimits:
        """Limits from a :class:`~apprentice.robot.interface.RobotInterface`'s hard limits."""
        margin = kwargs.pop("margin", 0.01)
        return cls(
            joint_lower=np.asarray(robot.joint_lower) + margin,
            joint_upper=np.asarray(robot.joint_upper) - margin,
            velocity_limit=np.asarray(robot.velocity_limit).copy(),
            margin=margin,
            **kwargs,
        )

    def check(self, state: JointState, previous: JointState | None = None) -> Fault | None:
        """The first limit ``state`` breaks, or None.

        Parameters
        ----------
        state : JointState
            The state measured this cycle.
        previous : JointState, optional
            Last cycle's state, for the tool speed.
        """
        if state.safety_break:
            return Fault("safety_break", "The safety circuit was opened.", state.stamp)
        if self.joint_lower is not None and self.joint_upper is not None:
            below = state.q < self.joint_lower
            above = state.q > self.joint_upper
            if below.any() or above.any():
                j = int(np.argmax(below | above))
                limit = float(self.joint_lower[j] if below[j] else self.joint_upper[j])
                return Fault(
                    "joint_limit",
                    f"Joint {j + 1} reached its limit ({np.degrees(state.q[j]):.1f} degrees, "
                    f"limit {np.degrees(limit):.1f}).",
                    state.stamp,
                    {"joint": j + 1, "value_rad": float(state.q[j]), "limit_rad": limit},
                )
        over = np.abs(state.qd) > self.velocity_limit
        if over.any():
            j = int(np.argmax(over))
            return Fault(
                "velocity_limit",
                f"Joint {j + 1} moved too fast ({np.degrees(abs(state.qd[j])):.0f} degrees/s, "
                f"limit {np.degrees(self.velocity_limit[j]):.0f}).",
                state.stamp,
                {
                    "joint": j + 1,
                    "value": float(state.qd[j]),
                    "limit": float(self.velocity_limit[j]),
                },
            )
        if previous is not None and state.stamp > previous.stamp:
            speed = np.linalg.norm(state.tool_position - previous.tool_position) / (
                state.stamp - previous.stamp
            )
            if speed > self.max_tool_speed:
                return Fault(
                    "velocity_limit",
                    f"The glue head moved too fast ({speed:.0f} mm/s, "
                    f"limit {self.max_tool_speed:.0f}).",
                    state.stamp,
                    {"tool_speed_mm_s": float(speed), "limit": self.max_tool_speed},
                )
        return None
