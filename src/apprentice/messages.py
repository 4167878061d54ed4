"""Typed messages shared by the units of the apprentice, and the names of the topics carrying them.

Every message is a frozen pydantic model: it is immutable (so the in-process bus can hand the same
object to several subscribers safely), it validates its fields on construction (a bad value fails
where it is made, naming the field), and it serialises to JSON (:meth:`Message.to_json`) so that a
transport that crosses a process boundary (ROS, a socket) can carry it unchanged.

Topic and service names live here, in one place, together with the message type each one carries
(:data:`TOPIC_TYPES`, :data:`SERVICE_TYPES`). A module publishes on ``topics.ROBOT_STATE``,
never on a string literal of its own.

Parts that need their own message types (the NLU frame, for instance) define them as subclasses of
:class:`Message` in their own module and may register their topic with :func:`register_topic`.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "SERVICE_TYPES",
    "TOPIC_TYPES",
    "ActiveTask",
    "Alarm",
    "GlueType",
    "Message",
    "PartInfo",
    "Prompt",
    "Recommendation",
    "RobotState",
    "SkillEvent",
    "SkillEventKind",
    "StopRequest",
    "StopResponse",
    "TaskChanges",
    "TaskPage",
    "TaskParameters",
    "TaskQuery",
    "Utterance",
    "ValidationReport",
    "Violation",
    "WorkpieceInfo",
    "Workpieces",
    "register_service",
    "register_topic",
    "registered_type",
    "services",
    "topics",
]

GlueType = Literal["continuous", "point"]
#: what a :class:`SkillEvent` reports
SkillEventKind = Literal["started", "progress", "done", "failed", "stopped"]


class Message(BaseModel):
    """Base of every bus message: immutable, validated, JSON-serialisable.

    Subclasses may set ``urgent = True`` as a field; the bus delivers urgent messages before any
    other pending message of a subscription (see :class:`apprentice.bus.Priority`).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    def to_json(self) -> str:
        """The message as a JSON string (what a remote transport puts on the wire)."""
        return self.model_dump_json()

    @classmethod
    def from_json(cls, text: str | bytes) -> Message:
        """Parse a message of this type from :meth:`to_json` output.

        Raises
        ------
        pydantic.ValidationError
            If ``text`` is not valid JSON for this type (the error names the bad field).
        """
        return cls.model_validate_json(text)

    @classmethod
    def schema_name(cls) -> str:
        """The name of this type on the wire (``"apprentice.messages.RobotState"``)."""
        return f"{cls.__module__}.{cls.__qualname__}"


# --------------------------------------------------------------------------- task parameters


class TaskParameters(Message):
    """The parameters of one gluing task (filled by the dialogue, kept by the knowledge base).

    A field left ``None`` is not set yet (the dialogue manager asks for it); :meth:`missing` names
    those the robot needs before it can execute.

    Attributes
    ----------
    task : str or None
        Name of the task or learned skill (e.g. ``"glue_figurine_one"``).
    figurine : str or None
        Workpiece the task is done on: ``"figurine_one"`` (the bear) or ``"figurine_two"``.
    part : str or None
        Segment of the figurine to glue: ``"outline"``, ``"head"``, ``"body"``, ...
    speed_mm_s : float or None
        Tool speed along the path, mm/s (> 0).
    glue_type : {"continuous", "point"} or None
        A continuous bead or single dots.
    point_spacing_mm : float or None
        Distance between two dots in point mode, mm (> 0); ignored for continuous glue.
    """

    REQUIRED: ClassVar[tuple[str, ...]] = ("figurine", "part", "speed_mm_s", "glue_type")

    task: str | None = None
    figurine: str | None = None
    part: str | None = None
    speed_mm_s: float | None = Field(default=None, gt=0)
    glue_type: GlueType | None = None
    point_spacing_mm: float | None = Field(default=None, gt=0)

    def missing(self) -> list[str]:
        """Names of the fields needed for execution that are still unset.

        ``point_spacing_mm`` is needed only in point mode.
        """
        names = [n for n in self.REQUIRED if getattr(self, n) is None]
        if self.glue_type == "point" and self.point_spacing_mm is None:
            names.append("point_spacing_mm")
        return names

    def merged(self, other: TaskParameters) -> TaskParameters:
        """A copy with every field that ``other`` sets taking precedence (a correction)."""
        return self.model_copy(update=other.model_dump(exclude_none=True))


class ActiveTask(Message):
    """The task the cell is working on, with its parameters (the state publisher's beat).

    Attributes
    ----------
    stamp : float
        Wall-clock time of the beat, seconds since the epoch.
    seq : int
        Beat number, counting from 0 at the publisher's start.
    task : str or None
        Name of the active task (the last one taught, adapted, loaded or executed), if any.
    parameters : TaskParameters or None
        Its parameters as stored now (None if there is no active task or it was deleted).
    revision : int
        The knowledge base's write count the beat reflects (see :class:`TaskChanges`).
    """

    stamp: float
    seq: int = Field(ge=0)
    task: str | None = None
    parameters: TaskParameters | None = None
    revision: int = Field(default=0, ge=0)


class TaskChanges(Message):
    """The tasks written since the previous :class:`TaskChanges` (sent only when there are some).

    A subscriber that keeps a copy of the repertoire applies ``changed`` and ``deleted``; one that
    sees a gap in ``seq`` (or starts late) asks the ``knowledge/tasks`` service instead.

    Attributes
    ----------
    stamp : float
        Wall-clock time, seconds since the epoch.
    seq : int
        Counts the change messages from 0 at the publisher's start.
    changed : tuple of TaskParameters
        Tasks added or changed, sorted by name, as stored now.
    deleted : tuple of str
        Names of the tasks removed.
    revision : int
        The knowledge base's write count these changes bring the subscriber to.
    total : int
        How many tasks the knowledge base holds now.
    """

    stamp: float
    seq: int = Field(ge=0)
    changed: tuple[TaskParameters, ...] = ()
    deleted: tuple[str, ...] = ()
    revision: int = Field(default=0, ge=0)
    total: int = Field(default=0, ge=0)


class TaskQuery(Message):
    """A request to the ``knowledge/tasks`` service: one task by name, or a page of them.

    Attributes
    ----------
    name : str or None
        The task wanted; if given, the other fields are ignored.
    figurine : str or None
        Only tasks on this figurine (name or alias).
    offset : int
        Tasks to skip (sorted by name).
    limit : int
        At most this many tasks in the answer (1 to 1000).
    """

    name: str | None = None
    figurine: str | None = None
    offset: int = Field(default=0, ge=0)
    limit: int = Field(default=100, ge=1, le=1000)


class TaskPage(Message):
    """The answer of the ``knowledge/tasks`` service.

    Attributes
    ----------
    tasks : tuple of TaskParameters
        The task asked for (empty if there is none of that name) or the page.
    total : int
        How many tasks match (the figurine's, or all), whatever the page.
    """

    tasks: tuple[TaskParameters, ...] = ()
    total: int = Field(default=0, ge=0)


class PartInfo(Message):
    """A part of a workpiece: its name and the length of its gluing path (mm, if known)."""

    name: str
    path_length_mm: float | None = None


class WorkpieceInfo(Message):
    """One workpiece as the dialogue and the recogniser need it.

    Attributes
    ----------
    name : str
        Its identifier (``"figurine_one"``, ``"cat"``).
    label : str or None
        Its human-readable name.
    material : str or None
    aliases : tuple of str
        Other words the operator may call it by.
    parts : tuple of PartInfo
    """

    name: str
    label: str | None = None
    material: str | None = None
    aliases: tuple[str, ...] = ()
    parts: tuple[PartInfo, ...] = ()


class Workpieces(Message):
    """Every workpiece the knowledge base knows (sent at the start and when one changes)."""

    stamp: float
    workpieces: tuple[WorkpieceInfo, ...] = ()


class Violation(Message):
    """One broken rule found by validation, in a form the NLG can put into words.

    Attributes
    ----------
    code : str
        Stable identifier of the rule, e.g. ``"speed_out_of_range"``, ``"unknown_part"``,
        ``"tool_not_owned"``, ``"not_enough_glue"``.
    params : dict
        The values the sentence talks about (``{"speed_mm_s": 80, "max_mm_s": 50, ...}``).
    text : str
        A complete English sentence explaining the problem to the operator.
    path : str or None
        The parameter at fault (``"speed_mm_s"``), when there is one.
    """

    code: str
    params: dict[str, Any] = Field(default_factory=dict)
    text: str
    path: str | None = None


class ValidationReport(Message):
    """The outcome of validating a task's parameters: ``ok`` iff there is no violation."""

    ok: bool
    violations: tuple[Violation, ...] = ()


class Recommendation(Message):
    """A recommended value for one process parameter, as the knowledge base derives it.

    Attributes
    ----------
    parameter : str
        ``"speed_mm_s"`` or ``"point_spacing_mm"``.
    value : float
        The recommended value.
    unit : str
        ``"mm/s"`` or ``"mm"``.
    glue_type : {"continuous", "point"}
        The glue type the value is recommended for.
    material : str or None
        The workpiece material, when the recommendation depends on it.
    minimum, maximum : float or None
        The admissible range of the parameter for this glue type, when known.
    """

    parameter: str
    value: float
    unit: str
    glue_type: GlueType
    material: str | None = None
    minimum: float | None = None
    maximum: float | None = None


# --------------------------------------------------------------------------- robot and safety


class RobotState(Message):
    """The robot's state at one control cycle (published at 50 Hz by the robot side).

    Attributes
    ----------
    stamp : float
        Time of the sample, seconds (``time.monotonic()`` of the publisher).
    heartbeat : float
        Time the controller last proved alive, seconds on the same clock as ``stamp``. The
        watchdog compares it with its own clock, so both sides must share a clock (one process,
        or a synchronised one).
    joint_positions : tuple of float, shape (7,)
        Joint angles, rad.
    joint_velocities : tuple of float, shape (7,)
        Joint velocities, rad/s.
    tool_position : tuple of float, shape (3,)
        Glue-head tip position in the robot base frame, m.
    safety_break : bool
        True when a safety break (emergency stop, light curtain, ...) is open.
    glue_level_ml : float
        Glue left in the cartridge, ml.
    executing : bool
        True while a task is being executed.
    valve_open : bool
        True while the glue valve is open (glue is being laid at the tool).
    """

    stamp: float
    heartbeat: float
    joint_positions: tuple[float, ...]
    joint_velocities: tuple[float, ...]
    tool_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    safety_break: bool = False
    glue_level_ml: float = Field(default=0.0, ge=0)
    executing: bool = False
    valve_open: bool = False


class Alarm(Message):
    """A fault reported by a safety or health check.

    Attributes
    ----------
    source : str
        The unit that raised it (``"watchdog"``).
    kind : str
        What failed: ``"heartbeat"``, ``"joint_limit"``, ``"velocity_limit"``, ``"glue_supply"``,
        ``"safety_break"``, ...
    message : str
        An English sentence saying what happened.
    urgent : bool
        Urgent alarms pre-empt every other pending message of a subscription.
    stamp : float
        Wall-clock time the alarm was raised.
    details : dict
        Values behind the alarm (joint index, limit, measured value, ...).
    """

    source: str
    kind: str
    message: str
    urgent: bool = True
    stamp: float = Field(default_factory=time.time)
    details: dict[str, Any] = Field(default_factory=dict)


class StopRequest(Message):
    """Request on :data:`services.ROBOT_STOP`: stop the robot now."""

    reason: str
    source: str
    urgent: bool = True


class StopResponse(Message):
    """Answer to a :class:`StopRequest`: whether the robot is stopped."""

    stopped: bool
    message: str = ""


class SkillEvent(Message):
    """Progress of a skill (teach, adapt, execute, load ...) reported by the skill server.

    Attributes
    ----------
    skill : str
        ``"record"``, ``"teach"``, ``"adapt"``, ``"execute"``, ``"load"``, ``"stop"``.
    event : {"started", "progress", "done", "failed", "stopped"}
        What happened.
    task : str or None
        The task concerned.
    progress : float
        Fraction done in [0, 1].
    message : str
        Free text (an error's explanation, for instance).
    stamp : float
        Wall-clock time of the event.
    """

    skill: str
    event: SkillEventKind
    task: str | None = None
    progress: float = Field(default=0.0, ge=0.0, le=1.0)
    message: str = ""
    stamp: float = Field(default_factory=time.time)


# --------------------------------------------------------------------------- language in and out


class Utterance(Message):
    """What the operator said or typed (one n-best hypothesis or a typed line).

    Attributes
    ----------
    text : str
        The words.
    source : str
        ``"keyboard"``, ``"asr"``, ``"script"``, ``"gui"``.
    confidence : float
        Recogniser confidence in [0, 1] (1 for typed input).
    """

    text: str
    source: str = "keyboard"
    confidence: float = Field(default=1.0, ge=0.0, le=1.0)


class Prompt(Message):
    """A sentence the system says to the operator (NLG output, TTS input)."""

    text: str
    urgent: bool = False


# --------------------------------------------------------------------------- names


class topics:
    """Names of the bus topics. The message type of each is in :data:`TOPIC_TYPES`."""

    ROBOT_STATE = "robot/state"
    """:class:`RobotState` at the control rate (50 Hz), from the robot side."""
    ALARM = "safety/alarm"
    """:class:`Alarm` from the watchdog (urgent)."""
    SKILL_EVENTS = "skills/events"
    """:class:`SkillEvent` from the skill server."""
    ACTIVE_TASK = "knowledge/active_task"
    """:class:`ActiveTask` once a second, from the state publisher."""
    TASK_CHANGES = "knowledge/task_changes"
    """:class:`TaskChanges` on the beat after tasks were written, from the state publisher."""
    WORKPIECES = "knowledge/workpieces"
    """:class:`Workpieces` at the start and when a workpiece changes, from the state publisher
    (the NLU reloads its vocabulary from it)."""
    UTTERANCE = "operator/utterance"
    """:class:`Utterance` typed or recognised operator input."""
    PROMPT = "dialogue/prompt"
    """:class:`Prompt` sentences for the operator (to the chat window or the TTS)."""


class services:
    """Names of the bus services. Request and response types are in :data:`SERVICE_TYPES`."""

    ROBOT_STOP = "robot/stop"
    """:class:`StopRequest` -> :class:`StopResponse`, served by the robot controller."""
    TASKS = "knowledge/tasks"
    """:class:`TaskQuery` -> :class:`TaskPage`, served by the state publisher."""


#: topic name -> message type it carries
TOPIC_TYPES: dict[str, type[Message]] = {
    topics.ROBOT_STATE: RobotState,
    topics.ALARM: Alarm,
    topics.SKILL_EVENTS: SkillEvent,
    topics.ACTIVE_TASK: ActiveTask,
    topics.TASK_CHANGES: TaskChanges,
    topics.WORKPIECES: Workpieces,
    topics.UTTERANCE: Utterance,
    topics.PROMPT: Prompt,
}

#: service name -> (request type, response type)
SERVICE_TYPES: dict[str, tuple[type[Message], type[Message]]] = {
    services.ROBOT_STOP: (StopRequest, StopResponse),
    services.TASKS: (TaskQuery, TaskPage),
}


def registered_type(schema: str) -> type[Message] | None:
    """The message type of a registered topic or service whose :meth:`Message.schema_name` is
    ``schema``; None if no registered topic or service carries it."""
    for t in TOPIC_TYPES.values():
        if t.schema_name() == schema:
            return t
    for pair in SERVICE_TYPES.values():
        for t in pair:
            if t.schema_name() == schema:
                return t
    return None


def register_topic(name: str, message_type: type[Message]) -> None:
    """Declare the message type of a topic defined by another part (e.g. the NLU frame topic).

    Raises
    ------
    TypeError
        If ``message_type`` is not a :class:`Message` subclass.
    ValueError
        If ``name`` is already registered with a different type.
    """
    _register(TOPIC_TYPES, name, message_type, "topic")


def register_service(name: str, request_type: type[Message], response_type: type[Message]) -> None:
    """Declare the request and response types of a service defined by another part.

    Raises
    ------
    TypeError, ValueError
        As :func:`register_topic`.
    """
    for t in (request_type, response_type):
        if not (isinstance(t, type) and issubclass(t, Message)):
            raise TypeError(f"service {name!r}: {t!r} is not a Message subclass")
    _register(SERVICE_TYPES, name, (request_type, response_type), "service")


def _register(table: dict[str, Any], name: str, value: Any, what: str) -> None:
    if what == "topic" and not (isinstance(value, type) and issubclass(value, Message)):
        raise TypeError(f"topic {name!r}: {value!r} is not a Message subclass")
    if name in table and table[name] != value:
        raise ValueError(f"{what} {name!r} is already registered with {table[name]!r}")
    table[name] = value
