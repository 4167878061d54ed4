"""The skill server: high-level skills over a robot controller, demonstrations and the KB.

See :mod:`apprentice.skills` for the whole picture. Each skill reports its progress as
:class:`~apprentice.messages.SkillEvent` on ``topics.SKILL_EVENTS`` when the server is given a
bus, and returns a :class:`SkillOutcome`.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import dmpplus
from apprentice.messages import (
    GlueType,
    Recommendation,
    SkillEvent,
    SkillEventKind,
    TaskParameters,
    ValidationReport,
    topics,
)
from apprentice.robot.learning import DEFAULT_PHI, load_model
from apprentice.robot.task_model import TaskModel, tool_path
from apprentice.skills.protocols import DemonstrationSource, RobotController

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

    from apprentice.bus import Bus
    from apprentice.knowledge import KnowledgeBase
    from apprentice.robot.demonstration import Demonstration

__all__ = ["SkillOutcome", "SkillServer", "task_name"]

log = logging.getLogger(__name__)


def task_name(figurine: str) -> str:
    """The name of the learned task gluing ``figurine`` ("glue_figurine_one")."""
    return f"glue_{figurine}"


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
    def event(self) -> SkillEventKind:
        """The :class:`SkillEvent` kind that reports it: done, stopped or failed."""
        if self.ok:
            return "done"
        return "stopped" if self.details.get("stopped") else "failed"


def _status_dict(status: Mapping[str, Any] | DataclassInstance) -> dict[str, Any]:
    if isinstance(status, Mapping):
        return dict(status)
    return {f.name: getattr(status, f.name) for f in dataclasses.fields(status)}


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
        self._models: dict[str, TaskModel] = {}
        self._lock = threading.RLock()
        self._last: dict[str, SkillOutcome] = {}
        self._stops = 0
        self.loaded: str | None = None

    # -- events
    def _event(
        self,
        skill: str,
        event: SkillEventKind,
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

    def recommend(self, glue_type: GlueType, figurine: str | None = None) -> list[Recommendation]:
        """Recommended speed (and point spacing) for a glue type on a figurine's material."""
        from apprentice.knowledge.recommend import recommend

        return recommend(self.kb, glue_type, figurine=figurine)

    def figurines(self) -> dict[str, list[str]]:
        """Known figurine -> its parts, from the knowledge base."""
        return {f["name"]: sorted(f["parts"]) for f in self.kb.figurines()}

    def glue_level_ml(self) -> float:
        """Glue left in the cartridge, ml, as the knowledge base records it."""
        return self.kb.glue_level_ml()

    def glue_points(self, params: TaskParameters) -> int | None:
        """How many glue points ``params`` lays: :math:`\\lfloor L / d \\rfloor + 1` for the
        part's path length :math:`L` and the spacing :math:`d` (the knowledge base's rule for
        the glue a task needs); None unless point gluing on a known part is fully set."""
        spacing, figurine, part = params.point_spacing_mm, params.figurine, params.part
        if params.glue_type != "point" or spacing is None or figurine is None or part is None:
            return None
        length = self.kb.path_length_mm(figurine, part)
        if length is None:
            return None
        return int(length // spacing) + 1

    def learned_tasks(self, limit: int | None = None) -> list[str]:
        """Names of the learned tasks in the knowledge base (the first ``limit``, by name)."""
        return [t.name for t in self.kb.learned_tasks(limit=limit)]

    def is_learned(self, task: str) -> bool:
        """Whether ``task`` is a learned task (one look-up, whatever the size of the repertoire)."""
        return self.kb.get_learned_task(task) is not None

    def count_learned(self) -> int:
        """How many learned tasks the knowledge base holds."""
        return self.kb.count_tasks(learned=True)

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
            demonstration.save_csv(demo_path)
            stored = (params or TaskParameters()).model_copy(update={"task": task})
            self.kb.add_learned_task(
                task, path, stored, demonstration=demo_path, n_kernels=int(model.n_kernels_)
            )
            with self._lock:
                self._models[task] = model
                self.loaded = task
            mse = dmpplus.mse(demonstration.position, tool_path(model))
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
                adapted_from=learned.adapted_from if learned else None,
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

    def derive(self, task: str, source: str, params: TaskParameters) -> str:
        """Create the learned task ``task`` as a copy of the learned ``source``.

        The copy has the source's model (saved as its own file), demonstration and kernel
        count, ``params`` as its parameters, and ``source`` as the task it was adapted from in
        the knowledge base; re-teaching a part of it then changes only the copy. Quick and
        synchronous (no skill events).

        Returns
        -------
        str
            The path of the copy's model file.

        Raises
        ------
        KeyError
            If ``source`` is not a learned task.
        """
        learned = self.kb.get_learned_task(source)
        if learned is None:
            raise KeyError(f"{source} is not a learned task")
        model = self._model(source)
        path = self._save(task, model)
        self.kb.add_learned_task(
            task,
            path,
            params.model_copy(update={"task": task}),
            demonstration=learned.demonstration,
            n_kernels=int(model.n_kernels_),
            adapted_from=source,
        )
        with self._lock:
            self._models[task] = model
        return str(path)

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
        self,
        task: str,
        params: TaskParameters,
        stops_seen: int | None = None,
        start_phase: float = 0.0,
    ) -> SkillOutcome:
        """Validate ``params``, then produce the learned movement of ``task`` with them.

        Returns a failed outcome carrying the :class:`ValidationReport` if the knowledge base
        refuses the parameters, and one with ``details["stopped"]`` if a stop ended it (its
        ``details["phase_end"]`` is where to resume). The parameters are stored in the
        knowledge base as the task's last used ones once the movement has ended.

        Parameters
        ----------
        task : str
        params : TaskParameters
        stops_seen : int, optional
            :attr:`stops` when the execution was requested. A caller that hands the execution
            to a worker thread passes it, so that a stop ordered between the request and the
            start of the movement cancels it instead of being lost.
        start_phase : float
            Phase of the path to begin at: 0 for all of it, a stopped execution's
            ``phase_end`` to resume it (no glue is laid again where it was laid).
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
            try:
                result = self.controller.produce(model, params, start_phase)
            finally:  # moved or not, these are the values last used
                self.kb.set_task_parameters(task, params.model_copy(update={"task": task}))
            summary = result.summary()
            self._spend_glue(result.glue_used_ml)
            if not result.completed:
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
        self.controller.stop(reason)
        self._event("stop", "done", message=reason)
        return SkillOutcome(True, "stop", message=reason)

    def status(self) -> dict:
        """The controller's status, the loaded task and how many tasks are learned."""
        return {
            "controller": _status_dict(self.controller.status()),
            "loaded": self.loaded,
            "learned_count": self.count_learned(),
        }

    # -- helpers
    def _save(self, task: str, model: TaskModel) -> Path:
        self.models_dir.mkdir(parents=True, exist_ok=True)
        stamp = time.strftime("%Y%m%dT%H%M%S")
        path = self.models_dir / f"{task}.{stamp}.{time.monotonic_ns() % 10**6:06d}.json"
        model.save(path)
        return path

    def _model(self, task: str, reload: bool = False) -> TaskModel:
        with self._lock:
            if not reload and task in self._models:
                return self._models[task]
        learned = self.kb.get_learned_task(task)
        if learned is None:
            raise KeyError(f"no learned task {task!r}; learned: {self.learned_tasks(limit=10)}")
        model = load_model(learned.model_path)
        with self._lock:
            self._models[task] = model
        return model

    def _spend_glue(self, used_ml: float) -> None:
        if used_ml > 0:
            self.kb.set_glue_level_ml(max(0.0, self.kb.glue_level_ml() - used_ml))
