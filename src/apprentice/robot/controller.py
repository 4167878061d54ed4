"""The LAP robot controller: Learn, Adapt, Produce.

* **Learn** -- a full demonstration becomes a DMP+ with linear decay; the number of kernels is the
  smallest whose reproduction MSE is below ``phi`` (:func:`dmpplus.select_n_kernels`).
* **Adapt** -- a partial demonstration (only a new segment, e.g. a new head) is located on the
  learned path by matching its first and last points to the learned trajectory, and inserted
  there with :func:`dmpplus.insert`, which re-learns only the kernels around the two junctions.
* **Produce** -- the model is rolled out in Cartesian space (workpiece frame, mm) at the requested
  speed (temporal scaling :math:`\\tau = v_{demo} / v`), on the 50 Hz control grid; the rollout is
  turned into joint targets by inverse kinematics (nozzle pointing down), checked against the
  joint speed limits, and streamed to the robot one target per control cycle. The glue valve is
  open where the planned path runs along the requested part of the figurine; the glue laid is
  computed from the *measured* tool path. The executed path is compared with the planned one.

Every control cycle, the measured state is checked against :class:`~.safety.SafetyLimits` and
against pending stop requests (``stop()``, the ``robot/stop`` bus service) before the next command
goes out: a fault or a stop halts the arm in the cycle it is seen. Each cycle's state is published
as a :class:`~apprentice.messages.RobotState` for the system's watchdog.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

import dmpplus
from apprentice.messages import RobotState, StopRequest, StopResponse, TaskParameters
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import FIGURINES, PARTS, figurine
from apprentice.robot.glue import GlueDeposit, deposit
from apprentice.robot.interface import JointState, RobotInterface
from apprentice.robot.kinematics import Kinematics
from apprentice.robot.locate import locate
from apprentice.robot.safety import Fault, SafetyLimits
from apprentice.robot.teaching import VirtualOperator, distance_to_polyline, teach

__all__ = [
    "DEFAULT_PHI",
    "TRACKING_TOLERANCE_MM",
    "ControllerStatus",
    "ExecutionResult",
    "LAPController",
    "RobotFault",
    "locate",
]

logger = logging.getLogger(__name__)

#: Default MSE threshold of Learn, mm^2 (an RMS reproduction error of about 0.2 mm).
DEFAULT_PHI = 0.05
#: Stated tolerance of Produce: the executed tip stays within this of the plan, mm.
TRACKING_TOLERANCE_MM = 1.0
#: Distance from the figurine outline beyond which the glue valve stays shut, mm.
VALVE_DISTANCE_MM = 10.0


class RobotFault(RuntimeError):
    """Raised when a fault or stop request ends teaching; carries the :class:`Fault`."""

    def __init__(self, fault: Fault) -> None:
        super().__init__(fault.message)
        self.fault = fault


@dataclass(frozen=True)
class ExecutionResult:
    """What one Produce did.

    Attributes
    ----------
    t : array, shape (n,)
        Robot time of each executed cycle, s from the start of gluing.
    planned : array, shape (n_planned, 3)
        Planned tip positions (the DMP rollout), mm, one per cycle; ``n < n_planned`` when a
        fault ended the execution early.
    executed : array, shape (n, 3)
        Measured tip positions at the end of each cycle, mm.
    joints : array, shape (n, 7)
        Measured joint angles, rad.
    valve_open : array of bool, shape (n,)
    glue : GlueDeposit
    tau : float
        Temporal scaling used.
    speed_mm_s : float
        Requested mean tool speed.
    completed : bool
        False if a fault or a stop request ended the execution early.
    fault : Fault or None
    wall_seconds : float
        Wall-clock time of the gluing loop (for the real-time factor).
    """

    t: np.ndarray
    planned: np.ndarray
    executed: np.ndarray
    joints: np.ndarray
    valve_open: np.ndarray
    glue: GlueDeposit
    tau: float
    speed_mm_s: float
    completed: bool
    fault: Fault | None = None
    wall_seconds: float = 0.0

    @property
    def tracking_error_mm(self) -> np.ndarray:
        """Distance of each executed sample from its planned one, mm, shape (n,)."""
        return np.linalg.norm(self.executed - self.planned[: len(self.executed)], axis=1)

    @property
    def sim_seconds(self) -> float:
        """Robot time the gluing took, s."""
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def realtime_factor(self) -> float:
        """Robot seconds per wall second."""
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else float("inf")

    def summary(self) -> dict:
        """Key figures as plain numbers (for logs, events and reports)."""
        err = self.tracking_error_mm
        return {
            "completed": self.completed,
            "fault": None if self.fault is None else self.fault.kind,
            "samples": len(self.executed),
            "duration_s": round(self.sim_seconds, 3),
            "tau": round(self.tau, 4),
            "max_error_mm": round(float(err.max()), 4) if len(err) else 0.0,
            "rms_error_mm": round(float(np.sqrt(np.mean(err**2))), 4) if len(err) else 0.0,
            "glue_ml": round(self.glue.volume_ml, 4),
            "realtime_factor": round(self.realtime_factor, 1),
        }


@dataclass(frozen=True)
class ControllerStatus:
    """The controller's state for the skill server and the dialogue.

    Attributes
    ----------
    state : {"idle", "teaching", "executing", "stopped", "fault"}
    fault : Fault or None
        The last fault (until the next execution starts).
    glue_level_ml : float
    progress : float
        Fraction of the current (or last) execution done.
    """

    state: Literal["idle", "teaching", "executing", "stopped", "fault"]
    fault: Fault | None = None
    glue_level_ml: float = 0.0
    progress: float = 0.0
    details: dict = field(default_factory=dict)


class LAPController:
    """Learn, Adapt, Produce on one robot arm.

    Parameters
    ----------
    robot : RobotInterface
        The arm (simulated or real).
    limits : SafetyLimits, optional
        Checked every cycle; default :meth:`SafetyLimits.for_robot`.
    publish : callable, optional
        Called with a :class:`~apprentice.messages.RobotState` every control cycle (e.g.
        ``lambda s: bus.publish(topics.ROBOT_STATE, s)``).
    glue_capacity_ml : float
        Glue in a full cartridge.
    kinematics : Kinematics, optional
        IK for planning; default the robot's own (``robot.kinematics``) or a new one.
    phi : float
        MSE threshold (mm^2) with which Adapt chooses the number of kernels of the new segment.
    """

    def __init__(
        self,
        robot: RobotInterface,
        limits: SafetyLimits | None = None,
        publish: Callable[[RobotState], None] | None = None,
        glue_capacity_ml: float = 50.0,
        kinematics: Kinematics | None = None,
        phi: float = DEFAULT_PHI,
    ) -> None:
        if not phi > 0:
            raise ValueError(f"phi must be > 0, got {phi!r}")
        self.phi = float(phi)
        self.robot = robot
        self.limits = SafetyLimits.for_robot(robot) if limits is None else limits
        self.publish = publish
        self.glue_level_ml = float(glue_capacity_ml)
        self.kinematics = kinematics or getattr(robot, "kinematics", None) or Kinematics()
        self._stop = threading.Event()
        self._stop_reason = ""
        self._last_published: tuple[float, JointState, bool] | None = None
        self._state: ControllerStatus = ControllerStatus("idle", glue_level_ml=self.glue_level_ml)
        self._lock = threading.Lock()
        #: every ExecutionResult produced, oldest first (for reports and a GUI)
        self.executions: list[ExecutionResult] = []

    # ------------------------------------------------------------------ Learn
    def learn(self, demonstration: Demonstration, phi: float = DEFAULT_PHI) -> dmpplus.DMPPlus:
        """A linear-decay DMP+ of the tool path, with the fewest kernels that reach ``phi``.

        Parameters
        ----------
        demonstration : Demonstration
            A full demonstration (uniformly sampled, e.g. at 50 Hz).
        phi : float
            MSE threshold, mm^2.
        """
        model = dmpplus.select_n_kernels(
            demonstration.t, demonstration.position, phi=phi, decay="linear", relative=False
        )
        logger.info(
            "learned %r: %d kernels, MSE %.4f mm^2 (phi %.4g)",
            demonstration.label,
            model.n_kernels_,
            model.mse_,
            phi,
        )
        return model

    # ------------------------------------------------------------------ Adapt
    def adapt(
        self, model: dmpplus.DMPPlus, partial_demonstration: Demonstration
    ) -> dmpplus.DMPPlus:
        """Replace the stretch of ``model`` that ``partial_demonstration`` re-teaches.

        The stretch is found by :func:`locate`; :func:`dmpplus.insert` replaces it, re-learning
        only the kernels near the two junctions besides the new segment's own, whose number is
        chosen with the threshold :attr:`phi` (``relearned_kernels_`` on the result lists both).
        """
        t_start, t_end, gap = locate(model, partial_demonstration)
        new = dmpplus.insert(
            model,
            t_start,
            t_end,
            partial_demonstration.t,
            partial_demonstration.position,
            phi=self.phi,
            relative=False,
        )
        relearned = np.asarray(new.relearned_kernels_)
        logger.info(
            "adapted with %r: replaced %.2f-%.2f s (end points %.2f mm off); re-learned %d of %d "
            "kernels (%d to %d)",
            partial_demonstration.label,
            t_start,
            t_end,
            gap,
            len(relearned),
            new.n_kernels_,
            relearned.min(),
            relearned.max(),
        )
        return new

    # ------------------------------------------------------------------ Produce
    def plan(self, model: dmpplus.DMPPlus, speed_mm_s: float) -> tuple[np.ndarray, float]:
        """The Cartesian rollout on the control grid at a mean tool speed.

        Returns
        -------
        planned : array, shape (n, 3)
            Tip positions, mm, one per control cycle.
        tau : float
            Temporal scaling (``> 1`` is slower than the demonstration).
        """
        if not speed_mm_s > 0:
            raise ValueError(f"speed_mm_s must be > 0, got {speed_mm_s!r}")
        demo_path = model.rollout()
        length = float(np.linalg.norm(np.diff(demo_path, axis=0), axis=1).sum())
        tau = (length / model.duration_) / speed_mm_s
        period = self.robot.control_period
        n = round(tau * model.duration_ / period) + 1
        # Euler steps no coarser than the demonstration's in phase: k substeps per cycle.
        k = max(1, int(np.ceil(period / (model.dt_ * tau) - 1e-9)))
        fine = model.rollout(t=np.arange((n - 1) * k + 1) * (period / k), tau=tau)
        return fine[::k], tau

    def _valve(self, planned: np.ndarray, params: TaskParameters) -> np.ndarray:
        """Open where the planned point's nearest figurine segment belongs to the chosen part."""
        part = params.part or "outline"
        if part == "outline" or params.figurine not in FIGURINES:
            return np.ones(len(planned), dtype=bool)
        shape = figurine(params.figurine)
        wanted = PARTS.get(part)
        if wanted is None:
            raise ValueError(f"unknown part {part!r}; known parts: {sorted(PARTS)}")
        distance = np.array(
            [
                distance_to_polyline(planned[:, :2], shape.points[seg.start : seg.stop + 1])
                for seg in shape.segments
            ]
        )
        nearest = np.argmin(distance, axis=0)
        in_part = np.isin(
            nearest, [i for i, seg in enumerate(shape.segments) if seg.name in wanted]
        )
        return in_part & (distance.min(axis=0) < VALVE_DISTANCE_MM)

    def produce(self, model: dmpplus.DMPPlus, params: TaskParameters) -> ExecutionResult:
        """Execute the learned path with the task's glue parameters.

        Parameters
        ----------
        model : dmpplus.DMPPlus
            The learned tool path (3-D, mm, workpiece frame).
        params : TaskParameters
            ``speed_mm_s`` (mean tool speed), ``glue_type``, ``point_spacing_mm`` and ``part``
            (``figurine`` tells where the part lies).

        Raises
        ------
        ValueError
            If a parameter is missing or invalid, the path is out of reach, or the speed would
            break a joint speed limit (checked on the plan, before anything moves).
        """
        self._stop.clear()  # a stop from now on, during planning too, ends this execution
        missing = [n for n in ("speed_mm_s", "glue_type") if getattr(params, n) is None]
        if params.glue_type == "point" and params.point_spacing_mm is None:
            missing.append("point_spacing_mm")
        if missing:
            raise ValueError(f"cannot produce: task parameters {missing} are not set")
        if model.n_dims_ != 3:
            raise ValueError(f"the model must be a 3-D tool path, it has {model.n_dims_} dims")
        planned, tau = self.plan(model, params.speed_mm_s)
        peak = np.linalg.norm(np.diff(planned, axis=0), axis=1).max() / self.robot.control_period
        if peak > 0.9 * self.limits.max_tool_speed:
            raise ValueError(
                f"speed {params.speed_mm_s} mm/s would move the glue head at {peak:.0f} mm/s at "
                f"its fastest, over 90% of the {self.limits.max_tool_speed:.0f} mm/s limit"
            )
        joints, _ = self.kinematics.solve_path(planned, self.robot.read_state().q)
        joint_speed = np.abs(np.diff(joints, axis=0)).max(axis=0) / self.robot.control_period
        too_fast = joint_speed > 0.9 * self.limits.velocity_limit
        if too_fast.any():
            j = int(np.argmax(too_fast))
            raise ValueError(
                f"speed {params.speed_mm_s} mm/s would drive joint {j + 1} at "
                f"{np.degrees(joint_speed[j]):.0f} degrees/s, over 90% of its limit"
            )
        valve = self._valve(planned, params)
        self._set("executing", progress=0.0)
        approach = self._approach(joints[0])
        fault = self._run(approach, executing=True) if len(approach) else None
        records: list[JointState] = []
        wall = time.perf_counter()
        if fault is None:
            fault = self._run(joints, executing=True, records=records)
        wall = time.perf_counter() - wall
        n = len(records)
        executed = np.array([s.tool_position for s in records]).reshape(n, 3)
        glue = deposit(
            executed,
            valve[:n],
            params.glue_type,
            params.point_spacing_mm if params.glue_type == "point" else None,
        )
        self.glue_level_ml = max(self.glue_level_ml - glue.volume_ml, 0.0)
        stamps = np.array([s.stamp for s in records])
        result = ExecutionResult(
            t=stamps - stamps[0] if n else stamps,
            planned=planned,
            executed=executed,
            joints=np.array([s.q for s in records]).reshape(n, 7),
            valve_open=valve[:n],
            glue=glue,
            tau=tau,
            speed_mm_s=float(params.speed_mm_s),
            completed=fault is None,
            fault=fault,
            wall_seconds=wall,
        )
        final = (
            "idle" if fault is None else ("stopped" if fault.kind == "stop_request" else "fault")
        )
        self.executions.append(result)
        self._set(final, fault=fault, progress=n / len(planned), details=result.summary())
        logger.info("produced %s: %s", params.task or "task", result.summary())
        return result

    def _approach(self, q_goal: np.ndarray, speed: float = 0.6) -> np.ndarray:
        """Minimum-jerk joint targets from the current position to ``q_goal``.

        The duration is the longer of: peak joint speed ``speed`` rad/s, and peak tool speed half
        the safety limit (checked on the forward kinematics of the targets).
        """
        q_start = self.robot.read_state().q
        distance = float(np.abs(q_goal - q_start).max())
        if distance < 1e-4:
            return np.zeros((0, 7))
        period = self.robot.control_period
        n = max(int(np.ceil(1.875 * distance / speed / period)), 2)
        while True:
            s = np.arange(1, n + 1) / n
            targets = q_start + (s**3 * (10 - 15 * s + 6 * s**2))[:, None] * (q_goal - q_start)
            tool = self.kinematics.forward_path(np.vstack([q_start, targets]))
            peak = np.linalg.norm(np.diff(tool, axis=0), axis=1).max() / period
            if peak <= 0.5 * self.limits.max_tool_speed:
                break
            n = int(np.ceil(n * peak / (0.45 * self.limits.max_tool_speed)))
        return np.vstack([targets, np.repeat(q_goal[None], 5, axis=0)])  # then settle

    def _run(
        self, targets: np.ndarray, executing: bool, records: list[JointState] | None = None
    ) -> Fault | None:
        """Stream joint targets, one per cycle, checking every measured state."""
        previous = self.robot.read_state()
        for k, q in enumerate(targets):
            if self._stop.is_set():
                self.robot.hold()
                return Fault("stop_request", f"Stopped: {self._stop_reason}.", previous.stamp)
            self.robot.command_joints(q)
            state = self.robot.wait_cycle()
            if records is not None:
                records.append(state)
            fault = self.limits.check(state, previous)
            self._publish(state, executing=executing and fault is None)
            if fault is not None:
                self.robot.hold()
                logger.warning("fault at t=%.3f s: %s -- arm stopped", state.stamp, fault.message)
                return fault
            if records is not None and k % 25 == 0:
                self._set("executing", progress=k / len(targets))
            previous = state
        return None

    def _publish(self, state: JointState, executing: bool) -> None:
        if self.publish is None:
            return
        now = time.monotonic()
        self._last_published = (now, state, executing)
        self.publish(
            RobotState(
                stamp=now,
                heartbeat=now,
                joint_positions=tuple(float(v) for v in state.q),
                joint_velocities=tuple(float(v) for v in state.qd),
                tool_position=tuple(float(v) for v in self.kinematics.to_base(state.tool_position)),
                safety_break=bool(state.safety_break),
                glue_level_ml=self.glue_level_ml,
                executing=executing,
            )
        )

    # ------------------------------------------------------------------ teaching
    def teach(self, operator: VirtualOperator, label: str) -> Demonstration:
        """Record a kinaesthetic demonstration (simulated arm and :class:`VirtualOperator`).

        The arm first moves (in position mode) to the start of the operator's path; then it is
        compliant while the operator guides it. The state is checked and published every cycle,
        as in Produce.

        Raises
        ------
        RobotFault
            If a fault or a stop request ends the session (the arm is held).
        """
        self._stop.clear()
        self._set("teaching")
        start = self.kinematics.solve(operator.path_mm[0], self.robot.read_state().q)
        if not start.converged:
            self._set("idle")
            raise ValueError(f"the demonstration's start {operator.path_mm[0]} mm is out of reach")
        approach = self._approach(start.q)
        fault = self._run(approach, executing=False) if len(approach) else None
        if fault is not None:
            self._set("fault" if fault.kind != "stop_request" else "stopped", fault=fault)
            raise RobotFault(fault)
        previous = [self.robot.read_state()]

        def on_cycle(state: JointState) -> None:
            fault = self.limits.check(state, previous[0])
            if fault is None and self._stop.is_set():
                fault = Fault("stop_request", f"Stopped: {self._stop_reason}.", state.stamp)
            self._publish(state, executing=False)
            previous[0] = state
            if fault is not None:
                self.robot.hold()
                self._set("fault" if fault.kind != "stop_request" else "stopped", fault=fault)
                raise RobotFault(fault)

        result = teach(self.robot, operator, label=label, on_cycle=on_cycle)
        self._set("idle")
        return result.demonstration

    def publish_idle_state(self, min_gap_s: float = 0.02) -> bool:
        """Keep the state stream going when no control cycle has published for ``min_gap_s``.

        At rest the arm's state is read afresh. While a skill holds the arm but runs no cycles
        (the moments of computation around a recording or a plan; a simulated arm does not move
        then), the last published state is sent again with a fresh heartbeat, without touching
        the robot.

        Returns
        -------
        bool
            Whether a state was published.
        """
        with self._lock:
            if self.publish is None:
                return False
            last = self._last_published
            if last is not None and time.monotonic() - last[0] < min_gap_s:
                return False
            busy = self._state.state in ("executing", "teaching")
            if busy and last is not None:
                state, executing = last[1], last[2]
            else:
                state, executing = self.robot.read_state(), False
        self._publish(state, executing=executing)
        return True

    # ------------------------------------------------------------------ stop / status
    def stop(self, reason: str = "operator request") -> None:
        """Stop the arm at the next control cycle (thread-safe)."""
        self._stop_reason = reason
        self._stop.set()
        logger.info("stop requested: %s", reason)

    def handle_stop(self, request: StopRequest) -> StopResponse:
        """Serve ``robot/stop`` on the bus (sync, so it acts within the calling cycle)."""
        self.stop(f"{request.reason} ({request.source})")
        busy = self._state.state in ("executing", "teaching")
        return StopResponse(
            stopped=True,
            message="stopping at the next control cycle" if busy else "the arm is not moving",
        )

    def status(self) -> ControllerStatus:
        """The current :class:`ControllerStatus`."""
        with self._lock:
            return self._state

    def _set(
        self,
        state: str,
        fault: Fault | None = None,
        progress: float | None = None,
        details: dict | None = None,
    ) -> None:
        with self._lock:
            old = self._state
            self._state = ControllerStatus(
                state=state,
                fault=fault,
                glue_level_ml=self.glue_level_ml,
                progress=old.progress if progress is None else progress,
                details=old.details if details is None else details,
            )
