"""Per-cycle safety checks of the robot side: a well-formed, finite, fresh state inside the limits.

The LAP controller runs :meth:`SafetyLimits.check` on every measured state, before it sends the
next command; a fault stops the arm in the same control cycle. In order:

* **invalid_state** -- a measurement of the wrong shape, or one that is not a number (NaN) or
  infinite (positions, velocities, torques, the tool position, the stamp): a sensor or driver
  failure, never a value to compare with a limit (NaN compares false with every limit);
* **stale_state** -- the robot's clock did not advance since the previous cycle (the driver
  returned an old packet);
* **safety_break** -- the safety circuit is open;
* **joint_limit**, **workspace** (the tool tip outside the cell's box), **velocity_limit** (joint
  speed, then the tool's speed between two cycles), **torque_limit**.

The system's watchdog (which watches :class:`~apprentice.messages.RobotState` on the bus and may
call the ``robot/stop`` service) is a second, independent line of defence on top of this one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from apprentice.robot.interface import JointState
from apprentice.robot.simulation import VELOCITY_LIMIT

__all__ = ["Fault", "FaultKind", "SafetyLimits"]

FaultKind = Literal[
    "invalid_state",
    "stale_state",
    "joint_limit",
    "velocity_limit",
    "torque_limit",
    "workspace",
    "safety_break",
    "stop_request",
]


@dataclass(frozen=True)
class Fault:
    """Why the arm was stopped.

    Attributes
    ----------
    kind : FaultKind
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
    torque_limit : array, shape (7,), optional
        Largest admissible commanded joint torque, N m (default: none checked; the simulated
        arm's motors saturate at their effort limit, so :meth:`for_robot` sets it just above).
    workspace_mm : ((float, float, float), (float, float, float))
        Lower and upper corner of the box the tool tip must stay in, workpiece frame, mm (below
        ``z = -2`` the nozzle would be in the table).
    """

    joint_lower: np.ndarray | None = None
    joint_upper: np.ndarray | None = None
    velocity_limit: np.ndarray = field(default_factory=lambda: VELOCITY_LIMIT.copy())
    max_tool_speed: float = 250.0
    margin: float = 0.01
    torque_limit: np.ndarray | None = None
    workspace_mm: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (-600.0, -600.0, -2.0),
        (600.0, 600.0, 800.0),
    )

    @classmethod
    def for_robot(cls, robot, **kwargs) -> SafetyLimits:
        """Limits from a :class:`~apprentice.robot.interface.RobotInterface`'s hard limits."""
        margin = kwargs.pop("margin", 0.01)
        effort = getattr(robot, "torque_limit", None)
        if effort is not None and "torque_limit" not in kwargs:
            kwargs["torque_limit"] = 1.05 * np.asarray(effort, dtype=float)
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
            Last cycle's state, for the freshness and the tool speed.
        """
        fault = self._invalid(state)
        if fault is not None:
            return fault
        if previous is not None and not state.stamp > previous.stamp:
            return Fault(
                "stale_state",
                f"The robot's state did not advance (time {state.stamp:.3f} s, "
                f"previous {previous.stamp:.3f} s).",
                state.stamp,
                {"stamp": float(state.stamp), "previous": float(previous.stamp)},
            )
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
        fault = self._workspace(state)
        if fault is not None:
            return fault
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
        return self._torque(state)

    @staticmethod
    def _invalid(state: JointState) -> Fault | None:
        """A fault if a field of ``state`` has the wrong shape or is not a finite number."""
        shapes = {"q": (7,), "qd": (7,), "tau": (7,), "tool_position": (3,)}
        for name, shape in shapes.items():
            value = np.asarray(getattr(state, name), dtype=float)
            if value.shape != shape:
                return Fault(
                    "invalid_state",
                    f"The robot state's {name} has shape {value.shape}, not {shape}.",
                    state.stamp,
                    {"field": name},
                )
            if not np.all(np.isfinite(value)):
                return Fault(
                    "invalid_state",
                    f"The robot state's {name} is not a finite number ({value.tolist()}).",
                    state.stamp,
                    {"field": name},
                )
        if not np.isfinite(state.stamp):
            return Fault("invalid_state", "The robot state's time is not finite.", 0.0)
        return None

    def _torque(self, state: JointState) -> Fault | None:
        if self.torque_limit is None:
            return None
        over = np.abs(state.tau) > self.torque_limit
        if not over.any():
            return None
        j = int(np.argmax(over))
        return Fault(
            "torque_limit",
            f"Joint {j + 1} needs too much torque ({abs(state.tau[j]):.0f} N m, "
            f"limit {self.torque_limit[j]:.0f}).",
            state.stamp,
            {"joint": j + 1, "value": float(state.tau[j]), "limit": float(self.torque_limit[j])},
        )

    def _workspace(self, state: JointState) -> Fault | None:
        lower, upper = (np.asarray(c, dtype=float) for c in self.workspace_mm)
        tip = np.asarray(state.tool_position, dtype=float)
        if np.all(tip >= lower) and np.all(tip <= upper):
            return None
        return Fault(
            "workspace",
            f"The glue head left the work cell (at {np.round(tip, 1).tolist()} mm).",
            state.stamp,
            {"x_mm": float(tip[0]), "y_mm": float(tip[1]), "z_mm": float(tip[2])},
        )
