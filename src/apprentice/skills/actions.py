"""Skills as actions on the bus: execute a learned task with goal, feedback, result and cancel.

:class:`SkillActions` serves the action :data:`EXECUTE_SKILL` (see :mod:`apprentice.actions`)
for a :class:`~apprentice.skills.server.SkillServer`, so that any process of the system -- a
station, a ROS node, a script -- can run a learned task the way ROS runs long robot work: the
goal names the task and its parameters, the execution's progress streams as feedback, cancel
stops the robot (through the server's ``stop``, as the operator's stop does), and the result
says whether it succeeded, was cancelled or failed, with the execution's figures.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from apprentice.actions import ActionResult, ActionServer, Goal, GoalContext
from apprentice.messages import TaskParameters

if TYPE_CHECKING:
    from apprentice.bus import Bus
    from apprentice.skills.server import SkillServer

__all__ = ["EXECUTE_SKILL", "ExecuteSkillGoal", "SkillActions"]

EXECUTE_SKILL = "skills/execute"
"""The action executing a learned task: :class:`ExecuteSkillGoal` in."""


class ExecuteSkillGoal(Goal):
    """Goal of :data:`EXECUTE_SKILL`: execute the learned ``task`` with ``params``."""

    task: str
    params: TaskParameters


class SkillActions(ActionServer):
    """The skill server's executions as the action :data:`EXECUTE_SKILL`.

    Parameters
    ----------
    bus : Bus
    skills : SkillServer
    feedback_period_s : float
        Longest interval between two feedback messages, s.
    """

    def __init__(self, bus: Bus, skills: SkillServer, feedback_period_s: float = 0.1) -> None:
        super().__init__(
            bus,
            EXECUTE_SKILL,
            ExecuteSkillGoal,
            self._execute,
            on_cancel=self._cancel,
            poll=self._poll,
            feedback_period_s=feedback_period_s,
        )
        self.skills = skills

    def _cancel(self, reason: str) -> None:
        self.skills.stop(reason)

    def _execute(self, goal: ExecuteSkillGoal, context: GoalContext) -> ActionResult:
        stops = self.skills.stops
        if context.cancelled.is_set():
            return ActionResult(goal_id=goal.goal_id, status="canceled", message="cancelled")
        outcome = self.skills.execute(goal.task, goal.params, stops_seen=stops)
        details = {k: v for k, v in outcome.details.items() if k != "demonstration"}
        status: Literal["succeeded", "canceled", "aborted"]
        if outcome.ok:
            status = "succeeded"
        elif details.get("stopped"):
            status = "canceled"
        else:
            status = "aborted"
        return ActionResult(
            goal_id=goal.goal_id, status=status, message=outcome.message, details=details
        )

    def _poll(self, context: GoalContext) -> None:
        controller = self.skills.status()["controller"]
        context.feedback(float(controller.get("progress", 0.0)), str(controller.get("state", "")))
