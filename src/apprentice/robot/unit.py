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
control cycle.
"""

from __future__ import annotations

import threading

import dmpplus
from apprentice.actions import ActionResult, ActionServer, GoalContext
from apprentice.bus import Bus, Unit
from apprentice.messages import services, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.remote import EXECUTE_ACTION, ExecuteGoal
from dmpplus.serialization import from_dict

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
    """

    def __init__(
        self, bus: Bus, controller: LAPController, idle_period_s: float = 0.02, name: str = "robot"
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

    async def on_start(self) -> None:
        self.controller.publish = lambda state: self.bus.publish(topics.ROBOT_STATE, state)
        self.advertise(services.ROBOT_STOP, self.controller.handle_stop)
        self._halt.clear()
        self._thread = threading.Thread(target=self._stream, name=f"{self.name}-state", daemon=True)
        self._thread.start()
        await self.execute_server.start()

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
        await self.execute_server.stop()
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        self.controller.publish = None
