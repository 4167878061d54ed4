"""The LAP robot controller: Learn, Adapt, Produce.

* **Learn** -- a full demonstration becomes a DMP+ with linear decay; the number of kernels is the
  smallest whose reproduction MSE is below ``phi`` (:func:`dmpplus.select_n_kernels`).
* **Adapt** -- a partial demonstration (only a new segment, e.g. a new head) is located on the
  learned path by matching its first and last points to the learned trajectory, and inserted
  there with :func:`dmpplus.insert`, which re-learns only the kernels around the two junctions.
* **Produce** -- the model is rolled out in Cartesian space (workpiece frame, mm) at the requested
  speed (temporal scaling :math:`\\tau = v_{demo} / v`), on the 50 Hz control grid; the rollout is
  turned into joint targets by inverse kinematics (nozzle pointing down, or along the taught
  axis when the model learned a tilt), checked against the
  joint speed limits, and streamed to the robot one target per control cycle. The glue valve is
  open where the planned path runs along the requested part of the figurine; the glue laid is
  computed from the *measured* tool path. The executed path is compared with the planned one.

Every control cycle, the measured state is checked against :class:`~.safety.SafetyLimits` and
against pending stop requests (``stop()``, the ``robot/stop`` bus service) before the next command
goes out: a fault or a stop halts the arm in the cycle it is seen. Each cycle's state is published
as a :class:`~apprentice.messages.RobotState` for the system's watchdog.

This module holds the controller and its state; each step is a module of its own:
:mod:`~.learning` (Learn, Adapt), :mod:`~.planning` (the rollout on the control grid),
:mod:`~.feasibility` (reach and speed checks), :mod:`~.valve` (where glue is laid),
:mod:`~.approach` (the move to a path's start), :mod:`~.loop` (the per-cycle loop),
:mod:`~.state` (the published state) and :mod:`~.execution` (what Produce did).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from apprentice.messages import RobotState, StopRequest, StopResponse, TaskParameters
from apprentice.robot import planning
from apprentice.robot.approach import approach
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.execution import ExecutionResult, first_sample
from apprentice.robot.feasibility import check_tool_speed, joint_targets
from apprentice.robot.figurines import Figurine, figurine
from apprentice.robot.glue import deposit
from apprentice.robot.interface import JointState, RobotInterface
from apprentice.robot.kinematics import Kinematics
from apprentice.robot.learning import DEFAULT_PHI, LearnAdapt
from apprentice.robot.loop import ControlLoop
from apprentice.robot.safety import Fault, SafetyLimits
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.state import robot_state
from apprentice.robot.task_model import TaskModel, n_path_dims
from apprentice.robot.teaching import LiveHand, VirtualOperator, guide, teach
from apprentice.robot.valve import valve_open

__all__ = ["ControllerStatus", "LAPController", "RobotFault"]

logger = logging.getLogger(__name__)


class RobotFault(RuntimeError):
    """Raised when a fault or stop request ends teaching; carries the :class:`Fault`."""

    def __init__(self, fault: Fault) -> None:
        super().__init__(fault.message)
        self.fault = fault


#: what the controller is doing
StateName = Literal["idle", "teaching", "executing", "stopped", "fault"]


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

    state: StateName
    fault: Fault | None = None
    glue_level_ml: float = 0.0
    progress: float = 0.0
    details: dict = field(default_factory=dict)


class LAPController(LearnAdapt):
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
    outline : callable
        Workpiece name -> its :class:`~apprentice.robot.figurines.Figurine` (raising KeyError
        if there is none), where the glue valve opens for a part; default the shipped
        figurines. A part of a workpiece without an outline is refused before anything moves.
    """

    phi: float

    def __init__(
        self,
        robot: RobotInterface,
        limits: SafetyLimits | None = None,
        publish: Callable[[RobotState], None] | None = None,
        glue_capacity_ml: float = 50.0,
        kinematics: Kinematics | None = None,
        phi: float = DEFAULT_PHI,
        outline: Callable[[str], Figurine] = figurine,
    ) -> None:
        if not phi > 0:
            raise ValueError(f"phi must be > 0, got {phi!r}")
        self.phi = float(phi)
        #: workpiece name -> its outline (raising KeyError if unknown), for the glue valve
        self.outline = outline
        self.robot = robot
        self.limits = SafetyLimits.for_robot(robot) if limits is None else limits
        self.publish = publish
        self.glue_level_ml = float(glue_capacity_ml)
        self.kinematics = kinematics or getattr(robot, "kinematics", None) or Kinematics()
        self.loop = ControlLoop(robot, self.limits, self._publish)
        #: (stamp, state, executing, heartbeat) of the last state published
        #: (sent at, state, executing, heartbeat, valve open) of the last state published
        self._last_published: tuple[float, JointState, bool, float, bool] | None = None
        self._state: ControllerStatus = ControllerStatus("idle", glue_level_ml=self.glue_level_ml)
        self._lock = threading.Lock()
        #: every ExecutionResult produced, oldest first (for reports and a GUI)
        self.executions: list[ExecutionResult] = []

    # ------------------------------------------------------------------ Produce
    def plan(self, model: TaskModel, speed_mm_s: float) -> tuple[np.ndarray, float]:
        """The Cartesian rollout on this arm's control grid (:func:`~.planning.plan`)."""
        return planning.plan(model, speed_mm_s, self.robot.control_period)

    def produce(
        self, model: TaskModel, params: TaskParameters, start_phase: float = 0.0
    ) -> ExecutionResult:
        """Execute the learned path with the task's glue parameters.

        Parameters
        ----------
        model : dmpplus.DMPPlus or dmpplus.CartesianDMPPlus
            The learned tool path (3-D, mm, workpiece frame), or path and nozzle pointing (the
            nozzle is then aimed along the taught axis).
        params : TaskParameters
            ``speed_mm_s`` (mean tool speed), ``glue_type``, ``point_spacing_mm`` and ``part``
            (``figurine`` tells where the part lies).
        start_phase : float
            Phase in [0, 1) of the path to begin at: 0 for the whole path, a stopped
            execution's :attr:`~.execution.ExecutionResult.phase_end` to resume it (the arm
            approaches the path there; the glue laid before is not laid again).

        Raises
        ------
        ValueError
            If a parameter is missing or invalid, the path is out of reach, or the speed would
            break a joint speed limit (checked on the plan, before anything moves).
        """
        self.loop.clear_stop()  # a stop from now on, during planning too, ends this execution
        speed, glue_type = params.speed_mm_s, params.glue_type
        missing = [n for n, v in (("speed_mm_s", speed), ("glue_type", glue_type)) if v is None]
        if glue_type == "point" and params.point_spacing_mm is None:
            missing.append("point_spacing_mm")
        if missing or speed is None or glue_type is None:
            raise ValueError(f"cannot produce: task parameters {missing} are not set")
        if n_path_dims(model) != 3:
            raise ValueError(f"the model must be a 3-D tool path, it has {n_path_dims(model)} dims")
        whole, tau = self.plan(model, speed)
        axes = planning.planned_axes(model, tau, len(whole), self.robot.control_period)
        first = first_sample(start_phase, len(whole))
        planned = whole[first:]
        valve = valve_open(whole, params, self._outline_of(params.figurine))[first:]
        period = self.robot.control_period
        check_tool_speed(planned, period, self.limits, speed)
        joints = joint_targets(
            self.kinematics,
            planned,
            self.robot.read_state().q,
            period,
            self.limits,
            speed,
            axes=None if axes is None else axes[first:],
        )
        self._set("executing", progress=0.0)
        approach = self._approach(joints[0])
        fault = self.loop.run(approach, executing=True) if len(approach) else None
        records: list[JointState] = []
        wall = time.perf_counter()
        if fault is None:
            fault = self.loop.run(
                joints,
                executing=True,
                records=records,
                on_progress=lambda done: self._set("executing", progress=done),
                valve=valve,
            )
        wall = time.perf_counter() - wall
        n = len(records)
        executed = np.array([s.tool_position for s in records]).reshape(n, 3)
        glue = deposit(
            executed,
            valve[:n],
            glue_type,
            params.point_spacing_mm if glue_type == "point" else None,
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
            speed_mm_s=float(speed),
            completed=fault is None,
            fault=fault,
            wall_seconds=wall,
            first_sample=first,
            path_samples=len(whole),
        )
        final: StateName = (
            "idle" if fault is None else ("stopped" if fault.kind == "stop_request" else "fault")
        )
        self.executions.append(result)
        self._set(final, fault=fault, progress=n / len(planned), details=result.summary())
        logger.info("produced %s: %s", params.task or "task", result.summary())
        return result

    def _approach(self, q_goal: np.ndarray) -> np.ndarray:
        """Joint targets from where the arm is to ``q_goal`` (:func:`~.approach.approach`)."""
        return approach(
            self.robot.read_state().q,
            q_goal,
            self.kinematics,
            self.robot.control_period,
            self.limits.max_tool_speed,
        )

    def _publish(
        self,
        state: JointState,
        executing: bool,
        valve_open: bool = False,
        heartbeat: float | None = None,
    ) -> None:
        """Publish one state; ``heartbeat`` defaults to the control loop's last cycle."""
        if self.publish is None:
            return
        now = time.monotonic()
        if heartbeat is None:
            heartbeat = self.loop.last_cycle if self.loop.last_cycle is not None else now
        self._last_published = (now, state, executing, heartbeat, valve_open)
        self.publish(
            robot_state(
                state, self.kinematics, self.glue_level_ml, executing, now, heartbeat, valve_open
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
        TypeError
            If the arm is not the simulated one: a virtual operator's hand acts on the simulated
            physics (a real arm is guided by a real hand).
        """
        if not isinstance(self.robot, SimulatedIiwa):
            raise TypeError(
                "teaching with a VirtualOperator needs the simulated arm (SimulatedIiwa), "
                f"not {type(self.robot).__name__}"
            )
        robot = self.robot
        self.loop.clear_stop()
        self._set("teaching")
        start = self.kinematics.solve(operator.path_mm[0], self.robot.read_state().q)
        if not start.converged:
            self._set("idle")
            raise ValueError(f"the demonstration's start {operator.path_mm[0]} mm is out of reach")
        approach = self._approach(start.q)
        fault = self.loop.run(approach, executing=False) if len(approach) else None
        if fault is not None:
            self._set("fault" if fault.kind != "stop_request" else "stopped", fault=fault)
            raise RobotFault(fault)
        # only the recording's cycles are the loop's: its set-up and the recording's
        # kinematics after it are computed with the arm held, the state read afresh
        result = teach(robot, operator, label=label, on_cycle=self._teaching_check(),
                       cycling=self.loop.cycling)  # fmt: skip
        self._set("idle")
        return result.demonstration

    def guide(self, hand: LiveHand, label: str, until: Callable[[], bool]) -> Demonstration | None:
        """Record a demonstration guided by a live hand (a person at the station) until
        ``until()`` is true; the state is checked and published every cycle, as in Produce.

        Returns
        -------
        Demonstration or None
            None if the hand never took the glue head.

        Raises
        ------
        RobotFault
            If a fault or a stop request ends the session (the arm is held).
        TypeError
            If the arm is not the simulated one (the hand's force acts on the simulated physics).
        """
        if not isinstance(self.robot, SimulatedIiwa):
            raise TypeError(
                f"guiding by a LiveHand needs SimulatedIiwa, not {type(self.robot).__name__}"
            )
        self.loop.clear_stop()
        self._set("teaching")
        try:
            with self.loop.cycling():
                return guide(self.robot, hand, label, until, on_cycle=self._teaching_check())
        finally:
            if self.status().state == "teaching":  # a fault has set its own state
                self._set("idle")

    def _teaching_check(self) -> Callable[[JointState], None]:
        """The per-cycle check of a teaching session: limits, stop requests, publishing."""
        robot = self.robot
        # the first state handed over may be the reading the session began with (guide() hands
        # over its start): it is checked against the limits, not for freshness
        previous: list[JointState | None] = [None]

        def on_cycle(state: JointState) -> None:
            self.loop.beat()
            fault = self.loop.check(state, previous[0])
            self._publish(state, executing=False)
            previous[0] = state
            if fault is not None:
                robot.hold()
                self._set("fault" if fault.kind != "stop_request" else "stopped", fault=fault)
                raise RobotFault(fault)

        return on_cycle

    def _outline_of(self, name: str | None) -> Figurine | None:
        """The outline of workpiece ``name`` from :attr:`outline`; None if it has none."""
        if name is None:
            return None
        try:
            return self.outline(name)
        except KeyError:
            return None

    def publish_idle_state(self, min_gap_s: float = 0.02) -> bool:
        """Keep the state stream going when no control cycle has published for ``min_gap_s``.

        When no control loop runs (at rest, or while a skill computes with the arm held), the
        arm's state is read afresh, and that reading is the heartbeat. While the control loop
        runs, the last state it published is sent again, with a fresh stamp but the loop's own
        heartbeat (:attr:`ControlLoop.last_cycle`): if the loop stalls, the heartbeat falls
        behind and the watchdog's heartbeat check stops the arm.

        Returns
        -------
        bool
            Whether a state was published.
        """
        with self._lock:
            if self.publish is None:
                return False
            last = self._last_published
            now = time.monotonic()
            if last is not None and now - last[0] < min_gap_s:
                return False
            if self.loop.running and last is not None:
                _, state, executing, heartbeat, valve = last
            else:
                state, executing, heartbeat, valve = self.robot.read_state(), False, now, False
        self._publish(state, executing, valve, heartbeat=heartbeat)
        return True

    # ------------------------------------------------------------------ stop / status
    def stop(self, reason: str = "operator request") -> None:
        """Stop the arm at the next control cycle (thread-safe)."""
        self.loop.request_stop(reason)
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
        state: StateName,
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
