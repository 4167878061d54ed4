"""The robot on the bus: robot state out at 50 Hz, the ``robot/stop`` service in.

:class:`RobotUnit` connects a :class:`~apprentice.robot.controller.LAPController` to a
:class:`~apprentice.bus.Bus`: the controller publishes every control cycle's
:class:`~apprentice.messages.RobotState` on ``robot/state`` while it moves the arm; between skills
and whenever no cycle has published for one period, a thread of the unit publishes the arm's
state on the same topic, so that the state stream -- the watchdog's heartbeat -- never pauses,
whatever the event loop or the skill is busy with (a real arm's controller streams its state the
same way, independently of the dialogue); and
``robot/stop`` requests reach the controller's per-cycle stop check; and Produce is served as the
action ``robot/execute`` (:mod:`apprentice.robot.remote`), so that a skill server in another
process can drive the arm: progress streams as feedback, a cancel stops the arm at its next
control cycle. Given a source of kinaesthetic demonstrations, the unit also serves them as the
action ``robot/teach`` (the operator's hand guides the compliant arm; the result is what the
arm measured), and Learn and Adapt as the services ``robot/learn`` and ``robot/adapt``: the
models are learned here, beside the arm, and kept in ``models_dir`` with their demonstrations,
so a skill server or a dialogue that dies takes nothing learned with it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import dmpplus
from apprentice.actions import ActionResult, ActionServer, GoalContext
from apprentice.bus import Bus, Unit
from apprentice.messages import services, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.remote import (
    ADAPT_SERVICE,
    EXECUTE_ACTION,
    LEARN_SERVICE,
    TEACH_ACTION,
    AdaptRequest,
    ExecuteGoal,
    LearnReply,
    LearnRequest,
    TeachGoal,
)
from apprentice.robot.task_model import TaskModel
from dmpplus.serialization import from_dict, to_dict

__all__ = ["RobotUnit"]


class RobotUnit(Unit):
    """Bus unit of the robot side.

    Parameters
    ----------
    bus : Bus
    controller : LAPController
        Its ``publish`` is set to publish on ``robot/state``.
    idle_period_s : float
        Period of the resting-state publication, s.
    record : callable, optional
        ``record(label) -> Demonstration``: a kinaesthetic demonstration on this arm
        (:meth:`~apprentice.robot.kinaesthetic.KinaestheticDemonstrations.record`); with it the
        unit serves ``robot/teach``, ``robot/learn`` and ``robot/adapt``.
    models_dir : path-like, optional
        Where the models learned here and their demonstrations are kept.
    """

    def __init__(
        self,
        bus: Bus,
        controller: LAPController,
        idle_period_s: float = 0.02,
        name: str = "robot",
        *,
        record: Callable[[str], Demonstration] | None = None,
        models_dir: str | Path | None = None,
    ) -> None:
        super().__init__(bus, name=name)
        if not idle_period_s > 0:
            raise ValueError(f"idle_period_s must be > 0, got {idle_period_s!r}")
        self.controller = controller
        self.idle_period_s = float(idle_period_s)
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self.execute_server = ActionServer(
            bus,
            EXECUTE_ACTION,
            ExecuteGoal,
            self._execute,
            on_cancel=controller.stop,
            poll=self._poll,
        )
        self.record = record
        self.models_dir = Path(models_dir) if models_dir is not None else None
        self.teach_server = (
            None
            if record is None
            else ActionServer(
                bus,
                TEACH_ACTION,
                TeachGoal,
                self._teach,
                on_cancel=controller.stop,
                poll=self._poll,
            )
        )

    async def on_start(self) -> None:
        self.controller.publish = lambda state: self.bus.publish(topics.ROBOT_STATE, state)
        self.advertise(services.ROBOT_STOP, self.controller.handle_stop)
        self._halt.clear()
        self._thread = threading.Thread(target=self._stream, name=f"{self.name}-state", daemon=True)
        self._thread.start()
        await self.execute_server.start()
        self.advertise(LEARN_SERVICE, self._learn)
        self.advertise(ADAPT_SERVICE, self._adapt)
        if self.teach_server is not None:
            await self.teach_server.start()

    def _teach(self, goal: TeachGoal, context: GoalContext) -> ActionResult:
        """Record a kinaesthetic demonstration of the goal's label (the action's work)."""
        assert self.record is not None
        try:
            demonstration = self.record(goal.label)
        except KeyError as exc:
            message = exc.args[0] if exc.args else str(exc)
            return ActionResult(
                goal_id=goal.goal_id, status="aborted", message=f"KeyError: {message}"
            )
        self._keep(demonstration.label or goal.label, demonstration=demonstration)
        self.log.info("taught %r by hand: %r", goal.label, demonstration)
        return ActionResult(
            goal_id=goal.goal_id,
            status="succeeded",
            details={"demonstration": demonstration.to_dict()},
        )

    async def _learn(self, request: LearnRequest) -> LearnReply:
        try:
            demonstration = Demonstration.from_dict(request.demonstration)
            model = await self.to_thread(self.controller.learn, demonstration, request.phi)
        except ValueError as exc:
            return LearnReply(error=str(exc))
        path = self._keep(demonstration.label, model=model)
        self.log.info(
            "learned %r: %d kernels, kept in %s", demonstration.label, model.n_kernels_, path
        )
        return LearnReply(model=to_dict(model), path=str(path or ""))

    async def _adapt(self, request: AdaptRequest) -> LearnReply:
        try:
            learned = from_dict(request.model, source="the request's model")
            if not isinstance(learned, dmpplus.DMPPlus | dmpplus.CartesianDMPPlus):
                raise ValueError(f"the model must be a task model, got {type(learned).__name__}")
            partial = Demonstration.from_dict(request.demonstration)
            model = await self.to_thread(self.controller.adapt, learned, partial)
        except ValueError as exc:
            return LearnReply(error=str(exc))
        path = self._keep(partial.label, model=model)
        self.log.info("adapted %r: %d kernels, kept in %s", partial.label, model.n_kernels_, path)
        return LearnReply(model=to_dict(model), path=str(path or ""))

    def _keep(
        self,
        label: str,
        model: TaskModel | None = None,
        demonstration: Demonstration | None = None,
    ) -> Path | None:
        """Write a model or a demonstration into :attr:`models_dir` (atomically); its path."""
        if self.models_dir is None:
            return None
        self.models_dir.mkdir(parents=True, exist_ok=True)
        stem = (label or "demonstration").replace("/", "-")
        stamp = f"{time.strftime('%Y%m%dT%H%M%S')}.{time.monotonic_ns() % 10**6:06d}"
        if model is not None:
            path = self.models_dir / f"{stem}.{stamp}.json"
            model.save(path)
            return path
        assert demonstration is not None
        return demonstration.save_csv(self.models_dir / f"{stem}.{stamp}.demo.csv")

    def _execute(self, goal: ExecuteGoal, context: GoalContext) -> ActionResult:
        """Produce the goal's model with its parameters (the action's work, in its thread)."""
        model = from_dict(goal.model, source="the goal's model")
        if not isinstance(model, dmpplus.DMPPlus | dmpplus.CartesianDMPPlus):
            raise ValueError(f"the goal's model must be a DMP+, got a {type(model).__name__}")
        if context.cancelled.is_set():
            return ActionResult(goal_id=goal.goal_id, status="canceled", message="cancelled")
        result = self.controller.produce(model, goal.params, goal.start_phase)
        summary = result.summary()
        if result.completed:
            return ActionResult(goal_id=goal.goal_id, status="succeeded", details=summary)
        stopped = result.fault is not None and result.fault.kind == "stop_request"
        return ActionResult(
            goal_id=goal.goal_id,
            status="canceled" if stopped else "aborted",
            message=result.fault.message if result.fault else "",
            details=summary,
        )

    @property
    def failed(self) -> str | None:
        """Why the unit fails: its own (see :class:`Unit`), or a dead state-stream thread."""
        if self._running and self._thread is not None and not self._thread.is_alive():
            return "the robot's state stream has ended"
        return self._failure

    @failed.setter
    def failed(self, value: str | None) -> None:
        self._failure = value

    def _poll(self, context: GoalContext) -> None:
        status = self.controller.status()
        context.feedback(status.progress, status.state)

    def _stream(self) -> None:
        while not self._halt.wait(self.idle_period_s):
            try:
                self.controller.publish_idle_state(self.idle_period_s)
            except Exception:  # a bad state must not end the stream
                self.log.exception("publishing the resting state failed")

    async def on_stop(self) -> None:
        if self.teach_server is not None:
            await self.teach_server.stop()
        await self.execute_server.stop()
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        self.controller.publish = None
