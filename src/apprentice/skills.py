"""The skill server: the one door from the dialogue to the robot and to the knowledge base.

The dialogue manager asks for *skills* -- teach, adapt, execute with parameters, stop, load a
learned task, status -- and knows nothing of how a robot does them. The skill server carries them
out over two interfaces:

* a :class:`RobotController` (the LAP controller: Learn, Adapt, Produce). The robot side
  implements it with the simulated iiwa (``apprentice.robot.controller.LAPController``); until a
  robot is attached, :class:`RecordedDemonstrationController` drives the real ``dmpplus`` library
  on recorded demonstrations and *plays* the planned path on a clock, so that execution takes
  time and can be stopped half-way;
* a :class:`DemonstrationSource`, where demonstrations come from: kinaesthetic teaching on the
  robot, or :class:`RecordedDemonstrations` (CSV files, or paths synthesised from the figurines'
  geometry).

and over the knowledge base's public API (:class:`apprentice.knowledge.KnowledgeBase`, its SHACL
:class:`~apprentice.knowledge.validation.Validator` and :func:`~apprentice.knowledge.recommend.
recommend`): every task learned is stored there with the path of its model file, so it survives a
restart; every execution is validated first.

Each skill reports its progress as :class:`~apprentice.messages.SkillEvent` on
``topics.SKILL_EVENTS`` when the server is given a bus, and returns a :class:`SkillOutcome`.
"""

from __future__ import annotations

import inspect
import logging
import os
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

import dmpplus
from apprentice.messages import (
    Recommendation,
    SkillEvent,
    TaskParameters,
    ValidationReport,
    topics,
)

if TYPE_CHECKING:
    from apprentice.bus import Bus
    from apprentice.knowledge import KnowledgeBase
    from apprentice.robot.demonstration import Demonstration

__all__ = [
    "DEFAULT_PHI",
    "DemonstrationSource",
    "PlaybackResult",
    "RecordedDemonstrationController",
    "RecordedDemonstrations",
    "RobotController",
    "SkillOutcome",
    "SkillServer",
    "task_name",
]

log = logging.getLogger(__name__)

#: MSE threshold of Learn, mm^2 (RMS reproduction error about 0.2 mm), as the LAP controller's.
DEFAULT_PHI = 0.05


# --------------------------------------------------------------------------- interfaces


@runtime_checkable
class RobotController(Protocol):
    """What the skill server needs from a robot controller (Learn, Adapt, Produce).

    ``apprentice.robot.controller.LAPController`` implements it on the simulated iiwa;
    :class:`RecordedDemonstrationController` without a robot.
    """

    def learn(self, demonstration: Demonstration, phi: float) -> dmpplus.DMPPlus:
        """A DMP+ model of a full demonstration (smallest kernel count with MSE < ``phi``)."""

    def adapt(
        self, model: dmpplus.DMPPlus, partial_demonstration: Demonstration
    ) -> dmpplus.DMPPlus:
        """``model`` with the stretch that ``partial_demonstration`` re-teaches replaced."""

    def produce(self, model: dmpplus.DMPPlus, params: TaskParameters) -> Any:
        """Execute ``model`` with the task's glue parameters; returns an execution result with
        at least ``completed: bool`` and ``summary() -> dict``. Blocks until done or stopped."""

    def stop(self) -> None:
        """Stop the robot now (callable from any thread while :meth:`produce` runs)."""

    def status(self) -> Any:
        """The controller's state: a dict, or a dataclass with a ``state`` field."""


@runtime_checkable
class DemonstrationSource(Protocol):
    """Where demonstrations come from: kinaesthetic teaching, or recordings."""

    def record(self, label: str) -> Demonstration:
        """One demonstration; ``label`` is ``"<figurine>"`` for a whole outline or
        ``"<figurine>/<part>"`` for a partial one. Raises KeyError if there is none."""


def task_name(figurine: str) -> str:
    """The name of the learned task gluing ``figurine`` ("glue_figurine_one")."""
    return f"glue_{figurine}"


# --------------------------------------------------------------------------- recordings


def _minimum_jerk_times(path: np.ndarray, speed_mm_s: float, rate_hz: float) -> np.ndarray:
    """Sample a path as an operator's hand would move along it: minimum-jerk timing of the arc
    length, at mean speed ``speed_mm_s``; returns positions, shape (n, 3), at ``rate_hz``."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    duration = s[-1] / speed_mm_s
    n = max(3, round(duration * rate_hz) + 1)
    u = np.linspace(0.0, 1.0, n)
    arc = s[-1] * (10 * u**3 - 15 * u**4 + 6 * u**5)
    return np.column_stack([np.interp(arc, s, path[:, k]) for k in range(path.shape[1])])


class RecordedDemonstrations:
    """A :class:`DemonstrationSource` of recorded demonstrations, looked up by label.

    Parameters
    ----------
    demonstrations : iterable of Demonstration
        The recordings; each is found by its ``label``.
    """

    def __init__(self, demonstrations: Iterable[Demonstration]):
        self._by_label: dict[str, Demonstration] = {}
        for demo in demonstrations:
            if not demo.label:
                raise ValueError("every recorded demonstration needs a label")
            self._by_label[demo.label] = demo

    @classmethod
    def from_directory(cls, directory: str | os.PathLike) -> RecordedDemonstrations:
        """Every ``*.csv`` demonstration of ``directory`` (see ``Demonstration.load_csv``)."""
        from apprentice.robot.demonstration import Demonstration

        files = sorted(Path(directory).glob("*.csv"))
        if not files:
            raise FileNotFoundError(f"no demonstration CSV files in {directory}")
        return cls(Demonstration.load_csv(f) for f in files)

    @classmethod
    def synthetic(
        cls,
        speed_mm_s: float = 40.0,
        rate_hz: float = 50.0,
        heads_from: Mapping[str, str] | None = None,
    ) -> RecordedDemonstrations:
        """Demonstrations traced along the figurines' outlines (``apprentice.robot.figurines``).

        For each figurine F: ``"F"``, the whole closed outline traced counter-clockwise from the
        bottom centre with minimum-jerk timing at ``speed_mm_s`` mean speed, sampled at
        ``rate_hz``; and ``"F/head"``, its head alone. ``heads_from`` maps a figurine to
        another whose head its ``"F/head"`` demonstration shows instead (the bear re-taught with
        the rabbit's long ears, say), so that adaptation visibly changes a learned task.
        """
        from apprentice.robot.demonstration import Demonstration
        from apprentice.robot.figurines import FIGURINES, figurine

        heads_from = dict(heads_from or {})
        demos = []
        for name in FIGURINES:
            for label, path in (
                (name, figurine(name).path_3d("outline")),
                (f"{name}/head", figurine(heads_from.get(name, name)).path_3d("head")),
            ):
                position = _minimum_jerk_times(path, speed_mm_s, rate_hz)
                t = np.arange(len(position)) / rate_hz
                demos.append(Demonstration(t=t, position=position, label=label))
        return cls(demos)

    @property
    def labels(self) -> list[str]:
        """Labels of the recordings."""
        return sorted(self._by_label)

    def record(self, label: str) -> Demonstration:
        """The recording labelled ``label``.

        Raises
        ------
        KeyError
            Naming the labels there are, if there is none with this label.
        """
        try:
            return self._by_label[label]
        except KeyError:
            raise KeyError(
                f"no recorded demonstration {label!r}; recorded: {self.labels}"
            ) from None


# --------------------------------------------------------------------------- the controller


@dataclass(frozen=True)
class PlaybackResult:
    """What one playback of a learned path did.

    Attributes
    ----------
    t : array, shape (n,)
        Times of the played samples, s.
    planned : array, shape (n_planned, 3)
        The whole planned path (the DMP+ rollout at the requested speed), mm.
    played : int
        Number of samples played before the end or a stop.
    tau : float
        Temporal scaling (> 1 is slower than the demonstration).
    speed_mm_s : float
        Requested mean tool speed.
    completed : bool
        False if a stop ended the playback early.
    """

    t: np.ndarray
    planned: np.ndarray
    played: int
    tau: float
    speed_mm_s: float
    completed: bool

    @property
    def path_length_mm(self) -> float:
        """Length of the path played, mm."""
        p = self.planned[: self.played]
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0

    def summary(self) -> dict:
        """JSON-friendly figures of the playback."""
        return {
            "completed": self.completed,
            "samples": self.played,
            "planned_samples": len(self.planned),
            "tau": round(self.tau, 4),
            "speed_mm_s": self.speed_mm_s,
            "path_length_mm": round(self.path_length_mm, 1),
            "duration_s": round(float(self.t[self.played - 1]) if self.played else 0.0, 3),
        }


class RecordedDemonstrationController:
    """A :class:`RobotController` without a robot: real DMP+ learning, adaptation and rollout.

    * learn: :func:`dmpplus.select_n_kernels` (linear decay) on the demonstration's tool path;
    * adapt: the partial demonstration is located on the learned path by matching its end points
      (``apprentice.robot.locate.locate``, the LAP controller's own rule), then inserted with
      :func:`dmpplus.insert`;
    * produce: the model is rolled out at the requested speed by temporal scaling,
      :math:`\\tau = \\bar v_{demo} / v` (the mean speed of the learned path over the requested
      one), and the samples are *played* on a clock ``time_scale`` times real time (0: as fast
      as possible), checking for a stop request at every sample.

    Parameters
    ----------
    time_scale : float
        Wall-clock seconds per second of path time during playback, >= 0.
    """

    def __init__(self, time_scale: float = 0.0):
        if not (isinstance(time_scale, int | float) and time_scale >= 0):
            raise ValueError(f"time_scale must be a number >= 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._state = "idle"
        self._progress = 0.0

    def learn(self, demonstration: Demonstration, phi: float = DEFAULT_PHI) -> dmpplus.DMPPlus:
        """Fit the smallest DMP+ (linear decay) reproducing the demonstration within ``phi``."""
        return dmpplus.select_n_kernels(
            demonstration.t, demonstration.position, phi=phi, decay="linear", relative=False
        )

    def adapt(
        self, model: dmpplus.DMPPlus, partial_demonstration: Demonstration
    ) -> dmpplus.DMPPlus:
        """Insert the partial demonstration where its end points meet the learned path.

        Raises
        ------
        ValueError
            If the partial demonstration does not start and end on the learned path.
        """
        from apprentice.robot.locate import locate

        t_start, t_end, gap = locate(model, partial_demonstration)
        new = dmpplus.insert(
            model, t_start, t_end, partial_demonstration.t, partial_demonstration.position
        )
        log.info(
            "adapted %r: replaced %.2f-%.2f s (end points %.2f mm off)",
            partial_demonstration.label,
            t_start,
            t_end,
            gap,
        )
        return new

    def plan(
        self, model: dmpplus.DMPPlus, speed_mm_s: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Times (n,), positions (n, 3) and tau of the rollout at mean speed ``speed_mm_s``."""
        if not (isinstance(speed_mm_s, int | float) and speed_mm_s > 0):
            raise ValueError(f"speed_mm_s must be > 0, got {speed_mm_s!r}")
        path = model.rollout()
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        tau = (length / model.duration_) / float(speed_mm_s)
        t = model.default_times(tau)
        return t, model.rollout(t=t, tau=tau), tau

    def produce(self, model: dmpplus.DMPPlus, params: TaskParameters) -> PlaybackResult:
        """Roll the model out at ``params.speed_mm_s`` and play it; returns early on stop."""
        if params.speed_mm_s is None:
            raise ValueError("params.speed_mm_s must be set to produce a movement")
        t, planned, tau = self.plan(model, params.speed_mm_s)
        self._stop.clear()
        self._set("executing", 0.0)
        start = time.monotonic()
        played = 0
        for k in range(len(t)):
            if self._stop.is_set():
                break
            if self.time_scale:
                delay = start + t[k] * self.time_scale - time.monotonic()
                if delay > 0 and self._stop.wait(delay):
                    break
            played = k + 1
            self._progress = played / len(t)
        completed = played == len(t)
        self._set("idle" if completed else "stopped", self._progress)
        return PlaybackResult(
            t=t,
            planned=planned,
            played=played,
            tau=tau,
            speed_mm_s=float(params.speed_mm_s),
            completed=completed,
        )

    def stop(self, reason: str = "operator request") -> None:
        """Ask a running playback to stop at its next sample (any thread)."""
        log.info("stop requested: %s", reason)
        self._stop.set()
        with self._lock:
            if self._state == "executing":
                self._state = "stopping"

    def status(self) -> dict:
        """``{"state": "idle" | "executing" | "stopping" | "stopped", "progress": float}``."""
        with self._lock:
            return {
                "state": self._state,
                "progress": round(self._progress, 4),
                "robot": "none (recorded demonstrations)",
            }

    def _set(self, state: str, progress: float) -> None:
        with self._lock:
            self._state = state
            self._progress = progress


# --------------------------------------------------------------------------- the server


@dataclass
class SkillOutcome:
    """The result of one skill.

    Attributes
    ----------
    ok : bool
        Whether the skill did what was asked.
    skill : str
        ``"record"``, ``"teach"``, ``"adapt"``, ``"execute"``, ``"load"``, ``"stop"``.
    task : str or None
    message : str
        What went wrong, when ``ok`` is false.
    report : ValidationReport or None
        The validation that refused an execution.
    details : dict
        Figures of the skill (kernel counts, execution summary, ...).
    """

    ok: bool
    skill: str
    task: str | None = None
    message: str = ""
    report: ValidationReport | None = None
    details: dict = field(default_factory=dict)

    @property
    def event(self) -> str:
        """The :class:`SkillEvent` kind that reports it: done, stopped or failed."""
        if self.ok:
            return "done"
        return "stopped" if self.details.get("stopped") else "failed"


def _status_dict(status: Any) -> dict:
    if isinstance(status, Mapping):
        return dict(status)
    if hasattr(status, "__dataclass_fields__"):
        return {k: getattr(status, k) for k in status.__dataclass_fields__}
    return {"state": str(status)}


class SkillServer:
    """High-level skills over a robot controller, a demonstration source and the knowledge base.

    Parameters
    ----------
    controller : RobotController
    kb : KnowledgeBase
        Where learned tasks are registered and parameters validated.
    demonstrations : DemonstrationSource
    models_dir : path-like
        Directory the model files are written to (created if needed).
    bus : Bus, optional
        If given, every skill publishes :class:`SkillEvent` on ``topics.SKILL_EVENTS``.
    phi : float
        MSE threshold of Learn, mm^2.

    Notes
    -----
    The methods are synchronous and thread-safe; :meth:`execute` blocks until the execution ends,
    so an asyncio caller runs it in a thread (``asyncio.to_thread``) and calls :meth:`stop` from
    the loop meanwhile.
    """

    def __init__(
        self,
        controller: RobotController,
        kb: KnowledgeBase,
        demonstrations: DemonstrationSource,
        models_dir: str | os.PathLike,
        bus: Bus | None = None,
        phi: float = DEFAULT_PHI,
    ):
        if not isinstance(controller, RobotController):
            raise TypeError(
                f"controller must implement RobotController (learn, adapt, produce, "
                f"stop, status), got {type(controller).__name__}"
            )
        if not isinstance(demonstrations, DemonstrationSource):
            raise TypeError(
                f"demonstrations must have record(label), got {type(demonstrations).__name__}"
            )
        if not phi > 0:
            raise ValueError(f"phi must be > 0, got {phi!r}")
        self.controller = controller
        self.kb = kb
        self.demonstrations = demonstrations
        self.models_dir = Path(models_dir)
        self.bus = bus
        self.phi = phi
        self._validator = None
        self._models: dict[str, dmpplus.DMPPlus] = {}
        self._lock = threading.RLock()
        self._last: dict[str, SkillOutcome] = {}
        self._stops = 0
        self.loaded: str | None = None

    # -- events
    def _event(
        self,
        skill: str,
        event: str,
        task: str | None = None,
        progress: float = 0.0,
        message: str = "",
    ) -> None:
        if self.bus is not None:
            self.bus.publish(
                topics.SKILL_EVENTS,
                SkillEvent(skill=skill, event=event, task=task, progress=progress, message=message),
            )

    def _guarded(
        self, skill: str, task: str | None, work: Callable[[], SkillOutcome]
    ) -> SkillOutcome:
        self._event(skill, "started", task)
        try:
            outcome = work()
        except Exception as exc:  # a skill that fails reports it; the server carries on
            message = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
            if isinstance(exc, ValueError | KeyError | OSError | RuntimeError):
                log.warning("%s of %s failed: %s", skill, task, message)
            else:
                log.exception("%s of %s failed unexpectedly", skill, task)
                message = f"{type(exc).__name__}: {message}"
            outcome = SkillOutcome(False, skill, task, message)
            with self._lock:
                self._last[skill] = outcome
            self._event(skill, "failed", task, message=message)
            return outcome
        with self._lock:
            self._last[skill] = outcome  # before the event, so a listener can read it
        self._event(
            skill, outcome.event, task, progress=1.0 if outcome.ok else 0.0, message=outcome.message
        )
        return outcome

    def last_outcome(self, skill: str) -> SkillOutcome | None:
        """The outcome of the latest run of ``skill`` (what its last SkillEvent reported)."""
        with self._lock:
            return self._last.get(skill)

    # -- knowledge
    @property
    def validator(self):
        """The SHACL validator of the knowledge base (built on first use)."""
        if self._validator is None:
            from apprentice.knowledge.validation import Validator

            self._validator = Validator(self.kb)
        return self._validator

    def validate(self, params: TaskParameters, complete: bool = True) -> ValidationReport:
        """Check ``params`` against the knowledge base's shapes."""
        return self.validator.validate(params, complete=complete)

    def recommend(self, glue_type: str, figurine: str | None = None) -> list[Recommendation]:
        """Recommended speed (and point spacing) for a glue type on a figurine's material."""
        from apprentice.knowledge.recommend import recommend

        return recommend(self.kb, glue_type, figurine=figurine)

    def figurines(self) -> dict[str, list[str]]:
        """Known figurine -> its parts, from the knowledge base."""
        return {f["name"]: sorted(f["parts"]) for f in self.kb.figurines()}

    def glue_level_ml(self) -> float:
        """Glue left in the cartridge, ml, as the knowledge base records it."""
        return self.kb.glue_level_ml()

    def learned_tasks(self) -> list[str]:
        """Names of the learned tasks in the knowledge base."""
        return [t.name for t in self.kb.learned_tasks()]

    # -- skills
    def record(self, label: str) -> SkillOutcome:
        """Take a demonstration from the source (``"figurine_one"`` or ``"figurine_one/head"``).

        Like the other skills it reports through SkillEvents and may run in a worker thread: a
        kinaesthetic demonstration lasts as long as the operator guides the arm, and the bus
        (the watchdog's view of the robot among it) must not wait for it.

        Returns
        -------
        SkillOutcome
            ``details["demonstration"]`` is the :class:`Demonstration`, with ``"samples"`` and
            ``"duration_s"``; the outcome fails (with the source's message) when the source has
            no demonstration for ``label``.
        """

        def work() -> SkillOutcome:
            demonstration = self.demonstrations.record(label)
            return SkillOutcome(
                True,
                "record",
                label,
                details={
                    "demonstration": demonstration,
                    "samples": demonstration.n_samples,
                    "duration_s": demonstration.duration,
                },
            )

        return self._guarded("record", label, work)

    def teach(
        self, task: str, demonstration: Demonstration, params: TaskParameters | None = None
    ) -> SkillOutcome:
        """Learn ``task`` from a full demonstration, save its model and register it."""

        def work() -> SkillOutcome:
            model = self.controller.learn(demonstration, self.phi)
            path = self._save(task, model)
            demo_path = path.with_suffix(".demo.csv")
            if hasattr(demonstration, "save_csv"):
                demonstration.save_csv(demo_path)
            stored = (params or TaskParameters()).model_copy(update={"task": task})
            self.kb.add_learned_task(
                task, path, stored, demonstration=demo_path, n_kernels=int(model.n_kernels_)
            )
            with self._lock:
                self._models[task] = model
                self.loaded = task
            mse = dmpplus.mse(demonstration.position, model.rollout())
            return SkillOutcome(
                True,
                "teach",
                task,
                details={
                    "n_kernels": int(model.n_kernels_),
                    "mse_mm2": mse,
                    "model_path": str(path),
                    "samples": len(demonstration.t),
                },
            )

        return self._guarded("teach", task, work)

    def adapt(self, task: str, partial: Demonstration) -> SkillOutcome:
        """Re-teach the stretch of ``task`` that ``partial`` shows, save and re-register it."""

        def work() -> SkillOutcome:
            model = self._model(task)
            new = self.controller.adapt(model, partial)
            path = self._save(task, new)
            learned = self.kb.get_learned_task(task)
            self.kb.add_learned_task(
                task,
                path,
                learned.parameters if learned else None,
                demonstration=learned.demonstration if learned else None,
                n_kernels=int(new.n_kernels_),
            )
            with self._lock:
                self._models[task] = new
                self.loaded = task
            relearned = [int(k) for k in np.atleast_1d(getattr(new, "relearned_kernels_", []))]
            fresh = [int(k) for k in np.atleast_1d(getattr(new, "new_kernels_", []))]
            return SkillOutcome(
                True,
                "adapt",
                task,
                details={
                    "n_kernels": int(new.n_kernels_),
                    "relearned_kernels": relearned,
                    "new_kernels": fresh,
                    "model_path": str(path),
                    "previous_kernels": int(model.n_kernels_),
                },
            )

        return self._guarded("adapt", task, work)

    def load(self, task: str) -> SkillOutcome:
        """Load the learned model of ``task`` from the knowledge base's model file."""

        def work() -> SkillOutcome:
            model = self._model(task, reload=True)
            with self._lock:
                self.loaded = task
            return SkillOutcome(True, "load", task, details={"n_kernels": int(model.n_kernels_)})

        return self._guarded("load", task, work)

    @property
    def stops(self) -> int:
        """How many stops were ordered so far (see ``stops_seen`` of :meth:`execute`)."""
        with self._lock:
            return self._stops

    def execute(
        self, task: str, params: TaskParameters, stops_seen: int | None = None
    ) -> SkillOutcome:
        """Validate ``params``, then produce the learned movement of ``task`` with them.

        Returns a failed outcome carrying the :class:`ValidationReport` if the knowledge base
        refuses the parameters, and one with ``details["stopped"]`` if a stop ended it.

        Parameters
        ----------
        task : str
        params : TaskParameters
        stops_seen : int, optional
            :attr:`stops` when the execution was requested. A caller that hands the execution
            to a worker thread passes it, so that a stop ordered between the request and the
            start of the movement cancels it instead of being lost.
        """

        def work() -> SkillOutcome:
            report = self.validate(params)
            if not report.ok:
                return SkillOutcome(False, "execute", task, report.violations[0].text, report)
            model = self._model(task)
            if stops_seen is not None and self.stops != stops_seen:
                return SkillOutcome(
                    False,
                    "execute",
                    task,
                    "stopped before the start",
                    details={"stopped": True, "samples": 0},
                )
            result = self.controller.produce(model, params)
            summary = result.summary() if hasattr(result, "summary") else {}
            completed = bool(getattr(result, "completed", True))
            self._spend_glue(result)
            if not completed:
                return SkillOutcome(
                    False,
                    "execute",
                    task,
                    "stopped before the end",
                    details={"stopped": True, **summary},
                )
            return SkillOutcome(True, "execute", task, details=summary)

        return self._guarded("execute", task, work)

    def stop(self, reason: str = "operator request") -> SkillOutcome:
        """Stop the robot now, whatever it is doing."""
        with self._lock:
            self._stops += 1
        if inspect.signature(self.controller.stop).parameters:
            self.controller.stop(reason)
        else:  # the Protocol's stop() takes no reason
            self.controller.stop()
        self._event("stop", "done", message=reason)
        return SkillOutcome(True, "stop", message=reason)

    def status(self) -> dict:
        """The controller's status, the loaded task and the learned tasks."""
        return {
            "controller": _status_dict(self.controller.status()),
            "loaded": self.loaded,
            "learned": self.learned_tasks(),
        }

    # -- helpers
    def _save(self, task: str, model: dmpplus.DMPPlus) -> Path:
        self.models_dir.mkdir(parents=True, exist_ok=True)
        stamp = time.strftime("%Y%m%dT%H%M%S")
        path = self.models_dir / f"{task}.{stamp}.{time.monotonic_ns() % 10**6:06d}.json"
        model.save(path)
        return path

    def _model(self, task: str, reload: bool = False) -> dmpplus.DMPPlus:
        with self._lock:
            if not reload and task in self._models:
                return self._models[task]
        learned = self.kb.get_learned_task(task)
        if learned is None:
            raise KeyError(f"no learned task {task!r}; learned: {self.learned_tasks()}")
        model = dmpplus.load(learned.model_path)
        with self._lock:
            self._models[task] = model
        return model

    def _spend_glue(self, result: Any) -> None:
        used = getattr(getattr(result, "glue", None), "volume_ml", None)
        if used:
            self.kb.set_glue_level_ml(max(0.0, self.kb.glue_level_ml() - float(used)))
