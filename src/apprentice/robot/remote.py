"""The robot reached over the bus: Produce as the action ``robot/execute``, from another process.

The arm's controller runs next to the arm (``apprentice serve --units robot``: a
:class:`~apprentice.robot.unit.RobotUnit` serves :data:`EXECUTE_ACTION`). The skill server runs
elsewhere and drives it through :class:`RemoteRobotController`, a
:class:`~apprentice.skills.RobotController`:

* Learn and Adapt are computations on a demonstration (``dmpplus``), done where the skill server
  is, by the LAP controller's own rules (:mod:`apprentice.robot.learning`);
* Produce sends the model (``dmpplus`` JSON) and the task parameters as an :class:`ExecuteGoal`,
  follows the feedback (the progress that :meth:`RemoteRobotController.status` reports) and
  returns the result; if the robot's process falls silent the goal is *lost* and Produce fails;
* stop cancels the running goal (the robot stops at its next control cycle) and, with no goal
  running, calls ``robot/stop``.

This module does not load MuJoCo.
"""

from __future__ import annotations

import asyncio
import logging
import threading
from dataclasses import dataclass, field
from typing import Any

from pydantic import Field

from apprentice.actions import ActionClient, ActionResult, GoalHandle, new_goal_id
from apprentice.bus import Bus, ServiceError
from apprentice.messages import Message, StopRequest, TaskParameters, services
from apprentice.robot import learning
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.learning import DEFAULT_PHI
from apprentice.robot.task_model import TaskModel
from dmpplus.serialization import to_dict

__all__ = ["EXECUTE_ACTION", "ExecuteGoal", "RemoteExecution", "RemoteRobotController"]

log = logging.getLogger(__name__)

EXECUTE_ACTION = "robot/execute"
"""The action of Produce: :class:`ExecuteGoal` in, the execution summary as its result."""


class ExecuteGoal(Message):
    """Goal of :data:`EXECUTE_ACTION`: glue along a learned path.

    Attributes
    ----------
    goal_id : str
    model : dict
        The learned DMP+ (:func:`dmpplus.serialization.to_dict`).
    params : TaskParameters
        Speed, glue type, point spacing, figurine and part.
    start_phase : float
        Phase of the path to begin at (0: all of it; a stopped execution's ``phase_end``).
    """

    goal_id: str
    model: dict[str, Any]
    params: TaskParameters
    start_phase: float = Field(default=0.0, ge=0.0, lt=1.0)


@dataclass(frozen=True)
class RemoteExecution:
    """What a Produce on the remote robot did: an :class:`~apprentice.skills.ExecutionReport`."""

    completed: bool
    details: dict = field(default_factory=dict)

    @property
    def glue_used_ml(self) -> float:
        """Glue laid by the execution, ml (as the robot reported it)."""
        return float(self.details.get("glue_ml", 0.0))

    def summary(self) -> dict:
        """The execution's figures, as the robot reported them."""
        return dict(self.details)


class RemoteRobotController:
    """A :class:`~apprentice.skills.RobotController` whose arm is in another process.

    Parameters
    ----------
    bus : Bus
        A bus whose transport reaches the robot's process (a ZenohTransport).
    lost_after_s : float
        Silence of the robot after which a running execution is taken as lost, s.

    Notes
    -----
    Start :attr:`client` (a bus unit) with the other units. :meth:`produce` blocks, so call it
    from a worker thread (as the dialogue does), never on the bus loop.
    """

    def __init__(self, bus: Bus, lost_after_s: float = 1.0) -> None:
        self.bus = bus
        self.client = ActionClient(bus, EXECUTE_ACTION, ExecuteGoal, lost_after_s=lost_after_s)
        self._lock = threading.Lock()
        self._handle: GoalHandle | None = None
        self._state = "idle"
        self._progress = 0.0

    def learn(self, demonstration: Demonstration, phi: float = DEFAULT_PHI) -> TaskModel:
        """Fit the smallest DMP+ (linear decay) reproducing the demonstration within ``phi``."""
        return learning.learn(demonstration, phi)

    def adapt(self, model: TaskModel, partial_demonstration: Demonstration) -> TaskModel:
        """Insert the partial demonstration where its end points meet the learned path."""
        return learning.adapt(model, partial_demonstration, DEFAULT_PHI)

    def produce(
        self, model: TaskModel, params: TaskParameters, start_phase: float = 0.0
    ) -> RemoteExecution:
        """Execute ``model`` on the remote arm; blocks until the result.

        Raises
        ------
        RuntimeError
            If the robot cannot be reached, refuses the goal, or falls silent while executing.
        ValueError
            If the robot rejected the parameters or the path (its message is kept).
        """
        loop = self.bus._loop
        if loop is None or not loop.is_running():
            raise RuntimeError("the bus is not running")
        future = asyncio.run_coroutine_threadsafe(self._produce(model, params, start_phase), loop)
        result = future.result()
        if result.status == "lost":
            raise RuntimeError(
                f"the robot stopped answering during the execution ({result.message})"
            )
        if result.status == "aborted" and not result.details:
            raise ValueError(result.message)
        return RemoteExecution(completed=result.status == "succeeded", details=result.details)

    async def _produce(
        self, model: TaskModel, params: TaskParameters, start_phase: float
    ) -> ActionResult:
        goal = ExecuteGoal(
            goal_id=new_goal_id(), model=to_dict(model), params=params, start_phase=start_phase
        )
        self._set("executing", 0.0)
        try:
            handle = await self.client.send(goal)
        except ServiceError as exc:
            self._set("idle", 0.0)
            raise RuntimeError(f"the robot cannot execute: {exc}") from exc
        handle.on_feedback = lambda f: self._set(f.state or "executing", f.progress)
        with self._lock:
            self._handle = handle
        try:
            result = await handle.result()
        finally:
            with self._lock:
                self._handle = None
        final = {"succeeded": "idle", "canceled": "stopped", "aborted": "fault"}.get(
            result.status, "lost"
        )
        self._set(final, self._progress if result.status != "succeeded" else 1.0)
        return result

    def stop(self, reason: str = "operator request") -> None:
        """Cancel the running execution, or stop the arm if none runs (from any thread)."""
        with self._lock:
            handle = self._handle
        loop = self.bus._loop
        if handle is not None and loop is not None and loop.is_running():
            asyncio.run_coroutine_threadsafe(handle.cancel(reason), loop)
            return
        future = self.bus.call_nowait(
            services.ROBOT_STOP, StopRequest(reason=reason, source="skills")
        )
        future.add_done_callback(_log_failed_stop)

    def status(self) -> dict:
        """``{"state": ..., "progress": float, "robot": "remote"}``."""
        with self._lock:
            return {"state": self._state, "progress": round(self._progress, 4), "robot": "remote"}

    def _set(self, state: str, progress: float) -> None:
        with self._lock:
            self._state = state
            self._progress = progress


def _log_failed_stop(future) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.error("the stop request did not reach the robot: %s", future.exception())
