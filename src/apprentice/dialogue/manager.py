"""The dialogue manager: a finite-state, multi-slot frame manager over the skill server.

:class:`DialogueManager` is the synchronous core. It holds the current state (one of
:data:`~apprentice.dialogue.states.STATES`) and the task frame (a
:class:`~apprentice.messages.TaskParameters` being filled), and reacts to four kinds of input:

* NLU frames (:class:`~apprentice.dialogue.frame.Frame`) and GUI buttons
  (:class:`~apprentice.dialogue.frame.GuiCommand`), whose intent is the trigger;
* skill-server events (:class:`~apprentice.messages.SkillEvent`): ``<skill>_done``, ``_failed``,
  ``_stopped``, with the outcome read from the skill server;
* watchdog alarms (:class:`~apprentice.messages.Alarm`): the ``alarm`` trigger.

Every reaction is a row of :data:`~apprentice.dialogue.states.TRANSITIONS`: the row's action
(``on_<action>`` below) speaks through the NLG and returns the next state, which must be one of
the row's targets. The manager asks for missing slots one at a time, accepts several at once and
corrections at any point, validates the complete task with the knowledge base (through the skill
server) before proposing it, explains violations with the recommended values, and offers those
values for a yes.

:class:`apprentice.dialogue.unit.DialogueUnit` puts the manager on the bus.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from typing import Any

from pydantic import ValidationError

from apprentice.dialogue.frame import Frame, GuiCommand
from apprentice.dialogue.lexicon import figurine_value
from apprentice.dialogue.nlg import NLG, figurine_name, task_phrase
from apprentice.dialogue.states import START, STAY, lookup
from apprentice.messages import Alarm, Recommendation, SkillEvent, TaskParameters
from apprentice.skills import SkillOutcome, SkillServer, task_name

__all__ = ["DialogueManager", "TransitionError", "run_now"]

log = logging.getLogger(__name__)

Runner = Callable[..., None]
"""``runner(skill, function, *args)`` runs a skill; its outcome comes back as a SkillEvent."""

#: the state that asks for each slot
_FILL_STATE = {
    "figurine": "choose_task",
    "part": "fill_part",
    "glue_type": "fill_glue_type",
    "point_spacing_mm": "fill_spacing",
    "speed_mm_s": "fill_speed",
}
_SLOT_OF_STATE = {v: k for k, v in _FILL_STATE.items()}
_VALUE_SLOTS = tuple(_FILL_STATE)
_ADJUST = {"increase": 1.25, "decrease": 0.8}
_EXPECTED = {
    "greeting": ["a figurine to work on"],
    "choose_task": ["a figurine: the bear or the rabbit"],
    "fill_part": ["a part: the outline, the head or the body"],
    "fill_glue_type": ["continuous or point gluing"],
    "fill_spacing": ["the distance between glue points, in millimetres"],
    "fill_speed": ["a speed in millimetres per second", "'what do you recommend'"],
    "confirm": ["yes", "no", "a change"],
    "executing": ["'stop'"],
    "teaching": ["'stop teaching' when you are done"],
    "adapting": ["'stop teaching' when you are done"],
    "recording": ["a moment of patience"],
    "confirm_demonstration": ["yes to learn it", "no to show it again"],
    "loading": ["a moment of patience"],
    "learning": ["a moment of patience"],
    "repeat_or_finish": ["'again'", "'that is all'", "a new task"],
    "stopped": ["'restart'", "'reconfigure'", "a new task"],
    "finished": ["'hello' to start again"],
}


#: what the manager is doing in each state, for "what are you doing?"
_DOING = {
    "greeting": "We have just started.",
    "choose_task": "I am waiting for you to choose a figurine.",
    "fill_part": "I am waiting to hear which part to glue.",
    "fill_glue_type": "I am waiting to hear whether to glue continuously or in points.",
    "fill_spacing": "I am waiting to hear how far apart the glue points go.",
    "fill_speed": "I am waiting to hear the gluing speed.",
    "confirm": "I am waiting for your go-ahead.",
    "teaching": "I am in teaching mode, recording your demonstration.",
    "adapting": "I am recording the part you are re-teaching.",
    "recording": "I am taking the demonstration you have just given me.",
    "confirm_demonstration": "I am waiting to know whether to learn your demonstration.",
    "learning": "I am learning from your demonstration.",
    "loading": "I am loading a learned task.",
    "repeat_or_finish": "I have finished the task and wait to know whether to repeat it.",
    "stopped": "I am stopped.",
    "finished": "The session is over.",
}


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
    skills : SkillServer
        The one door to the robot and the knowledge base.
    nlg : NLG, optional
        Sentence generator (seeded, so sessions replay identically).
    runner : callable, optional
        How skills run (see :data:`Runner`); by default at once, in the caller's thread.
    on_say : callable, optional
        Called with every sentence the manager says.

    Attributes
    ----------
    state : str
    params : TaskParameters
        The task frame being filled.
    history : list of tuple
        ``(state, trigger, action, next_state)`` for every transition taken.
    said : list of str
        Everything said, in order.
    """

    def __init__(
        self,
        skills: SkillServer,
        nlg: NLG | None = None,
        runner: Runner | None = None,
        on_say: Callable[[str], None] | None = None,
        confirm_motion: bool = False,
    ):
        #: Ask for the go-ahead before every execution, also after "execute the task" or "do
        #: it again" with every parameter known (spoken input: a misheard command must never
        #: move the arm unconfirmed).
        self.confirm_motion = confirm_motion
        self.skills = skills
        self.nlg = nlg or NLG()
        self.runner = runner or run_now(self)
        self.on_say = on_say
        self.history: list[tuple[str, str, str, str]] = []
        self.said: list[str] = []
        self._events: deque[tuple[str, Any]] = deque()
        self._dispatching = False
        self.reset()

    def reset(self) -> None:
        """Back to the greeting with an empty frame."""
        self.state = START
        self.params = TaskParameters()
        self.pending: list[Recommendation] = []
        self.after_choice: str | None = None
        self.proposal: str | None = None
        self.demo = None
        self.demo_kind: str | None = None
        self.adapt_part: str | None = None
        self.question = ""
        self.frame: Frame | None = None

    # ------------------------------------------------------------------ input
    def start(self) -> list[str]:
        """Open the session: say the greeting."""
        return self._collect(lambda: self._ask(self.nlg.greeting()))

    def handle(self, message: Frame | GuiCommand | SkillEvent | Alarm) -> list[str]:
        """React to one input; returns what was said (including what queued events said).

        Raises
        ------
        TypeError
            If ``message`` is of another type.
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
        new = state if target == STAY else target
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

    def _ask(self, text: str) -> None:
        """Say a question and remember it (for "pardon?" and after a misunderstanding)."""
        self.question = text
        self._say(text)

    def _collect(self, action: Callable[[], Any]) -> list[str]:
        start = len(self.said)
        action()
        return self.said[start:]

    # ------------------------------------------------------------------ the frame
    def _slots(self) -> dict:
        return dict(self.frame.slots) if self.frame is not None else {}

    def _apply(self, slots: dict) -> dict:
        """Merge the slot values of an utterance into the task frame; returns what changed."""
        changes = {k: slots[k] for k in _VALUE_SLOTS if k in slots}
        number = slots.get("number")
        if number is not None and not changes:
            slot = _SLOT_OF_STATE.get(self.state, "speed_mm_s" if self.state == "confirm" else None)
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
                self._say(f"There is no {'speed' if which == 'speed_mm_s' else 'spacing'} set yet.")
            else:
                changes[which] = round(current * _ADJUST[adjust], 1)
        known = self.skills.figurines()
        if "figurine" in changes and changes["figurine"] not in known:
            self._say(
                f"I do not know {figurine_name(changes.pop('figurine'))}. I know "
                + " and ".join(figurine_name(f) for f in known)
                + "."
            )
        for slot in ("speed_mm_s", "point_spacing_mm"):
            if slot in changes and not changes[slot] > 0:
                self._say(
                    f"The {'speed' if slot == 'speed_mm_s' else 'spacing'} must be more than zero."
                )
                del changes[slot]
        changes = {k: v for k, v in changes.items() if getattr(self.params, k) != v}
        if changes:
            try:
                self.params = TaskParameters(**{**self.params.model_dump(), **changes})
            except ValidationError as exc:
                self._say(f"I cannot use that: {exc.errors()[0]['msg']}.")
                return {}
        return changes

    def _clear(self, *slots: str) -> None:
        self.params = self.params.model_copy(update=dict.fromkeys(slots))

    def _task(self) -> str | None:
        return task_name(self.params.figurine) if self.params.figurine else None

    def _learned(self) -> bool:
        task = self._task()
        return task is not None and task in self.skills.learned_tasks()

    # ------------------------------------------------------------------ the next step
    def _advance(self, execute: bool = False) -> str:
        """Ask for the next missing slot, or validate and propose (or start) the task."""
        p = self.params
        known = self.skills.figurines()
        if p.figurine is None:
            self._ask(self.nlg.ask_for("figurine", list(known)))
            return "choose_task"
        if self.after_choice == "teach":
            self.after_choice = None
            return self._begin_teaching()
        if p.part is None:
            self._ask(self.nlg.ask_for("part", known.get(p.figurine, [])))
            return "fill_part"
        if self.after_choice == "adapt":
            self.after_choice = None
            return self._begin_adapting(p.part)
        if p.glue_type is None:
            self._ask(self.nlg.ask_for("glue_type"))
            return "fill_glue_type"
        if p.glue_type == "point" and p.point_spacing_mm is None:
            self._ask(self.nlg.ask_for("point_spacing_mm"))
            return "fill_spacing"
        if p.speed_mm_s is None:
            self._ask(self.nlg.ask_for("speed_mm_s"))
            return "fill_speed"
        report = self.skills.validate(p)
        if not report.ok:
            return self._explain(report.violations)
        if not self._learned():
            self.proposal = "teach"
            self._ask(
                f"I have not learned to glue {figurine_name(p.figurine)} yet. "
                "Shall we start teaching mode?"
            )
            return "confirm"
        if execute and not self.confirm_motion:
            return self._start_execution()
        self.proposal = "execute"
        self._ask(self.nlg.propose(p))
        return "confirm"

    def _explain(self, violations) -> str:
        """Say why the task is refused and go where the first faulty value is asked again."""
        glue = self.params.glue_type
        recs = self.skills.recommend(glue, self.params.figurine) if glue else []
        wrong = {v.path for v in violations}
        self.pending = [r for r in recs if r.parameter in wrong]
        self._say(self.nlg.violations(violations, recs))
        slot = violations[0].path
        if slot in _FILL_STATE:
            self._clear(slot)
            if slot == "glue_type":
                self._clear("point_spacing_mm")
            self.question = self.nlg.ask_for(slot)
            return _FILL_STATE[slot]
        return "stopped"

    def _start_execution(self) -> str:
        self._say(self.nlg.announce(self.params, "progressive"))
        self.runner("execute", self.skills.execute, self._task(), self.params, self.skills.stops)
        return "executing"

    def _begin_teaching(self) -> str:
        self.demo_kind, self.demo = "full", None
        self._ask(self.nlg.teaching_started())
        return "teaching"

    def _begin_adapting(self, part: str) -> str:
        self.demo_kind, self.demo, self.adapt_part = "partial", None, part
        self._ask(self.nlg.adapting(part))
        return "adapting"

    def _recommendations(self, glue: str | None, parameter: str | None) -> list[Recommendation]:
        recs = self.skills.recommend(glue, self.params.figurine) if glue else []
        if parameter in ("speed_mm_s", "point_spacing_mm"):
            recs = [r for r in recs if r.parameter == parameter]
        return recs

    def _accept(self) -> str:
        recs = self.pending
        changes = {r.parameter: r.value for r in recs}
        if recs:
            changes["glue_type"] = recs[0].glue_type
        self.pending = []
        changed = self._apply(changes)
        self._say(self.nlg.noted(changed) if changed else self.nlg.acknowledge())
        return self._advance()

    # ------------------------------------------------------------------ actions
    # Each on_<action> is named in the transition table; it returns the next state or STAY.

    def on_restart_session(self, _):
        self.reset()
        self._ask(self.nlg.greeting())
        return "greeting"

    def on_session_over(self, _):
        self._say("The session is over. Say hello to start a new one.")

    def on_executed(self, outcome: SkillOutcome):
        self._ask(self.nlg.executed(self.params, outcome.details))
        return "repeat_or_finish"

    def on_note_for_next_time(self, _):
        changes = self._apply(self._slots())
        if changes:
            self._say(f"I will use {self.nlg.noted(changes).rstrip('.').lower()} next time.")

    def on_busy(self, _):
        doing = {
            "learning": "I am still learning",
            "loading": "I am still loading the task",
            "recording": "I am still taking your demonstration",
        }
        self._say(
            doing.get(self.state, "I am gluing right now") + ". Say 'stop' if you want me to stop."
        )

    def on_end_teaching(self, _):
        return self._record(self.params.figurine)

    def on_end_adapting(self, _):
        return self._record(f"{self.params.figurine}/{self.adapt_part}")

    def _record(self, label: str):
        """Have the skill server take the demonstration ``label`` (in a worker thread)."""
        self.runner("record", self.skills.record, label)
        return "recording"

    def on_recorded(self, outcome: SkillOutcome):
        """Ask whether to keep the demonstration just taken."""
        self.demo = outcome.details["demonstration"]
        self._ask(self.nlg.demonstration_received(self.demo.n_samples, self.demo.duration))
        return "confirm_demonstration"

    def on_recording_failed(self, outcome: SkillOutcome):
        self._say(f"I could not record a demonstration: {outcome.message}")
        return "adapting" if self.demo_kind == "partial" else "teaching"

    def on_cancel_teaching(self, _):
        self.demo = self.demo_kind = None
        self._say("Okay, no teaching then.")
        return self._advance()

    def on_already_teaching(self, _):
        self._say("We are in teaching mode already. Guide my glue head, then say 'stop teaching'.")

    def on_learn_demonstration(self, _):
        self._say("Learning it now.")
        if self.demo_kind == "partial":
            self.runner("adapt", self.skills.adapt, self._task(), self.demo)
        else:
            params = self.params.model_copy(update={"task": self._task()})
            self.runner("teach", self.skills.teach, self._task(), self.demo, params)
        return "learning"

    def on_reject_demonstration(self, _):
        self.demo = None
        self._say(
            "Okay, I have forgotten it. Show me again, and say 'stop teaching' when you are done."
        )
        return "adapting" if self.demo_kind == "partial" else "teaching"

    def on_learned(self, outcome: SkillOutcome):
        self.demo = self.demo_kind = None
        self._say(self.nlg.learned(outcome.task, outcome.details.get("n_kernels", 0)))
        return self._advance()

    def on_adapted(self, outcome: SkillOutcome):
        self.demo = self.demo_kind = None
        d = outcome.details
        new = len(d.get("new_kernels", []))
        old = len(d.get("relearned_kernels", [])) - new
        self._say(self.nlg.adapted(self.adapt_part or "part", new, old, d.get("n_kernels", 0)))
        return self._advance()

    def on_learning_failed(self, outcome: SkillOutcome):
        self._say(self.nlg.error(outcome.message) + " Please show me again.")
        return "adapting" if outcome.skill == "adapt" else "teaching"

    def on_loaded(self, outcome: SkillOutcome):
        self._say(self.nlg.loaded(outcome.task))
        return self._advance()

    def on_load_failed(self, outcome: SkillOutcome):
        self._say(f"I cannot load that task: {outcome.message}")
        self._clear("figurine")
        self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
        return "choose_task"

    def on_confirmed(self, _):
        if self._apply(self._slots()):
            return self._advance()
        if self.proposal == "teach":
            return self._begin_teaching()
        return self._start_execution()

    def on_what_to_change(self, _):
        self.proposal = None
        self._ask("What shall I change?")

    def on_accept_or_reask(self, payload):
        if self.pending or (
            self.frame is not None and self.frame.intent == "accept_recommendation"
        ):
            return self.on_accept_recommendation(payload)
        changes = self._apply(self._slots())
        if changes:
            self._say(self.nlg.noted(changes))
        return self._advance()

    def on_reask(self, _):
        self.pending = []  # a "no" declines what was recommended
        self._ask(self.question or self.nlg.help(_EXPECTED.get(self.state, ())))

    def on_ask_task(self, _):
        self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
        return "choose_task"

    def on_execute_again(self, _):
        self._apply(self._slots())
        return self._advance(execute=True)

    def on_goodbye(self, _):
        self._say(self.nlg.goodbye())
        return "finished"

    def on_set_parameters(self, _):
        slots = self._slots()
        changes = self._apply(slots)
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
        changes = self._apply(slots)
        if changes.get("figurine"):
            self._say(f"Okay, {figurine_name(changes['figurine'])}.")
        return self._advance()

    def on_reconfigure(self, _):
        self._clear("part", "glue_type", "point_spacing_mm", "speed_mm_s")
        self.pending = []
        self._say("Okay, let us configure the task again.")
        changes = self._apply(self._slots())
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
            self._say(" ".join(texts) + " Which glue type do you want?")
            return STAY
        recs = self._recommendations(glue, parameter)
        self.pending = recs
        self._say(self.nlg.recommendation(recs, offer=bool(recs)))

    def on_accept_recommendation(self, _):
        if not self.pending:
            glue = self._slots().get("glue_type") or self.params.glue_type
            if glue is None:
                self._ask("For which glue type: continuous or point?")
                return "fill_glue_type"
            self.pending = self._recommendations(glue, self._slots().get("parameter"))
        return self._accept()

    def on_execute(self, _):
        self._apply(self._slots())
        return self._advance(execute=True)

    def on_start_teaching(self, _):
        self._apply(self._slots())
        if self.params.figurine is None:
            self.after_choice = "teach"
            self._ask(
                "Which figurine will you teach me: "
                + " or ".join(figurine_name(f) for f in self.skills.figurines())
                + "?"
            )
            return "choose_task"
        return self._begin_teaching()

    def on_start_adapting(self, _):
        self._apply(self._slots())
        if self.params.figurine is not None and not self._learned():
            self._say(
                f"I have not learned to glue {figurine_name(self.params.figurine)} yet, "
                "so there is nothing to re-teach."
            )
            return self._advance()
        if self.params.part is None or self.params.figurine is None:
            self.after_choice = "adapt"
            return self._advance()
        return self._begin_adapting(self.params.part)

    def on_load_model(self, _):
        self._apply(self._slots())
        if self.params.figurine is None:
            self._ask(self.nlg.ask_for("figurine", list(self.skills.figurines())))
            return "choose_task"
        self.runner("load", self.skills.load, self._task())
        return "loading"

    def on_greet(self, _):
        self._say("Hello!")
        # greet back, then repeat only the question (not the whole opening greeting)
        question = (
            self.question.split(". ", 1)[-1] if self.question.startswith("Hello") else self.question
        )
        if question:
            self._ask(question)

    def on_stop(self, payload):
        reason = "the operator said stop"
        self.skills.stop(reason)
        was = self.state
        self.demo = self.demo_kind = None
        self.after_choice = None
        if was == "finished":
            return "finished"
        self._ask(self.nlg.stopped())
        return "stopped"

    def on_alarm(self, alarm: Alarm):
        self.skills.stop(f"alarm: {alarm.kind}")
        self.demo = self.demo_kind = None
        self._ask(f"Alarm from the {alarm.source}: {alarm.message} " + self.nlg.stopped())
        return "stopped"

    def on_execution_stopped(self, outcome: SkillOutcome):
        done, planned = outcome.details.get("samples"), outcome.details.get("planned_samples")
        if done == 0:
            self._say("The robot had not started to move yet.")
        elif done and planned:
            self._say(f"The robot stopped after {100 * done / planned:.0f} percent of the path.")
        return "stopped"

    def on_execution_failed(self, outcome: SkillOutcome):
        if outcome.report is not None and outcome.report.violations:
            return self._explain(outcome.report.violations)
        self._ask(self.nlg.error(outcome.message) + " " + self.nlg.stopped())
        return "stopped"

    def on_late_outcome(self, outcome: SkillOutcome):
        log.info(
            "%s outcome arrived in state %s: ok=%s %s",
            outcome.skill,
            self.state,
            outcome.ok,
            outcome.message,
        )
        if outcome.ok and outcome.skill in ("teach", "adapt"):
            what = "learning" if outcome.skill == "teach" else "re-learning"
            self._say(
                f"By the way, I have finished {what} {task_phrase(outcome.task)}; it is stored."
            )
        elif outcome.ok and outcome.skill == "record":
            # the stop came while the demonstration was being taken: it is not kept, say so
            _, _, part = outcome.task.partition("/")  # "figurine_one/head" re-teaches a part
            again = f"reteach the {part}" if part else "start teaching"
            self._say(
                "The demonstration I was taking when you said stop is not kept; "
                f"say '{again}' to show it again."
            )

    def on_inform(self, _):
        intent = self.frame.intent if self.frame is not None else "help"
        if intent == "help":
            self._say(self.nlg.help(_EXPECTED.get(self.state, ())))
        elif intent == "say_again":
            self._say(self.question or self.nlg.help(_EXPECTED.get(self.state, ())))
        elif intent == "list_tasks":
            self._say(self.nlg.list_tasks(self.skills.learned_tasks()))
        elif intent == "thanks":
            self._say(self.nlg.welcome())
        else:
            self._say(self._status_sentence())

    def _status_sentence(self) -> str:
        rule = self.frame.rule if self.frame is not None else None
        if rule == "status_glue":
            return f"There are {self.skills.glue_level_ml():.1f} millilitres of glue left."
        if rule == "status_configuration":
            return self.nlg.configuration(self.params)
        if self.state == "executing":
            doing = self.nlg.announce(self.params, "progressive")
        else:
            doing = _DOING[self.state]
        learned = self.skills.status().get("learned") or []
        return (
            f"{doing} {self.nlg.configuration(self.params)} I know {len(learned)} learned "
            f"task{'s' if len(learned) != 1 else ''}."
        )

    def on_not_understood(self, _):
        self._say(self.nlg.not_understood())
        if self.question:
            self._say(self.question)
