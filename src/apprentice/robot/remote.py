"""The robot reached over the bus: Produce as the action ``robot/execute``, from another process.

The arm's controller runs next to the arm (``apprentice serve --units robot``: a
:class:`~apprentice.robot.unit.RobotUnit` serves :data:`EXECUTE_ACTION`). The skill server runs
elsewhere and drives it through :class:`RemoteRobotController`, a
:class:`~apprentice.skills.RobotController`:

* Learn and Adapt are computations on a demonstration (``dmpplus``), done in the robot's process
  by the LAP controller (the services :data:`LEARN_SERVICE` and :data:`ADAPT_SERVICE`), which
  also keeps every model it learned and the demonstration it came from in its own directory, so
  nothing learned is lost when another process dies;
* Produce sends the model (``dmpplus`` JSON) and the task parameters as an :class:`ExecuteGoal`,
  follows the feedback (the progress that :meth:`RemoteRobotController.status` reports) and
  returns the result; if the robot's process falls silent the goal is *lost* and Produce fails;
* stop cancels the running goal (the robot stops at its next control cycle) and, with no goal
  running, calls ``robot/stop``.

:class:`RemoteDemonstrations` is the skill server's demonstration source when the arm is
elsewhere: a demonstration is the action :data:`TEACH_ACTION`, in which the robot's process has
the operator's hand guide the compliant arm and records what the arm measured.

This module does not load MuJoCo.
"""

from __future__ import annotations

import asyncio
import logging
import threading
from dataclasses import dataclass, field
from typing import Any

from pydantic import Field

import dmpplus
from apprentice.actions import ActionClient, ActionResult, Goal, GoalHandle, new_goal_id
from apprentice.bus import Bus, ServiceError
from apprentice.messages import Message, StopRequest, TaskParameters, register_service, services
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.learning import DEFAULT_PHI
from apprentice.robot.task_model import TaskModel
from dmpplus.serialization import from_dict, to_dict

__all__ = [
    "ADAPT_SERVICE",
    "EXECUTE_ACTION",
    "LEARN_SERVICE",
    "TEACH_ACTION",
    "AdaptRequest",
    "ExecuteGoal",
    "LearnReply",
    "LearnRequest",
    "RemoteDemonstrations",
    "RemoteExecution",
    "RemoteRobotController",
    "TeachGoal",
]

log = logging.getLogger(__name__)

EXECUTE_ACTION = "robot/execute"
"""The action of Produce: :class:`ExecuteGoal` in, the execution summary as its result."""


class ExecuteGoal(Goal):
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

    model: dict[str, Any]
    params: TaskParameters
    start_phase: float = Field(default=0.0, ge=0.0, lt=1.0)


TEACH_ACTION = "robot/teach"
"""The action of a kinaesthetic demonstration: :class:`TeachGoal` in, the recording (its
:meth:`~apprentice.robot.demonstration.Demonstration.to_dict`) as the result's
``details["demonstration"]``."""

LEARN_SERVICE = "robot/learn"
"""Learn in the robot's process: :class:`LearnRequest` in, :class:`LearnReply` out."""

ADAPT_SERVICE = "robot/adapt"
"""Adapt in the robot's process: :class:`AdaptRequest` in, :class:`LearnReply` out."""


class TeachGoal(Goal):
    """Goal of :data:`TEACH_ACTION`: demonstrate ``label`` (``"F"`` or ``"F/part"``)."""

    label: str


class LearnRequest(Message):
    """Request on :data:`LEARN_SERVICE`: a demonstration (as data) and the MSE threshold."""

    demonstration: dict[str, Any]
    phi: float = Field(default=DEFAULT_PHI, gt=0.0)


class AdaptRequest(Message):
    """Request on :data:`ADAPT_SERVICE`: a learned model and a partial demonstration."""

    model: dict[str, Any]
    demonstration: dict[str, Any]


class LearnReply(Message):
    """Reply of :data:`LEARN_SERVICE` and :data:`ADAPT_SERVICE`: the model, or why not.

    Attributes
    ----------
    model : dict
        The DMP+ (:func:`dmpplus.serialization.to_dict`); empty on an error.
    path : str
        Where the robot's process keeps it.
    error : str
    """

    model: dict[str, Any] = Field(default_factory=dict)
    path: str = ""
    error: str = ""


register_service(LEARN_SERVICE, LearnRequest, LearnReply)
register_service(ADAPT_SERVICE, AdaptRequest, LearnReply)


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
        """Learn ``demonstration`` in the robot's process (:data:`LEARN_SERVICE`); blocks.

        Raises
        ------
        RuntimeError
            If the robot's process cannot be reached.
        ValueError
            If it could not learn the demonstration (its message is kept).
        """
        request = LearnRequest(demonstration=demonstration.to_dict(), phi=phi)
        return self._model(LEARN_SERVICE, request)

    def adapt(self, model: TaskModel, partial_demonstration: Demonstration) -> TaskModel:
        """Insert the partial demonstration in the robot's process (:data:`ADAPT_SERVICE`).

        Raises
        ------
        RuntimeError, ValueError
            As :meth:`learn`.
        """
        request = AdaptRequest(model=to_dict(model), demonstration=partial_demonstration.to_dict())
        return self._model(ADAPT_SERVICE, request)

    def _model(self, service: str, request: Message) -> TaskModel:
        reply = _call(self.bus, service, request, timeout=120.0)
        if not isinstance(reply, LearnReply):
            raise RuntimeError(f"{service} answered {type(reply).__name__}")
        if reply.error:
            raise ValueError(reply.error)
        model = from_dict(reply.model, source=f"the model of {service}")
        if not isinstance(model, dmpplus.DMPPlus | dmpplus.CartesianDMPPlus):
            raise ValueError(f"{service} answered a {type(model).__name__}, not a task model")
        log.info(
            "%s: the robot's process learned %d kernels (%s)", service, model.n_kernels_, reply.path
        )
        return model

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


class RemoteDemonstrations:
    """Kinaesthetic demonstrations on the arm of another process (:data:`TEACH_ACTION`).

    A :class:`~apprentice.skills.DemonstrationSource`: :meth:`record` sends the goal, waits
    while the operator's hand guides the compliant arm in the robot's process, and returns what
    the arm measured. Start :attr:`client` with the other units; call :meth:`record` from a
    worker thread (the skill server does), never on the bus loop.

    Parameters
    ----------
    bus : Bus
    lost_after_s : float
        Silence of the robot after which the demonstration is taken as lost, s.
    """

    def __init__(self, bus: Bus, lost_after_s: float = 1.0) -> None:
        self.bus = bus
        self.client = ActionClient(bus, TEACH_ACTION, TeachGoal, lost_after_s=lost_after_s)

    def record(self, label: str) -> Demonstration:
        """The arm's recording of a demonstration of ``label``.

        Raises
        ------
        KeyError
            If the robot has nothing to demonstrate under ``label``.
        RuntimeError
            If the robot cannot be reached, or it stopped or fell silent meanwhile.
        """
        loop = self.bus._loop
        if loop is None or not loop.is_running():
            raise RuntimeError("the bus is not running")
        result = asyncio.run_coroutine_threadsafe(self._record(label), loop).result()
        if result.status != "succeeded":
            if result.message.startswith("KeyError: "):
                raise KeyError(result.message.removeprefix("KeyError: "))
            raise RuntimeError(f"the demonstration ended: {result.status} ({result.message})")
        demonstration = Demonstration.from_dict(result.details["demonstration"])
        log.info("recorded %r on the robot's arm: %r", label, demonstration)
        return demonstration

    async def _record(self, label: str) -> ActionResult:
        try:
            handle = await self.client.send(TeachGoal(goal_id=new_goal_id(), label=label))
        except ServiceError as exc:
            raise RuntimeError(f"the robot cannot be taught: {exc}") from exc
        return await handle.result()


def _call(bus: Bus, service: str, request: Message, timeout: float) -> Message:
    """Call ``service`` on ``bus`` from a worker thread; blocks until the answer."""
    loop = bus._loop
    if loop is None or not loop.is_running():
        raise RuntimeError("the bus is not running")
    if _on(loop):
        raise RuntimeError(f"{service} blocks: call it from a worker thread, not the bus's loop")
    future = asyncio.run_coroutine_threadsafe(bus.call(service, request, timeout=timeout), loop)
    try:
        reply: Message = future.result(timeout + 5)
    except (ServiceError, TimeoutError) as exc:
        raise RuntimeError(f"the robot's process cannot be reached: {exc}") from exc
    return reply


def _on(loop: asyncio.AbstractEventLoop) -> bool:
    """Whether this thread is running ``loop``."""
    try:
        return asyncio.get_running_loop() is loop
    except RuntimeError:
        return False


def _log_failed_stop(future) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.error("the stop request did not reach the robot: %s", future.exception())
