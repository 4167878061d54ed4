"""The control interface's side of the system: units, their parameters, logs and topic rates.

* :class:`Parameter`: one live-editable configuration value of a unit, with its type, range
  and a setter that applies it at once; :meth:`Parameter.parse` refuses a bad value with one
  sentence naming the parameter and why.
* :class:`LogRelay`: a logging handler that puts every record of the apprentice's loggers on
  ``station/log`` (and keeps the last ones for a page that connects later).
* :class:`ControlUnit`: counts the messages of every bus topic and publishes, once a second,
  ``station/status``: each unit with its state and parameters, the topics' message rates, the
  dialogue's state and task. A unit is *failed* when it says so (its ``failed``: a dead task, a
  periodic callback that raises, the camera's renderer that cannot start, the robot's dead
  state thread) or when the topic that is its heartbeat has been silent too long (the robot's
  ``robot/state``, for instance); *stopped* when it is not running; *running* otherwise.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from apprentice.bus import Bus, Unit
from apprentice.messages import TOPIC_TYPES
from apprentice.station.messages import LOG, STATUS, LogRecord, StationStatus

__all__ = ["ControlUnit", "LogRelay", "Parameter", "ParameterError"]


class ParameterError(ValueError):
    """A value refused for a parameter (the message says which and why)."""


@dataclass
class Parameter:
    """A configuration value of a unit that the control page may change live.

    Attributes
    ----------
    unit, name : str
    kind : {"float", "int", "bool"}
    get : callable
        ``get() -> value``.
    set : callable
        ``set(value)``: applies the value (may raise ValueError, whose text is shown).
    minimum, maximum : float or None
        Inclusive bounds of numbers.
    doc : str
        What it does, with its unit.
    """

    unit: str
    name: str
    kind: str
    get: Callable[[], Any]
    set: Callable[[Any], None]
    minimum: float | None = None
    maximum: float | None = None
    doc: str = ""

    def parse(self, raw: Any) -> Any:
        """The value ``raw`` stands for, checked against the type and bounds.

        Raises
        ------
        ParameterError
        """
        where = f"{self.unit}.{self.name}"
        if self.kind == "bool":
            if isinstance(raw, bool):
                return raw
            if str(raw).strip().lower() in ("true", "1", "yes", "on"):
                return True
            if str(raw).strip().lower() in ("false", "0", "no", "off"):
                return False
            raise ParameterError(f"{where} is true or false, not {raw!r}")
        if isinstance(raw, bool):
            raise ParameterError(f"{where} must be a number, not {raw!r}")
        try:
            value = float(raw)
        except (TypeError, ValueError):
            raise ParameterError(f"{where} must be a number, not {raw!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ParameterError(f"{where} must be a finite number, not {raw!r}")
        if self.kind == "int":
            if value != int(value):
                raise ParameterError(f"{where} must be a whole number, not {raw!r}")
            value = int(value)
        if self.minimum is not None and value < self.minimum:
            raise ParameterError(f"{where} must be at least {self.minimum}, not {value}")
        if self.maximum is not None and value > self.maximum:
            raise ParameterError(f"{where} must be at most {self.maximum}, not {value}")
        return value

    def apply(self, raw: Any) -> Any:
        """Parse and set ``raw``; returns the value now in force."""
        value = self.parse(raw)
        try:
            self.set(value)
        except ValueError as exc:
            raise ParameterError(f"{self.unit}.{self.name}: {exc}") from None
        return self.get()

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "value": self.get(),
            "minimum": self.minimum,
            "maximum": self.maximum,
            "doc": self.doc,
        }


class LogRelay(logging.Handler):
    """Every log record of the apprentice on the bus's ``station/log``.

    Parameters
    ----------
    bus : Bus
    keep : int
        How many of the last records :attr:`recent` keeps.
    """

    def __init__(self, bus: Bus, keep: int = 500, level: int = logging.INFO) -> None:
        super().__init__(level)
        self.bus = bus
        self.recent: deque[LogRecord] = deque(maxlen=keep)
        self._inside = threading.local()

    def emit(self, record: logging.LogRecord) -> None:
        if getattr(self._inside, "busy", False):  # a record logged while relaying one
            return
        self._inside.busy = True
        try:
            message = LogRecord(
                stamp=record.created,
                logger=record.name,
                level=record.levelname,
                text=record.getMessage(),
            )
            self.recent.append(message)
            if self.bus._loop is not None:
                self.bus.publish(LOG, message)
        except Exception:
            self.handleError(record)
        finally:
            self._inside.busy = False


class ControlUnit(Unit):
    """Publishes the system's state for the control page once a second.

    Parameters
    ----------
    bus : Bus
    units : callable
        ``units() -> iterable of Unit``: the units to report.
    parameters : iterable of Parameter
    dialogue : callable
        ``dialogue() -> (state, task parameters as dict, advice sentences)``.
    period_s : float
    heartbeats : mapping, optional
        Unit name -> ``(topic, longest silence in s)``: the unit is failed while it runs and
        nothing came on its topic for longer than that (counted from this unit's start).
    """

    def __init__(
        self,
        bus: Bus,
        units: Callable[[], Iterable[Unit]],
        parameters: Iterable[Parameter],
        dialogue: Callable[[], tuple[str, dict, list[str]]],
        period_s: float = 1.0,
        name: str = "control",
        heartbeats: Mapping[str, tuple[str, float]] | None = None,
    ) -> None:
        super().__init__(bus, name=name)
        self.units = units
        self.heartbeats = dict(heartbeats or {})
        self._seen: dict[str, float] = {}
        self._started = time.monotonic()
        self.parameters = {(p.unit, p.name): p for p in parameters}
        self.dialogue = dialogue
        self.period_s = float(period_s)
        self._counts: dict[str, int] = {}
        self._since = time.monotonic()
        self.last: StationStatus | None = None

    async def on_start(self) -> None:
        self._started = time.monotonic()
        for topic in sorted(TOPIC_TYPES):
            if topic != STATUS:
                self.subscribe(topic, self._counter(topic), inline=True, name=f"rate<-{topic}")
        self.every(self.period_s, self.publish_once, name="status")

    def _counter(self, topic: str) -> Callable[[Any], None]:
        self._counts.setdefault(topic, 0)

        def count(_message: Any) -> None:
            self._counts[topic] += 1
            self._seen[topic] = time.monotonic()

        return count

    def set_parameter(self, unit: str, name: str, raw: Any) -> Any:
        """Apply a new value; returns the value in force.

        Raises
        ------
        ParameterError
            For an unknown parameter or a bad value.
        """
        parameter = self.parameters.get((unit, name))
        if parameter is None:
            known = ", ".join(f"{u}.{n}" for u, n in sorted(self.parameters))
            raise ParameterError(f"no parameter {unit}.{name}; the parameters are {known}")
        value = parameter.apply(raw)
        self.log.info("%s.%s set to %r", unit, name, value)
        return value

    def unit_state(self, unit: Unit) -> tuple[str, str]:
        """``(state, why)`` of a unit: ``("failed", reason)``, ``("stopped", "")`` or
        ``("running", "")``."""
        error = getattr(unit, "failed", None)
        if isinstance(error, str) and error:
            return "failed", error
        if not unit.running:
            return "stopped", ""
        if unit.name in self.heartbeats:
            topic, longest = self.heartbeats[unit.name]
            silent = time.monotonic() - self._seen.get(topic, self._started)
            if silent > longest:
                return "failed", f"nothing on {topic} for {silent:.1f} s"
        return "running", ""

    def describe_units(self) -> list[dict[str, Any]]:
        out = []
        for unit in self.units():
            state, error = self.unit_state(unit)
            out.append(
                {
                    "name": unit.name,
                    "state": state,
                    "error": error,
                    "parameters": [
                        p.describe() for (u, _), p in self.parameters.items() if u == unit.name
                    ],
                }
            )
        return out

    async def publish_once(self) -> StationStatus:
        """Publish the status now (the dialogue's advice is computed in a worker thread: the
        knowledge base's validation must not hold up the bus)."""
        state, task, advice = await self.to_thread(self.dialogue)
        now = time.monotonic()
        span = max(now - self._since, 1e-6)
        rates = {t: round(n / span, 1) for t, n in sorted(self._counts.items())}
        for topic in self._counts:
            self._counts[topic] = 0
        self._since = now
        status = StationStatus(
            units=self.describe_units(),
            topics=rates,
            dialogue_state=state,
            task=task,
            advice=advice,
        )
        self.last = status
        self.bus.publish(STATUS, status)
        return status
