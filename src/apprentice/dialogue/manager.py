"""The dialogue manager: a finite-state, multi-slot frame manager over the skill server.

:class:`DialogueManager` is the synchronous core. It holds the current state (a
:class:`~apprentice.dialogue.states.State`) and the task frame (a
:class:`~apprentice.messages.TaskParameters` being filled), and reacts to four kinds of input:

* NLU frames (:class:`~apprentice.dialogue.frame.Frame`) and GUI buttons
  (:class:`~apprentice.dialogue.frame.GuiCommand`), whose intent is the trigger;
* skill-server events (:class:`~apprentice.messages.SkillEvent`): ``<skill>_done``, ``_failed``,
  ``_stopped``, with the outcome read from the skill server;
* watchdog alarms (:class:`~apprentice.messages.Alarm`): the ``alarm`` trigger.

Every reaction is a row of :data:`~apprentice.dialogue.states.TRANSITIONS`: the row's action
(``on_<action>`` below) speaks through the NLG (every sentence is
:class:`~apprentice.dialogue.nlg.NLG`'s) and returns the next state, which must be one of
the row's targets. The manager asks for missing slots one at a time, accepts several at once and
corrections at any point, validates the complete task with the knowledge base (through the skill
server) before proposing it, explains violations with the recommended values, and offers those
values for a yes.

:class:`apprentice.dialogue.unit.DialogueUnit` puts the manager on the bus.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from apprentice.dialogue.confirmation import Proposal, ProposalKind
from apprentice.dialogue.frame import Frame, GuiCommand
from apprentice.dialogue.lexicon import figurine_value
from apprentice.dialogue.nlg import NLG
from apprentice.dialogue.quantities import QUANTITIES, Refusal, admissible
from apprentice.dialogue.states import START, STAY, State, lookup
from apprentice.messages import (
    Alarm,
    GlueType,
    Message,
    Recommendation,
    SkillEvent,
    TaskParameters,
)
from apprentice.skills import SkillOutcome, Skills, task_name

if TYPE_CHECKING:
    from apprentice.robot.demonstration import Demonstration

__all__ = ["DialogueManager", "TransitionError", "run_now"]

log = logging.getLogger(__name__)

Runner = Callable[..., None]
"""``runner(skill, function, *args)`` runs a skill; its outcome comes back as a SkillEvent."""

#: the state that asks for each slot
_FILL_STATE = {
    "figurine": State.CHOOSE_TASK,
    "part": State.FILL_PART,
    "glue_type": State.FILL_GLUE_TYPE,
    "point_spacing_mm": State.FILL_SPACING,
    "speed_mm_s": State.FILL_SPEED,
}
_SLOT_OF_STATE = {v: k for k, v in _FILL_STATE.items()}
_VALUE_SLOTS = tuple(_FILL_STATE)
_ADJUST = {"increase": 1.25, "decrease": 0.8}
#: at most this many learned tasks are named when the operator asks which there are
_LISTED_TASKS = 5


class TransitionError(RuntimeError):
    """An action chose a state its transition row does not list (a bug in the table or code)."""


def run_now(manager: DialogueManager) -> Runner:
    """A runner that runs the skill at once and hands its outcome back as an event (no bus)."""

    def runner(skill: str, function: Callable[..., SkillOutcome], *args: Any) -> None:
        outcome = function(*args)
        manager.handle(
            SkillEvent(skill=skill, event=outcome.event, task=outcome.task, message=outcome.message)
        )

    return runner


class DialogueManager:
    """Finite-state, multi-slot frame dialogue over a :class:`~apprentice.skills.SkillServer`.

    Parameters
    ----------
    skills : SkillServer or RemoteSkills
        The one door to the robot and the knowledge base.
    nlg : NLG, optional
        Sentence generator (seeded, so sessions replay identically).
    runner : callable, optional
        How skills run (see :data:`Runner`); by default at once, in the caller's thread.
    on_say : callable, optional
        Called with every sentence the manager says.

    Attributes
    ----------
    state : State
    params : TaskParameters
        The task frame being filled.
    proposal : Proposal or None
        The question asked before a motion, until it is answered (the only way to a motion:
        :mod:`apprentice.dialogue.confirmation`).
    last_valid : TaskParameters
        The last complete task the knowledge base accepted; a value it refuses later falls back
        to this one's.
    stopped_at : tuple of (float, TaskParameters) or None
        Phase and parameters of the last execution stopped half-way, for "continue".
    history : list of tuple
        ``(state, trigger, action, next_state)`` for every transition taken.
    said : list of str
        Everything said, in order.
    """

    def __init__(
        self,
        skills: Skills,
        nlg: NLG | None = None,
        runner: Runner | None = None,
        on_say: Callable[[str], None] | None = None,
    ):
        self.skills = skills
        self.nlg = nlg or NLG()
        self.runner = runner or run_now(self)
        self.on_say = on_say
        self.history: list[tuple[State, str, str, State]] = []
        self.said: list[str] = []
        self._events: deque[tuple[str, Any]] = deque()
        self._dispatching = False
        self.reset()

    def reset(self) -> None:
        """Back to the greeting with an empty frame."""
        self.state: State = START
        self.params = TaskParameters()
        self.pending: list[Recommendation] = []
        self.after_choice: str | None = None
        self.proposal: Proposal | None = None
        self.last_valid = TaskParameters()
        self.stopped_at: tuple[float, TaskParameters] | None = None
        self.running: TaskParameters | None = None
        self.asking: str | None = None
        self.demo: Demonstration | None = None
        self.demo_kind: str | None = None
        self.adapt_part: str | None = None
        self.question = ""
        self.frame: Frame | None = None

    # ------------------------------------------------------------------ input
    def start(self) -> list[str]:
        """Open the session: say the greeting."""
        return self._collect(self._greet)

    def handle(self, message: Message) -> list[str]:
        """React to one input; returns what was said (including what queued events said).

        Raises
        ------
        TypeError
            If ``message`` is not a Frame, GuiCommand, SkillEvent or Alarm.
        """
        if isinstance(message, Frame):
            return self._dispatch(message.intent, message)
        if isinstance(message, GuiCommand):
            frame = Frame(
                intent=message.command,
                slots=message.slots,
                text=f"[{message.command}]",
                urgent=message.urgent,
            )
            return self._dispatch(message.command, frame)
        if isinstance(message, SkillEvent):
            if message.event not in ("done", "failed", "stopped") or message.skill == "stop":
                return []  # started / progress, and the stop it ordered itself: nothing to say
            outcome = self.skills.last_outcome(message.skill) or SkillOutcome(
                message.event == "done", message.skill, message.task, message.message
            )
            return self._dispatch(f"{message.skill}_{message.event}", outcome)
        if isinstance(message, Alarm):
            return self._dispatch("alarm", message)
        raise TypeError(f"cannot handle a {type(message).__name__}")

    def _dispatch(self, trigger: str, payload: Any) -> list[str]:
        start = len(self.said)
        self._events.append((trigger, payload))
        if not self._dispatching:  # events raised by an action wait until it has finished
            self._dispatching = True
            try:
                while self._events:
                    self._fire(*self._events.popleft())
            finally:
                self._dispatching = False
        return self.said[start:]

    def _fire(self, trigger: str, payload: Any) -> None:
        state = self.state
        row = lookup(state, trigger)
        if isinstance(payload, Frame):
            self.frame = payload
        try:
            target = getattr(self, f"on_{row.action}")(payload) or STAY
        except TransitionError:
            raise
        except Exception as exc:  # one bad input never kills the dialogue
            log.exception("action %s failed in state %s", row.action, state)
            self._say(self.nlg.error(str(exc) or type(exc).__name__))
            target = STAY
        allowed = target in row.targets or (target == state and STAY in row.targets)
        if not allowed:
            raise TransitionError(
                f"{row.action} chose {target!r} from {state!r}; the table allows {row.targets}"
            )
        new = state if target == STAY else State(target)
        self.history.append((state, trigger, row.action, new))
        log.debug("%s --%s/%s--> %s", state, trigger, row.action, new)
        self.state = new

    # ------------------------------------------------------------------ speaking
    def _say(self, text: str) -> None:
        if not text:
            return
        self.said.append(text)
        if self.on_say is not None:
            self.on_say(text)

    def _ask(self, text: str, question: str | None = None) -> None:
        """Say ``text`` and remember its ``question`` (default: all of it) to ask again after
        "pardon?", a greeting or a misunderstanding."""
        self.question = text if question is None else question
        self._say(text)

    def _greet(self) -> None:
        """The session's introduction and first question; only the question is asked again."""
        introduction = self.nlg.introduction()
        question = self.nlg.opening_question()
        self._ask(f"{introduction} {question}", question)

    def _collect(self, action: Callable[[], Any]) -> list[str]:
        start = len(self.said)
        action()
        return self.said[start:]

    # ------------------------------------------------------------------ the frame
    def _slots(self) -> dict:
        return dict(self.frame.slots) if self.frame is not None else {}

    def _apply_frame(self) -> dict:
        """Say why each number of the utterance that cannot be used is refused (the value set
        before stays), then merge its slot values; returns what changed."""
        for data in self.frame.refused if self.frame is not None else ():
            refusal = Refusal.from_dict(data)
            slot = refusal.slot
            if slot == "number":
                slot = _SLOT_OF_STATE.get(self.state, "speed_mm_s")
            if slot not in QUANTITIES:
                slot = "number"
            kept = getattr(self.params, slot, None)
            self._say(self.nlg.refused(refusal.sentence(slot), slot, kept))
        return self._apply(self._slots())

    def _apply(self, slots: dict) -> dict:
        """Merge the slot values of an utterance into the task frame; returns what changed."""
        changes = {k: slots[k] for k in _VALUE_SLOTS if k in slots}
        number = slots.get("number")
        if number is not None and not changes:
            default = "speed_mm_s" if self.state == State.CONFIRM else None
            slot = _SLOT_OF_STATE.get(self.state, default)
            if slot in ("speed_mm_s", "point_spacing_mm"):
                changes[slot] = float(number)
            elif slot == "figurine" and figurine_value(number):
                changes[slot] = figurine_value(number)
        adjust = slots.get("adjust")
        if adjust in _ADJUST and not changes:
            which = slots.get("parameter", "speed_mm_s")
            if which not in ("speed_mm_s", "point_spacing_mm"):
                which = "speed_mm_s"
            current = getattr(self.params, which)
            if current is None:
                self._say(self.nlg.nothing_to_adjust(which))
            else:
                changes[which] = round(current * _ADJUST[adjust], 1)
        known = self.skills.figurines()
        if "figurine" in changes and changes["figurine"] not in known:
            self._say(self.nlg.unknown_figurine(changes.pop("figurine"), known))
        for slot in ("speed_mm_s", "point_spacing_mm"):
            if slot in changes and not admissible(slot, changes[slot]):  # a GUI's value, say
                value = changes.pop(slot)
                finite = float(value) if _finite(value) else None
                self._say(self.nlg.refused(Refusal(slot, finite).sentence(), slot, None))
        changes = {k: v for k, v in changes.items() if getattr(self.params, k) != v}
        if self.asking in changes:
            self.asking = None
        if changes:
            try:
                self.params = TaskParameters(**{**self.params.model_dump(), **changes})
            except ValidationError as exc:
                self._say(self.nlg.cannot_use(exc.errors()[0]["msg"]))
                return {}
        return changes

    def _clear(self, *slots: str) -> None:
        self.params = self.params.model_copy(update=dict.fromkeys(slots))

    def _task(self) -> str | None:
        return task_name(self.params.figurine) if self.params.figurine else None

    def _task_of(self, outcome: SkillOutcome) -> str:
        """The task (or recording label) a skill worked on: the outcome's, else the frame's."""
        return outcome.task or self._task() or ""

    def _learned(self) -> bool:
        task = self._task()
        return task is not None and self.skills.is_learned(task)

    # ------------------------------------------------------------------ the next step
    def _advance(self, kind: ProposalKind = "execute", start_phase: float = 0.0) -> str:
        """Ask for the next missing slot (or one asked again), or validate and propose the
        motion ``kind`` (see :meth:`_propose`)."""
        p = self.params
        known = self.skills.figurines()
        if p.figurine is None:
            self._ask(self.nlg.ask_for("figurine", list(known)))
            return State.CHOOSE_TASK
        if self.after_choice == "teach":
            self.after_choice = None
            return self._begin_teaching()
        if p.part is None:
            self._ask(self.nlg.ask_for("part", known.get(p.figurine, [])))
            return State.FILL_PART
        if self.after_choice == "adapt":
            self.after_choice = None
            if self._learned():
                return self._begin_adapting(p.part)
            self._say(self.nlg.not_learned(p.figurine, reteach=True))
        if p.glue_type is None:
            self._ask(self.nlg.ask_for("glue_type"))
            return State.FILL_GLUE_TYPE
        if p.glue_type == "point" and p.point_spacing_mm is None:
            self._ask(self.nlg.ask_for("point_spacing_mm"))
            return State.FILL_SPACING
        if p.speed_mm_s is None:
            self._ask(self.nlg.ask_for("speed_mm_s"))
            return State.FILL_SPEED
        if self.asking is not None:  # a value was refused: ask for it again (the old one stays)
            self._ask(self.nlg.ask_for(self.asking))
            return _FILL_STATE[self.asking]
        report = self.skills.validate(p)
        if not report.ok:
            return self._explain(report.violations)
        self.last_valid = p
        if not self._learned():
            return self._propose("teach")
        return self._propose(kind, start_phase)

    def _propose(self, kind: ProposalKind, start_phase: float = 0.0) -> str:
        """Ask the question that must be answered before the motion ``kind`` (stating every
        value, and where on the path it begins); the motion starts in :meth:`on_confirmed`."""
        p = self.params
        stopped = self.stopped_at[0] if self.stopped_at is not None else None
        question = {
            "teach": lambda: self.nlg.not_learned(p.figurine or ""),
            "execute": lambda: self.nlg.propose(p),
            "resume": lambda: self.nlg.propose_resume(p, start_phase),
            "restart": lambda: self.nlg.propose_restart(p, stopped),
            "resume_or_restart": lambda: self.nlg.resume_or_restart(p, start_phase),
        }[kind]()
        self.proposal = Proposal(kind, p, question, start_phase)
        self._ask(question)
        return State.CONFIRM

    def _resume_phase(self) -> float | None:
        """Where the last stopped execution can be taken up, if it was of the task as set now
        (the speed may differ: the sample at a phase does not depend on it)."""
        if self.stopped_at is None:
            return None
        phase, was = self.stopped_at
        same = ("figurine", "part", "glue_type", "point_spacing_mm")
        return phase if all(getattr(was, k) == getattr(self.params, k) for k in same) else None

    def _next_motion(self, intent: str) -> tuple[ProposalKind, float]:
        """The motion an operator's command asks for: the rest of a stopped execution
        ("continue"), all of it ("start again"), or the question which, when unclear."""
        phase = self._resume_phase()
        if phase is None:
            if intent == "resume":
                self._say(self.nlg.nothing_to_resume())
            return "execute", 0.0
        if intent == "resume":
            return "resume", phase
        if intent == "restart":
            return "restart", 0.0
        return "resume_or_restart", phase

    def _explain(self, violations) -> str:
        """Say why the task is refused and go where the first faulty value is asked again."""
        glue = self.params.glue_type
        recs = self.skills.recommend(glue, self.params.figurine) if glue else []
        wrong = {v.path for v in violations}
        self.pending = [r for r in recs if r.parameter in wrong]
        slot = violations[0].path
        kept = getattr(self.last_valid, slot, None) if slot in _FILL_STATE else None
        if kept is not None and slot != "glue_type" and self.last_valid.glue_type != glue:
            kept = None  # a speed or spacing valid for another glue type is no fallback
        self._say(self.nlg.violations(violations, recs))
        if slot in _FILL_STATE:
            if kept is None:
                self._clear(slot)
                if slot == "glue_type":
                    self._clear("point_spacing_mm")
            else:  # the last valid value stays, and the question is asked again
                self.params = self.params.model_copy(update={slot: kept})
                self.asking = slot
                self._say(self.nlg.refused("", slot, kept).strip())
            self.question = self.nlg.ask_for(slot)
            return _FILL_STATE[slot]
        return State.STOPPED

    def _start_execution(self, start_phase: float = 0.0) -> str:
        """The one place a motion starts (called only for an accepted :class:`Proposal`)."""
        self.running, self.stopped_at = self.params, None
        self._say(self.nlg.announce(self.params, "progressive", rest=start_phase > 0))
        self.runner(
            "execute",
            self.skills.execute,
            self._task(),
            self.params,
            self.skills.stops,
            start_phase,
        )
        return State.EXECUTING

    def _begin_teaching(self) -> str:
        self.demo_kind, self.demo = "full", None
        self._ask(self.nlg.teaching_started())
        return State.TEACHING

    def _begin_adapting(self, part: str) -> str:
        self.demo_kind, self.demo, self.adapt_part = "partial", None, part
        self._ask(self.nlg.adapting(part))
        return State.ADAPTING

    def _recommendations(
        self, glue: GlueType | None, parameter: str | None
    ) -> list[Recommendation]:
        recs = self.skills.recommend(glue, self.params.figurine) if glue else []
        if parameter in ("speed_mm_s", "point_spacing_mm"):
            recs = [r for r in recs if r.parameter == parameter]
        return recs

    def _accept(self) -> str:
        recs = self.pending
        changes: dict[str, Any] = {r.parameter: r.value for r in recs}
        if recs:
            changes["glue_type"] = recs[0].glue_type
        self.pending = []
        self.asking = None
        changed = self._apply(changes)
        self._say(self.nlg.noted(changed) if changed else self.nlg.acknowledge())
        return self._advance()

    # ------------------------------------------------------------------ actions
    # Each on_<action> is named in the transition table; it returns the next state or STAY.

    def on_restart_session(self, _):
        self.reset()
        self._greet()
        return State.GREETING

    def on_session_over(self, _):
        self._say(self.nlg.session_over())

    def on_executed(self, outcome: SkillOutcome):
        self.stopped_at = None
        self._ask(self.nlg.executed(self.running or self.params, outcome.details))
        return State.REPEAT_OR_FINISH

    def on_note_for_next_time(self, _):
        changes = self._apply_frame()
        if changes:
            self._say(self.nlg.next_time(changes))

    def on_busy(self, _):
        self._say(self.nlg.busy(self.state))

    def on_end_teaching(self, _):
        return self._record(self.params.figurine)

    def on_end_adapting(self, _):
        return self._record(f"{self.params.figurine}/{self.adapt_part}")

    def _record(self, label: str):
        """Have the skill server take the demonstration ``label`` (in a worker thread)."""
        self.runner("record", self.skills.record, label)
        return State.RECORDING

    def on_recorded(self, outcome: SkillOutcome):
        """Ask whether to keep the demonstration just taken."""
        demo: Demonstration = outcome.details["demonstration"]
        self.demo = demo
        self._ask(self.nlg.demonstration_received(demo.n_samples, demo.duration))
        return State.CONFIRM_DEMONSTRATION

    def on_recording_failed(self, outcome: SkillOutcome):
        self._say(self.nlg.recording_failed(outcome.message))
        return State.ADAPTING if self.demo_kind == "partial" else State.TEACHING

    def on_cancel_teaching(self, _):
        self.demo = self.demo_kind = None
        self._say(self.nlg.no_teaching())
        return self._advance()

    def on_already_teaching(self, _):
        self._say(self.nlg.already_teaching())

    def on_learn_demonstration(self, _):
        self._say(self.nlg.learning_now())
        if self.demo_kind == "partial":
            self.runner("adapt", self.skills.adapt, self._task(), self.demo)
        else:
            params = self.params.model_copy(update={"task": self._task()})
            self.runner("teach", self.skills.teach, self._task(), self.demo, params)
        return State.LEARNING

    def on_reject_demonstration(self, _):
        self.demo = None
        self._say(self.nlg.demonstration_forgotten())
        return State.ADAPTING if self.demo_kind == "partial" else State.TEACHING

    def on_learned(self, outcome: SkillOutcome):
        self.demo = self.demo_kind = None
        self._say(self.nlg.learned(self._task_of(outcome), outcome.details.get("n_kernels", 0)))
        return self._advance()

    def on_adapted(self, outcome: SkillOutcome):
        self.demo = self.demo_kind = None
        d = outcome.details
        new = len(d.get("new_kernels", []))
        old = len(d.get("relearned_kernels", [])) - new
        self._say(self.nlg.adapted(self.adapt_part or "part", new, old, d.get("n_kernels", 0)))
        return self._advance()

    def on_learning_failed(self, outcome: SkillOutcome):
        self._say(self.nlg.show_again(outcome.message))
        return State.ADAPTING if outcome.skill == "adapt" else State.TEACHING

    def on_loaded(self, outcome: SkillOutcome):
        self._say(self.nlg.loaded(self._task_of(outcome)))
        return self._advance()

    def on_load_failed(self, outcome: SkillOutcome):
        self._say(self.nlg.cannot_load(outcome.message))
        self._clear("figurine")
        self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
        return State.CHOOSE_TASK

    def on_confirmed(self, _):
        """The answer to a proposal: the motion it stated starts, or a changed value is
        proposed again, or an either-or question is asked again."""
        proposal, intent = self.proposal, self.frame.intent if self.frame else "affirm"
        refused = bool(self.frame is not None and self.frame.refused)
        if self._apply_frame() or refused or proposal is None:
            return self._advance(*self._next_motion(intent))
        chosen = proposal.accepts(intent, self.params)
        if chosen is None:
            if proposal.kind == "resume_or_restart" and proposal.params == self.params:
                self._ask(self.nlg.which_of_two())
                return State.CONFIRM
            return self._advance(*self._next_motion(intent))
        self.proposal = None  # used up: a second yes starts nothing
        if chosen == "teach":
            return self._begin_teaching()
        return self._start_execution(proposal.start_phase if chosen == "resume" else 0.0)

    def on_what_to_change(self, _):
        self.proposal = None
        self._ask(self.nlg.what_to_change())

    def on_accept_or_reask(self, payload):
        if self.pending or (
            self.frame is not None and self.frame.intent == "accept_recommendation"
        ):
            return self.on_accept_recommendation(payload)
        if self.asking is not None and getattr(self.params, self.asking) is not None:
            self.asking = None  # yes: the value that stayed is fine
        changes = self._apply_frame()
        if changes:
            self._say(self.nlg.noted(changes))
        return self._advance()

    def on_reask(self, _):
        self.pending = []  # a "no" declines what was recommended
        self._ask(self.question or self.nlg.expected(self.state))

    def on_ask_task(self, _):
        self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
        return State.CHOOSE_TASK

    def on_goodbye(self, _):
        self._say(self.nlg.goodbye())
        return State.FINISHED

    def on_set_parameters(self, _):
        slots = self._slots()
        changes = self._apply_frame()
        corrected = self.frame is not None and self.frame.intent == "correct"
        if changes:
            self._say(self.nlg.noted(changes, corrected=corrected))
        elif "parameter" in slots:  # "change the speed" without a value
            slot = slots["parameter"]
            if slot in _FILL_STATE:
                self._clear(slot)
        return self._advance()

    def on_switch_task(self, _):
        slots = self._slots()
        if "figurine" not in slots:
            self._clear("figurine")
        changes = self._apply_frame()
        if changes.get("figurine"):
            self._say(self.nlg.switched(changes["figurine"]))
        return self._advance()

    def on_reconfigure(self, _):
        self._clear("part", "glue_type", "point_spacing_mm", "speed_mm_s")
        self.pending = []
        self._say(self.nlg.reconfiguring())
        changes = self._apply_frame()
        if changes:
            self._say(self.nlg.noted(changes))
        return self._advance()

    def on_recommend(self, _):
        slots = self._slots()
        glue = slots.get("glue_type") or self.params.glue_type
        parameter = slots.get("parameter")
        if glue is None:
            texts = [
                self.nlg.recommendation(self._recommendations(g, parameter), offer=False)
                for g in ("continuous", "point")
            ]
            self._say(self.nlg.which_glue_type(texts))
            return STAY
        recs = self._recommendations(glue, parameter)
        self.pending = recs
        self._say(self.nlg.recommendation(recs, offer=bool(recs)))

    def on_accept_recommendation(self, _):
        if not self.pending:
            glue = self._slots().get("glue_type") or self.params.glue_type
            if glue is None:
                self._ask(self.nlg.which_glue_type())
                return State.FILL_GLUE_TYPE
            self.pending = self._recommendations(glue, self._slots().get("parameter"))
        return self._accept()

    def on_execute(self, _):
        """A command to glue, again, or on from where it stopped: proposed, never started."""
        self._apply_frame()
        return self._advance(*self._next_motion(self.frame.intent if self.frame else "execute"))

    def on_derive_task(self, _):
        """ "The rabbit is the bear with another head": the rabbit's task starts as a copy of
        the bear's, then the part named is re-taught."""
        slots = self._slots()
        named = slots.get("figurines", [])
        if len(named) < 2:
            return self.on_switch_task(_)
        source, target = named[0], named[1]
        if slots.get("derive_order") != "source_first":
            source, target = target, source
        known = self.skills.figurines()
        for figurine in (source, target):
            if figurine not in known:
                self._say(self.nlg.unknown_figurine(figurine, known))
                return self._advance()
        part = slots.get("part")
        self.params = self.params.model_copy(
            update={"figurine": target, "part": part or self.params.part, "task": None}
        )
        self.stopped_at = None
        if self.skills.is_learned(task_name(target)):
            self._say(self.nlg.already_learned(target))
            return self._advance()
        if not self.skills.is_learned(task_name(source)):
            self._say(self.nlg.not_learned(source, reteach=True))
            return self._advance()
        self.skills.derive(task_name(target), task_name(source), self.params)
        self._say(self.nlg.derived(target, source))
        return self._begin_adapting(part) if part else self._advance()

    def on_start_teaching(self, _):
        self._apply_frame()
        if self.params.figurine is None:
            self.after_choice = "teach"
            self._ask(self.nlg.which_figurine_to_teach(self.skills.figurines()))
            return State.CHOOSE_TASK
        return self._begin_teaching()

    def on_start_adapting(self, _):
        self._apply_frame()
        if self.params.figurine is not None and not self._learned():
            self._say(self.nlg.not_learned(self.params.figurine, reteach=True))
            return self._advance()
        if self.params.part is None or self.params.figurine is None:
            self.after_choice = "adapt"
            return self._advance()
        return self._begin_adapting(self.params.part)

    def on_load_model(self, _):
        self._apply_frame()
        if self.params.figurine is None:
            self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
            return State.CHOOSE_TASK
        self.runner("load", self.skills.load, self._task())
        return State.LOADING

    def on_greet(self, _):
        # greet back briefly, then the pending question alone (never the whole introduction)
        self._say(self.nlg.hello())
        if self.question:
            self._say(self.question)

    def on_stop(self, payload):
        reason = "the operator said stop"
        self.skills.stop(reason)
        was = self.state
        self.demo = self.demo_kind = None
        self.after_choice = None
        if was == State.FINISHED:
            return State.FINISHED
        self._ask(self.nlg.stopped())
        return State.STOPPED

    def on_alarm(self, alarm: Alarm):
        self.skills.stop(f"alarm: {alarm.kind}")
        self.demo = self.demo_kind = None
        self._ask(self.nlg.alarm(alarm.source, alarm.message))
        return State.STOPPED

    def on_execution_stopped(self, outcome: SkillOutcome):
        done, phase = outcome.details.get("samples"), outcome.details.get("phase_end")
        if done == 0:
            self._say(self.nlg.stopped_before_moving())
        elif done and phase is not None and 0 < phase < 1 and self.running is not None:
            self.stopped_at = (float(phase), self.running)
            self._say(self.nlg.stopped_after(phase))
        return State.STOPPED

    def on_execution_failed(self, outcome: SkillOutcome):
        if outcome.report is not None and outcome.report.violations:
            return self._explain(outcome.report.violations)
        self._ask(self.nlg.error(outcome.message) + " " + self.nlg.stopped())
        return State.STOPPED

    def on_late_outcome(self, outcome: SkillOutcome):
        log.info(
            "%s outcome arrived in state %s: ok=%s %s",
            outcome.skill,
            self.state,
            outcome.ok,
            outcome.message,
        )
        if outcome.ok and outcome.skill in ("teach", "adapt"):
            self._say(self.nlg.learned_late(outcome.skill, self._task_of(outcome)))
        elif outcome.ok and outcome.skill == "record":
            # the stop came while the demonstration was being taken: it is not kept, say so
            _, _, part = self._task_of(outcome).partition("/")  # "figurine_one/head": a part
            self._say(self.nlg.demonstration_not_kept(part))

    def on_inform(self, _):
        intent = self.frame.intent if self.frame is not None else "help"
        if intent == "help":
            self._say(self.nlg.expected(self.state))
        elif intent == "say_again":
            self._say(self.question or self.nlg.expected(self.state))
        elif intent == "list_tasks":
            names = self.skills.learned_tasks(limit=_LISTED_TASKS)
            self._say(self.nlg.list_tasks(names, total=self.skills.count_learned()))
        elif intent == "thanks":
            self._say(self.nlg.welcome())
        else:
            self._say(self._status_sentence())

    def _status_sentence(self) -> str:
        rule = self.frame.rule if self.frame is not None else None
        if rule == "status_glue":
            return self.nlg.glue_left(self.skills.glue_level_ml())
        if rule in ("status_configuration", "status_parameter"):  # "what is the current speed"
            return self.nlg.configuration(self.params)
        if rule == "status_glue_points":
            return self.nlg.glue_points(self.skills.glue_points(self.params), self.params)
        return self.nlg.status(self.state, self.params, self.skills.count_learned())

    def on_not_understood(self, _):
        self._say(self.nlg.not_understood())
        if self.question:
            self._say(self.question)


def _finite(value: object) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)
