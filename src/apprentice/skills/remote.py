"""The skill server reached over the bus: the dialogue in one process, the skills in another.

:class:`SkillService` serves a :class:`~apprentice.skills.server.SkillServer`'s methods on
:data:`SKILL_CALL`; :class:`RemoteSkills`, in the dialogue's process, offers the same methods
and makes each one a call of that service, so the dialogue manager drives it unchanged. The
skill server's events already travel on the bus (``topics.SKILL_EVENTS``), and a skill's
outcome is read back by :meth:`RemoteSkills.last_outcome` when its event arrives, as in one
process.

Only the methods named in :data:`METHODS` can be called. Arguments and results cross as JSON:
messages (task parameters, validation reports, recommendations) with their schema, a
:class:`~apprentice.robot.demonstration.Demonstration` as its arrays, a
:class:`~apprentice.skills.server.SkillOutcome` as its fields; anything else must be plain JSON.
A long skill (a teaching, an execution) blocks the caller's worker thread for as long as it
runs, as it does in one process; stop is a call of its own, answered at once.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from apprentice.bus import Bus, ServiceError, Unit
from apprentice.messages import (
    Message,
    Recommendation,
    TaskParameters,
    ValidationReport,
    register_service,
)
from apprentice.robot.demonstration import Demonstration
from apprentice.skills.server import SkillOutcome, SkillServer

__all__ = [
    "METHODS",
    "SKILL_CALL",
    "RemoteSkills",
    "SkillCall",
    "SkillReply",
    "SkillService",
    "Skills",
]

log = logging.getLogger(__name__)

SKILL_CALL = "skills/call"
"""One method of the skill server, called from another process."""

#: the skill server's methods other processes may call
METHODS = frozenset(
    {
        "adapt",
        "count_learned",
        "derive",
        "execute",
        "figurines",
        "glue_level_ml",
        "glue_points",
        "is_learned",
        "last_outcome",
        "learned_tasks",
        "load",
        "recommend",
        "record",
        "status",
        "stop",
        "stops",
        "teach",
        "validate",
    }
)

#: the messages an argument or a result may be, by schema name
_MESSAGES: dict[str, type[Message]] = {
    t.schema_name(): t for t in (TaskParameters, ValidationReport, Recommendation)
}


class SkillCall(Message):
    """Request on :data:`SKILL_CALL`: a method of :data:`METHODS` and its encoded arguments."""

    method: str
    args: list[Any] = Field(default_factory=list)
    urgent: bool = False


class SkillReply(Message):
    """Reply on :data:`SKILL_CALL`: the encoded result, or why the call failed."""

    result: Any = None
    error: str = ""


register_service(SKILL_CALL, SkillCall, SkillReply)


def encode(value: Any) -> Any:
    """``value`` as JSON-friendly data that :func:`decode` turns back into it."""
    if isinstance(value, Message):
        return {"$message": value.schema_name(), "data": value.model_dump(mode="json")}
    if isinstance(value, Demonstration):
        return {"$demonstration": value.to_dict()}
    if isinstance(value, SkillOutcome):
        return {
            "$outcome": {
                "ok": value.ok,
                "skill": value.skill,
                "task": value.task,
                "message": value.message,
                "report": encode(value.report),
                "details": encode(value.details),
            }
        }
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [encode(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def decode(data: Any) -> Any:
    """The value :func:`encode` made ``data`` of.

    Raises
    ------
    ValueError
        If ``data`` names a message type that may not cross, or a field is bad.
    """
    if isinstance(data, list):
        return [decode(v) for v in data]
    if not isinstance(data, dict):
        return data
    if "$message" in data:
        kind = _MESSAGES.get(str(data["$message"]))
        if kind is None:
            raise ValueError(f"a {data['$message']!r} does not cross to the skill server")
        return kind.model_validate(data["data"])
    if "$demonstration" in data:
        return Demonstration.from_dict(data["$demonstration"])
    if "$outcome" in data:
        o = data["$outcome"]
        return SkillOutcome(
            ok=bool(o["ok"]),
            skill=str(o["skill"]),
            task=o.get("task"),
            message=str(o.get("message", "")),
            report=decode(o.get("report")),
            details=decode(o.get("details") or {}),
        )
    return {k: decode(v) for k, v in data.items()}


class SkillService(Unit):
    """Serves a skill server's :data:`METHODS` on :data:`SKILL_CALL`.

    Each call runs in a worker thread (a teaching or an execution lasts as long as the robot
    works), so the bus goes on meanwhile and a stop is answered while an execution runs. A call
    that fails -- an unknown method, bad arguments, an exception of the skill server -- is a
    reply with ``error`` set, never a failure of the unit.

    Parameters
    ----------
    bus : Bus
    skills : SkillServer
    """

    def __init__(self, bus: Bus, skills: SkillServer, name: str = "skill-service") -> None:
        super().__init__(bus, name=name)
        self.skills = skills

    async def on_start(self) -> None:
        self.advertise(SKILL_CALL, self.answer)

    async def answer(self, request: SkillCall) -> SkillReply:
        """Call the method the request names; its encoded result."""
        if request.method not in METHODS:
            return SkillReply(error=f"the skill server has no method {request.method!r}")
        try:
            args = decode(request.args)
            result = await self.to_thread(self._call, request.method, args)
            return SkillReply(result=encode(result))
        except (ValueError, KeyError, TypeError, RuntimeError, OSError) as exc:
            log.warning("skills/call %s failed: %s", request.method, exc)
            return SkillReply(error=f"{type(exc).__name__}: {exc}")

    def _call(self, method: str, args: list[Any]) -> Any:
        attribute = getattr(self.skills, method)
        return attribute(*args) if callable(attribute) else attribute


class RemoteSkills:
    """The skill server of another process, with the methods the dialogue uses.

    Parameters
    ----------
    bus : Bus
        The dialogue's bus (the skill server's events arrive on it).
    connect : sequence of str
        Zenoh endpoints of the system.
    timeout : float
        How long to wait for the skill server to appear, s.
    call_timeout : float
        Longest a call may take, a whole execution included, s.

    Raises
    ------
    TimeoutError
        If no process serves the skills within ``timeout``.

    Notes
    -----
    Methods block until the answer, from any thread (their own Zenoh session runs on a thread
    of its own, :class:`~apprentice.zenoh_transport.BlockingClient`). Call :meth:`close` at the
    end.
    """

    def __init__(
        self,
        bus: Bus,
        connect: Sequence[str],
        *,
        timeout: float = 60.0,
        call_timeout: float = 600.0,
    ) -> None:
        from apprentice.zenoh_transport import BlockingClient

        self.bus = bus
        self._client = BlockingClient(connect, "skills-client", call_timeout)
        try:
            self._client.wait_for_service(SKILL_CALL, timeout)
        except BaseException:
            self._client.close()
            raise

    def _call(self, method: str, *args: Any) -> Any:
        request = SkillCall(method=method, args=encode(list(args)), urgent=method == "stop")
        try:
            reply = self._client.call(SKILL_CALL, request)
        except (ServiceError, TimeoutError) as exc:
            raise RuntimeError(f"the skill server cannot be reached: {exc}") from exc
        if reply.error:
            kind, _, message = reply.error.partition(": ")
            raise (KeyError if kind == "KeyError" else RuntimeError)(message or reply.error)
        return decode(reply.result)

    def close(self) -> None:
        """Close the connection."""
        self._client.close()

    # -- the knowledge the dialogue asks for
    def last_outcome(self, skill: str) -> SkillOutcome | None:
        """See :meth:`SkillServer.last_outcome`."""
        outcome: SkillOutcome | None = self._call("last_outcome", skill)
        return outcome

    def validate(self, params: TaskParameters, complete: bool = True) -> ValidationReport:
        """See :meth:`SkillServer.validate`."""
        report: ValidationReport = self._call("validate", params, complete)
        return report

    def recommend(self, glue_type: str, figurine: str | None = None) -> list[Recommendation]:
        """See :meth:`SkillServer.recommend`."""
        found: list[Recommendation] = self._call("recommend", glue_type, figurine)
        return found

    def figurines(self) -> dict[str, list[str]]:
        """See :meth:`SkillServer.figurines`."""
        known: dict[str, list[str]] = self._call("figurines")
        return known

    def glue_level_ml(self) -> float:
        """See :meth:`SkillServer.glue_level_ml`."""
        return float(self._call("glue_level_ml"))

    def glue_points(self, params: TaskParameters) -> int | None:
        """See :meth:`SkillServer.glue_points`."""
        points = self._call("glue_points", params)
        return None if points is None else int(points)

    def learned_tasks(self, limit: int | None = None) -> list[str]:
        """See :meth:`SkillServer.learned_tasks`."""
        return [str(t) for t in self._call("learned_tasks", limit)]

    def is_learned(self, task: str) -> bool:
        """See :meth:`SkillServer.is_learned`."""
        return bool(self._call("is_learned", task))

    def count_learned(self) -> int:
        """See :meth:`SkillServer.count_learned`."""
        return int(self._call("count_learned"))

    @property
    def stops(self) -> int:
        """See :attr:`SkillServer.stops`."""
        return int(self._call("stops"))

    def status(self) -> dict[str, Any]:
        """See :meth:`SkillServer.status`."""
        status: dict[str, Any] = self._call("status")
        return status

    # -- the skills
    def record(self, label: str) -> SkillOutcome:
        """See :meth:`SkillServer.record`."""
        return self._outcome("record", label)

    def teach(
        self, task: str, demonstration: Demonstration, params: TaskParameters | None = None
    ) -> SkillOutcome:
        """See :meth:`SkillServer.teach`."""
        return self._outcome("teach", task, demonstration, params)

    def adapt(self, task: str, partial: Demonstration) -> SkillOutcome:
        """See :meth:`SkillServer.adapt`."""
        return self._outcome("adapt", task, partial)

    def derive(self, task: str, source: str, params: TaskParameters) -> str:
        """See :meth:`SkillServer.derive`."""
        return str(self._call("derive", task, source, params))

    def load(self, task: str) -> SkillOutcome:
        """See :meth:`SkillServer.load`."""
        return self._outcome("load", task)

    def execute(
        self,
        task: str,
        params: TaskParameters,
        stops_seen: int | None = None,
        start_phase: float = 0.0,
    ) -> SkillOutcome:
        """See :meth:`SkillServer.execute`."""
        return self._outcome("execute", task, params, stops_seen, start_phase)

    def stop(self, reason: str = "operator request") -> SkillOutcome:
        """See :meth:`SkillServer.stop` (an urgent call)."""
        return self._outcome("stop", reason)

    def _outcome(self, method: str, *args: Any) -> SkillOutcome:
        outcome = self._call(method, *args)
        if not isinstance(outcome, SkillOutcome):
            raise RuntimeError(f"skills/call {method} answered {type(outcome).__name__}")
        return outcome


Skills = SkillServer | RemoteSkills
"""What the dialogue drives: the skill server in its process, or one in another."""
