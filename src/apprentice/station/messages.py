"""The station's own bus topics: live telemetry, learned paths, logs, the system's state, the
operator's hand and the robot's voice. Registered on import, like every part's topics."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from apprentice.messages import Message, register_topic

__all__ = [
    "HAND",
    "LOG",
    "PATHS",
    "STATUS",
    "TELEMETRY",
    "VOICE",
    "HandTarget",
    "LogRecord",
    "Paths",
    "StationStatus",
    "Telemetry",
    "Voice",
]

TELEMETRY = "station/telemetry"
PATHS = "station/paths"
LOG = "station/log"
STATUS = "station/status"
HAND = "station/hand"
VOICE = "station/voice"


class Telemetry(Message):
    """The tool at one instant, for the live graphs (published at the camera's pace).

    Attributes
    ----------
    stamp : float
        Seconds since the station started.
    tool_mm : tuple of float, shape (3,)
        Nozzle tip in the workpiece frame, mm.
    speed_mm_s : float
        Tool speed, mm/s (finite difference of the measured tip over the last states).
    set_speed_mm_s : float or None
        The speed the task asks for, when one is set.
    glue_used_ml : float
        Glue used since the station started, ml.
    mode : str
        ``"idle"``, ``"executing"``, ``"teaching"``, ``"stopped"`` or ``"fault"``.
    progress : float
        Fraction of the current execution done.
    valve_open : bool
        Whether the glue valve was open at the last state: the tool lays glue (the page draws
        its path as glue only then, not the approach to the path's start).
    """

    stamp: float
    tool_mm: tuple[float, float, float]
    speed_mm_s: float
    set_speed_mm_s: float | None = None
    glue_used_ml: float = 0.0
    mode: str = "idle"
    progress: float = 0.0
    valve_open: bool = False


class Paths(Message):
    """The learned path of the loaded task, and after a re-teach the old one beside it.

    Attributes
    ----------
    task : str or None
    learned : list of (float, float)
        The model's rollout on the workpiece, mm (at most a few hundred points).
    previous : list of (float, float)
        The path before the last re-teach (empty if there was none).
    relearned : (int, int) or None
        Index range [a, b) of ``learned`` that the re-teach replaced.
    n_kernels : int
    """

    task: str | None = None
    learned: list[tuple[float, float]] = Field(default_factory=list)
    previous: list[tuple[float, float]] = Field(default_factory=list)
    relearned: tuple[int, int] | None = None
    n_kernels: int = 0


class LogRecord(Message):
    """One log record of a unit (logger name, level, text)."""

    stamp: float
    logger: str
    level: str
    text: str


class StationStatus(Message):
    """The system at one instant, once a second, for the control page.

    Attributes
    ----------
    units : list of dict
        ``{"name", "state": "running"|"stopped"|"failed", "parameters": [...]}``.
    topics : dict of str to float
        Bus topic -> messages per second over the last period.
    dialogue_state : str
    task : dict
        The dialogue's current task parameters.
    advice : list of str
        The knowledge base's validation of the task and its recommendations, as sentences.
    """

    units: list[dict[str, Any]] = Field(default_factory=list)
    topics: dict[str, float] = Field(default_factory=dict)
    dialogue_state: str = ""
    task: dict[str, Any] = Field(default_factory=dict)
    advice: list[str] = Field(default_factory=list)


class HandTarget(Message):
    """Where the operator's hand pulls the glue head (a pointer dragged over the workpiece view).

    Attributes
    ----------
    x_mm, y_mm : float
        Target on the workpiece, mm.
    active : bool
        False when the operator lets go.
    """

    x_mm: float = Field(ge=-400, le=400)
    y_mm: float = Field(ge=-400, le=400)
    active: bool = True


class Voice(Message):
    """A sentence of the robot synthesised for the browser: ``url`` serves its WAV."""

    text: str
    url: str


register_topic(TELEMETRY, Telemetry)
register_topic(PATHS, Paths)
register_topic(LOG, LogRecord)
register_topic(STATUS, StationStatus)
register_topic(HAND, HandTarget)
register_topic(VOICE, Voice)
