"""Actions on the bus: long-running work as goal, feedback, result and cancel (the ROS model).

An action ``A`` is two services and two topics, so it crosses processes on any transport:

======================  ===================================  =================
name                    carries                              direction
======================  ===================================  =================
``A/goal`` (service)    the goal -> :class:`GoalResponse`    client -> server
``A/cancel`` (service)  :class:`CancelGoal` -> GoalResponse  client -> server
``A/feedback`` (topic)  :class:`ActionFeedback`              server -> clients
``A/result`` (topic)    :class:`ActionResult`                server -> clients
======================  ===================================  =================

The goal is a :class:`~apprentice.messages.Message` of the action's own type with a ``goal_id``
field. The server accepts or refuses a goal at once and works on it in a thread of its own;
while it works it publishes feedback at least every ``feedback_period_s`` (a heartbeat: a client
that hears nothing for ``lost_after_s`` takes the goal as lost, so a server whose process died
does not leave it waiting for ever). The result ends the goal: ``succeeded``, ``aborted`` (the
work failed), ``canceled`` or, on the client's side only, ``lost``.

:class:`ActionServer` serves an action with a function; :class:`ActionClient` sends goals and
returns a :class:`GoalHandle` to wait for the result, follow the feedback and cancel.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
import uuid
from collections.abc import Callable
from typing import Any, Literal

from pydantic import Field

from apprentice.bus import Bus, ServiceError, Unit
from apprentice.messages import Message, register_service, register_topic

__all__ = [
    "ActionClient",
    "ActionFeedback",
    "ActionResult",
    "ActionServer",
    "CancelGoal",
    "GoalContext",
    "GoalHandle",
    "GoalResponse",
    "declare_action",
    "new_goal_id",
]

log = logging.getLogger(__name__)


class GoalResponse(Message):
    """Whether the server accepted a goal (or a cancel request), with its reason if not."""

    goal_id: str
    accepted: bool
    message: str = ""


class CancelGoal(Message):
    """Request to cancel a running goal."""

    goal_id: str
    reason: str = "cancel requested"
    urgent: bool = True


class ActionFeedback(Message):
    """Progress of a goal, published while the server works on it.

    Attributes
    ----------
    goal_id : str
    progress : float
        Fraction done in [0, 1].
    state : str
        What the server is doing (``"executing"``, ``"planning"``, ...).
    stamp : float
        Wall-clock time of the feedback.
    """

    goal_id: str
    progress: float = Field(default=0.0, ge=0.0, le=1.0)
    state: str = ""
    stamp: float = Field(default_factory=time.time)


class ActionResult(Message):
    """The end of a goal.

    Attributes
    ----------
    goal_id : str
    status : {"succeeded", "aborted", "canceled", "lost"}
        ``lost`` is never sent: the client concludes it when the server falls silent.
    message : str
        Why, when it did not succeed.
    details : dict
        Figures of the work (an execution's summary, ...).
    """

    goal_id: str
    status: Literal["succeeded", "aborted", "canceled", "lost"]
    message: str = ""
    details: dict[str, Any] = Field(default_factory=dict)


def new_goal_id() -> str:
    """A fresh, unique goal id."""
    return uuid.uuid4().hex


def declare_action(name: str, goal_type: type[Message]) -> None:
    """Register the topics and services of action ``name`` with their message types."""
    if "goal_id" not in goal_type.model_fields:
        raise TypeError(f"the goal of action {name!r}, {goal_type.__name__}, has no goal_id field")
    register_service(f"{name}/goal", goal_type, GoalResponse)
    register_service(f"{name}/cancel", CancelGoal, GoalResponse)
    register_topic(f"{name}/feedback", ActionFeedback)
    register_topic(f"{name}/result", ActionResult)


# --------------------------------------------------------------------------- server


class GoalContext:
    """What the work function of an :class:`ActionServer` gets besides the goal.

    Attributes
    ----------
    goal_id : str
    cancelled : threading.Event
        Set when the client cancels; the work should end as soon as it can.
    """

    def __init__(self, goal_id: str) -> None:
        self.goal_id = goal_id
        self.cancelled = threading.Event()
        self.cancel_reason = ""
        self.progress = 0.0
        self.state = "accepted"

    def feedback(self, progress: float, state: str = "") -> None:
        """Report progress (published at the next feedback tick)."""
        self.progress = min(max(float(progress), 0.0), 1.0)
        if state:
            self.state = state


Work = Callable[[Any, GoalContext], ActionResult]
"""The work of an action: ``work(goal, context) -> ActionResult``, run in a worker thread."""


class ActionServer(Unit):
    """Serves action ``name``: one goal at a time, each in a thread of its own.

    Parameters
    ----------
    bus : Bus
    name : str
        The action (``"robot/execute"``); its topics and services are registered here.
    goal_type : type of Message
        The goal's message type (with a ``goal_id`` field).
    work : callable
        ``work(goal, context) -> ActionResult``; an exception it raises aborts the goal.
    on_cancel : callable, optional
        Called with the reason when a goal is cancelled (to stop a robot at once), besides
        setting ``context.cancelled``.
    poll : callable, optional
        Called with the context before each feedback message, to refresh its progress from the
        work (a robot controller's status, say).
    feedback_period_s : float
        Longest interval between two feedback messages while a goal runs, s.
    """

    def __init__(
        self,
        bus: Bus,
        name: str,
        goal_type: type[Message],
        work: Work,
        *,
        on_cancel: Callable[[str], None] | None = None,
        poll: Callable[[GoalContext], None] | None = None,
        feedback_period_s: float = 0.1,
    ) -> None:
        super().__init__(bus, name=f"action:{name}")
        declare_action(name, goal_type)
        self.action = name
        self.work = work
        self.on_cancel = on_cancel
        self.poll = poll
        self.feedback_period_s = float(feedback_period_s)
        self._lock = threading.Lock()
        self._current: GoalContext | None = None

    async def on_start(self) -> None:
        self.advertise(f"{self.action}/goal", self._on_goal)
        self.advertise(f"{self.action}/cancel", self._on_cancel)

    def _on_goal(self, goal: Message) -> GoalResponse:
        goal_id = goal.goal_id
        with self._lock:
            if self._current is not None:
                return GoalResponse(
                    goal_id=goal_id, accepted=False, message="another goal is running"
                )
            context = self._current = GoalContext(goal_id)
        threading.Thread(
            target=self._run, args=(goal, context), name=f"{self.name}:{goal_id[:8]}", daemon=True
        ).start()
        return GoalResponse(goal_id=goal_id, accepted=True)

    def _on_cancel(self, request: CancelGoal) -> GoalResponse:
        with self._lock:
            context = self._current
        if context is None or context.goal_id != request.goal_id:
            return GoalResponse(goal_id=request.goal_id, accepted=False, message="no such goal")
        context.cancel_reason = request.reason
        context.cancelled.set()
        if self.on_cancel is not None:
            self.on_cancel(request.reason)
        return GoalResponse(goal_id=request.goal_id, accepted=True)

    def _run(self, goal: Message, context: GoalContext) -> None:
        halt = threading.Event()
        beat = threading.Thread(target=self._beat, args=(context, halt), daemon=True)
        beat.start()
        try:
            result = self.work(goal, context)
        except Exception as exc:
            self.log.exception("goal %s failed", context.goal_id)
            result = ActionResult(goal_id=context.goal_id, status="aborted", message=str(exc))
        finally:
            halt.set()
            beat.join()
            with self._lock:
                self._current = None
        self.bus.publish(f"{self.action}/result", result)

    def _beat(self, context: GoalContext, halt: threading.Event) -> None:
        while True:
            if self.poll is not None:
                try:
                    self.poll(context)
                except Exception:
                    self.log.exception("polling the progress of goal %s failed", context.goal_id)
            self.bus.publish(
                f"{self.action}/feedback",
                ActionFeedback(
                    goal_id=context.goal_id, progress=context.progress, state=context.state
                ),
            )
            if halt.wait(self.feedback_period_s):
                return


# --------------------------------------------------------------------------- client


class GoalHandle:
    """A goal sent by an :class:`ActionClient`: its feedback, its result, its cancellation."""

    def __init__(self, client: ActionClient, goal_id: str) -> None:
        self.client = client
        self.goal_id = goal_id
        self.feedback: ActionFeedback | None = None
        self.on_feedback: Callable[[ActionFeedback], None] | None = None
        self._result: asyncio.Future = asyncio.get_running_loop().create_future()
        self._heard = time.monotonic()

    @property
    def done(self) -> bool:
        """True once the result is known."""
        return self._result.done()

    def _hear(self, feedback: ActionFeedback) -> None:
        self._heard = time.monotonic()
        self.feedback = feedback
        if self.on_feedback is not None:
            self.on_feedback(feedback)

    def _finish(self, result: ActionResult) -> None:
        if not self._result.done():
            self._result.set_result(result)

    async def result(self) -> ActionResult:
        """Wait for the result; ``lost`` if the server is silent for ``lost_after_s``."""
        lost_after = self.client.lost_after_s
        while True:
            try:
                return await asyncio.wait_for(asyncio.shield(self._result), lost_after / 4)
            except TimeoutError:
                silent = time.monotonic() - self._heard
                if silent > lost_after:
                    self._finish(
                        ActionResult(
                            goal_id=self.goal_id,
                            status="lost",
                            message=f"no word from the action server for {silent:.1f} s",
                        )
                    )

    async def cancel(self, reason: str = "cancel requested") -> bool:
        """Ask the server to cancel the goal; whether it accepted."""
        try:
            response = await self.client.bus.call(
                f"{self.client.action}/cancel",
                CancelGoal(goal_id=self.goal_id, reason=reason),
                timeout=self.client.lost_after_s,
            )
        except (ServiceError, TimeoutError) as exc:
            log.warning("cancelling goal %s failed: %s", self.goal_id, exc)
            return False
        return response.accepted


class ActionClient(Unit):
    """Sends goals to action ``name`` and follows them.

    Parameters
    ----------
    bus : Bus
    name : str
    goal_type : type of Message
    lost_after_s : float
        Silence of the server after which a running goal is taken as lost, s.
    """

    def __init__(
        self, bus: Bus, name: str, goal_type: type[Message], *, lost_after_s: float = 1.0
    ) -> None:
        super().__init__(bus, name=f"client:{name}")
        declare_action(name, goal_type)
        self.action = name
        self.lost_after_s = float(lost_after_s)
        self._handles: dict[str, GoalHandle] = {}

    async def on_start(self) -> None:
        self.subscribe(f"{self.action}/feedback", self._on_feedback)
        self.subscribe(f"{self.action}/result", self._on_result)

    def _on_feedback(self, feedback: ActionFeedback) -> None:
        handle = self._handles.get(feedback.goal_id)
        if handle is not None:
            handle._hear(feedback)

    def _on_result(self, result: ActionResult) -> None:
        handle = self._handles.pop(result.goal_id, None)
        if handle is not None:
            handle._finish(result)

    async def send(self, goal: Message) -> GoalHandle:
        """Send ``goal``; the handle of the accepted goal.

        Raises
        ------
        ServiceError
            If no server answers or it refuses the goal (the reason is in the message).
        """
        handle = GoalHandle(self, goal.goal_id)
        self._handles[goal.goal_id] = handle
        try:
            response = await self.bus.call(
                f"{self.action}/goal", goal, timeout=max(self.lost_after_s, 5.0)
            )
        except (ServiceError, TimeoutError) as exc:
            self._handles.pop(goal.goal_id, None)
            raise ServiceError(f"{self.action}: the goal was not delivered: {exc}") from exc
        if not response.accepted:
            self._handles.pop(goal.goal_id, None)
            raise ServiceError(f"{self.action}: the goal was refused: {response.message}")
        return handle
