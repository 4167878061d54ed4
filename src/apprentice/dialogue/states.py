"""The dialogue manager's states and transition table, as data.

A transition names the state(s) it leaves, the trigger that fires it, the manager's action (a
method of :class:`~apprentice.dialogue.manager.DialogueManager` called ``on_<action>``), and every
state the action may lead to (``"="`` means: stay where you are). The action decides among its
targets at run time -- "next" after a slot is filled is whichever slot is still missing -- and the
manager checks that the state it chose is one of them, so this table is a complete description
of the machine and the state diagram in ``docs/`` is drawn from it
(:mod:`apprentice.dialogue.diagram`).

Triggers are NLU intents (:data:`apprentice.dialogue.nlu.grammar.INTENTS`, GUI buttons map onto
the same names), ``"unknown"``, ``"alarm"`` (a watchdog alarm), and the skill server's outcomes
``"<skill>_done"``, ``"<skill>_failed"``, ``"<skill>_stopped"``.

Lookup order: the first row listing the current state explicitly, then the ``"*"`` rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

__all__ = [
    "CONFIGURE",
    "FILLING",
    "READY",
    "START",
    "STATES",
    "STAY",
    "TRANSITIONS",
    "State",
    "Transition",
    "lookup",
    "triggers",
]


class State(StrEnum):
    """The dialogue manager's states (a :class:`str`, so a state compares equal to its name)."""

    GREETING = "greeting"
    CHOOSE_TASK = "choose_task"
    FILL_PART = "fill_part"
    FILL_GLUE_TYPE = "fill_glue_type"
    FILL_SPACING = "fill_spacing"
    FILL_SPEED = "fill_speed"
    CONFIRM = "confirm"
    EXECUTING = "executing"
    TEACHING = "teaching"
    ADAPTING = "adapting"
    RECORDING = "recording"
    CONFIRM_DEMONSTRATION = "confirm_demonstration"
    LEARNING = "learning"
    LOADING = "loading"
    REPEAT_OR_FINISH = "repeat_or_finish"
    STOPPED = "stopped"
    FINISHED = "finished"


#: state -> what the manager is doing there (documentation and the diagram's tooltips)
STATES: dict[State, str] = {
    State.GREETING: "the session has begun; waiting for the operator's first words",
    State.CHOOSE_TASK: "asking which figurine (task) to work on",
    State.FILL_PART: "asking which part of the figurine to glue",
    State.FILL_GLUE_TYPE: "asking for continuous or point gluing",
    State.FILL_SPACING: "asking for the distance between glue points (point mode)",
    State.FILL_SPEED: "asking for the gluing speed",
    State.CONFIRM: "all parameters valid; asking whether to execute (or to teach a new task)",
    State.EXECUTING: "the robot is gluing; only a stop (or an alarm) interrupts",
    State.TEACHING: "teaching mode: the operator guides the arm along the whole path",
    State.ADAPTING: "partial re-teaching: the operator guides the arm along one part only",
    State.RECORDING: (
        "taking the demonstration the operator has just given (the arm's measurements)"
    ),
    State.CONFIRM_DEMONSTRATION: "a demonstration was recorded; asking whether to learn it",
    State.LEARNING: "learning (or re-learning a part of) a task from the demonstration",
    State.LOADING: "loading a learned task's model from the knowledge base",
    State.REPEAT_OR_FINISH: "the task is done; asking whether to repeat it or finish",
    State.STOPPED: "the robot was stopped (operator, alarm or error); waiting for what next",
    State.FINISHED: "the session is over",
}

START = State.GREETING
STAY = "="

#: the states a change of configuration may lead to (the next missing slot, the proposal, or an
#: error the knowledge base reports that no slot can fix)
CONFIGURE: tuple[State, ...] = (
    State.CHOOSE_TASK,
    State.FILL_PART,
    State.FILL_GLUE_TYPE,
    State.FILL_SPACING,
    State.FILL_SPEED,
    State.CONFIRM,
    State.TEACHING,
    State.ADAPTING,
    State.STOPPED,
)

#: what an operator may ask for while the robot is busy (answered with "one moment")
_COMMANDS = (
    "set_parameters",
    "correct",
    "execute",
    "restart",
    "resume",
    "repeat",
    "derive_task",
    "teach_start",
    "teach_stop",
    "adapt",
    "load_model",
    "switch_task",
    "reconfigure",
    "finish",
    "affirm",
    "deny",
    "greet",
    "ask_recommendation",
    "accept_recommendation",
)
#: the states that ask for one slot of the task frame
FILLING: tuple[State, ...] = (
    State.CHOOSE_TASK,
    State.FILL_PART,
    State.FILL_GLUE_TYPE,
    State.FILL_SPACING,
    State.FILL_SPEED,
)
#: the states where the robot is ready for a new command
READY: tuple[State, ...] = (
    State.GREETING,
    *FILLING,
    State.CONFIRM,
    State.REPEAT_OR_FINISH,
    State.STOPPED,
)


@dataclass(frozen=True)
class Transition:
    """One row of the transition table.

    Parameters
    ----------
    source : tuple of str
        States it leaves (``("*",)`` for every state).
    triggers : tuple of str
        Intents or events that fire it.
    action : str
        Name of the manager's handler (``on_<action>``).
    targets : tuple of str
        States the action may choose (``"="``: stay).
    """

    source: tuple[str, ...]
    triggers: tuple[str, ...]
    action: str
    targets: tuple[str, ...]

    def __post_init__(self):
        for s in (*self.source, *(t for t in self.targets if t != STAY)):
            if s != "*" and s not in STATES:
                raise ValueError(f"transition {self.action!r}: unknown state {s!r}")


def _t(source, triggers, action, targets) -> Transition:
    def as_tuple(v):
        return (v,) if isinstance(v, str) else tuple(v)

    return Transition(as_tuple(source), as_tuple(triggers), action, as_tuple(targets))


TRANSITIONS: tuple[Transition, ...] = (
    # --- the session's end is final
    _t(State.FINISHED, "greet", "restart_session", State.GREETING),
    _t(State.FINISHED, ("stop", "alarm"), "stop", State.FINISHED),
    _t(State.FINISHED, "*", "session_over", STAY),
    # --- while the robot glues, only a stop, an alarm or the outcome matter
    _t(State.EXECUTING, "execute_done", "executed", State.REPEAT_OR_FINISH),
    _t(State.EXECUTING, ("set_parameters", "correct"), "note_for_next_time", STAY),
    _t(
        State.EXECUTING,
        (
            "execute",
            "restart",
            "resume",
            "repeat",
            "derive_task",
            "teach_start",
            "adapt",
            "load_model",
            "switch_task",
            "reconfigure",
            "finish",
            "greet",
            "affirm",
            "deny",
        ),
        "busy",
        STAY,
    ),
    _t(State.EXECUTING, "ask_recommendation", "recommend", STAY),
    _t((State.TEACHING, State.ADAPTING), ("set_parameters", "correct"), "note_for_next_time", STAY),
    # --- teaching: the whole path, then a part of it
    _t(State.TEACHING, ("teach_stop", "finish", "affirm"), "end_teaching", State.RECORDING),
    _t(State.TEACHING, ("deny", "reconfigure"), "cancel_teaching", CONFIGURE),
    _t(State.TEACHING, "teach_start", "already_teaching", STAY),
    _t(State.ADAPTING, ("teach_stop", "finish", "affirm"), "end_adapting", State.RECORDING),
    _t(State.RECORDING, "record_done", "recorded", State.CONFIRM_DEMONSTRATION),
    _t(State.RECORDING, "record_failed", "recording_failed", (State.TEACHING, State.ADAPTING)),
    _t(State.ADAPTING, ("deny", "reconfigure"), "cancel_teaching", CONFIGURE),
    _t(
        State.CONFIRM_DEMONSTRATION,
        ("affirm", "accept_recommendation"),
        "learn_demonstration",
        State.LEARNING,
    ),
    _t(
        State.CONFIRM_DEMONSTRATION,
        "deny",
        "reject_demonstration",
        (State.TEACHING, State.ADAPTING),
    ),
    _t(State.LEARNING, "teach_done", "learned", CONFIGURE),
    _t(State.LEARNING, "adapt_done", "adapted", CONFIGURE),
    _t(
        State.LEARNING,
        ("teach_failed", "adapt_failed"),
        "learning_failed",
        (State.TEACHING, State.ADAPTING),
    ),
    # --- loading a learned model
    _t(State.LOADING, "load_done", "loaded", CONFIGURE),
    _t(State.LOADING, "load_failed", "load_failed", State.CHOOSE_TASK),
    _t((State.RECORDING, State.LEARNING, State.LOADING), _COMMANDS, "busy", STAY),
    # --- proposals and their answers: the only row that may start a motion
    _t(
        State.CONFIRM,
        ("affirm", "execute", "resume", "restart"),
        "confirmed",
        (State.EXECUTING, State.TEACHING, *CONFIGURE),
    ),
    _t(State.CONFIRM, "deny", "what_to_change", STAY),
    _t(FILLING, ("affirm", "accept_recommendation"), "accept_or_reask", CONFIGURE),
    _t(FILLING, "deny", "reask", STAY),
    _t(State.GREETING, ("affirm", "deny"), "ask_task", State.CHOOSE_TASK),
    _t(
        State.REPEAT_OR_FINISH,
        ("repeat", "affirm", "restart", "resume", "execute"),
        "execute",
        CONFIGURE,
    ),
    _t(State.REPEAT_OR_FINISH, ("deny", "finish"), "goodbye", State.FINISHED),
    _t(
        State.STOPPED,
        ("restart", "resume", "repeat", "affirm", "execute"),
        "execute",
        CONFIGURE,
    ),
    _t(State.STOPPED, "deny", "what_to_change", STAY),
    # --- configuring, from any state where the robot is ready
    _t(READY, ("set_parameters", "correct"), "set_parameters", CONFIGURE),
    _t(READY, "switch_task", "switch_task", CONFIGURE),
    _t(READY, "reconfigure", "reconfigure", CONFIGURE),
    _t(READY, "ask_recommendation", "recommend", STAY),
    _t(READY, "accept_recommendation", "accept_recommendation", CONFIGURE),
    _t(READY, ("execute", "restart", "resume", "repeat"), "execute", CONFIGURE),
    _t(READY, "derive_task", "derive_task", (State.ADAPTING, *CONFIGURE)),
    _t(READY, "teach_start", "start_teaching", (State.TEACHING, State.CHOOSE_TASK)),
    _t(READY, "adapt", "start_adapting", (State.ADAPTING, *CONFIGURE)),
    _t(READY, "load_model", "load_model", (State.LOADING, State.CHOOSE_TASK)),
    _t(READY, "finish", "goodbye", State.FINISHED),
    _t(READY, "greet", "greet", STAY),
    # --- anywhere
    _t("*", "stop", "stop", State.STOPPED),
    _t("*", "alarm", "alarm", State.STOPPED),
    _t("*", "execute_stopped", "execution_stopped", State.STOPPED),
    _t("*", "execute_failed", "execution_failed", (State.STOPPED, *CONFIGURE)),
    _t("*", ("help", "say_again", "status", "list_tasks", "thanks"), "inform", STAY),
    _t(
        "*",
        (
            "record_done",
            "teach_done",
            "adapt_done",
            "load_done",
            "execute_done",
            "record_failed",
            "teach_failed",
            "adapt_failed",
            "load_failed",
        ),
        "late_outcome",
        STAY,
    ),
    _t("*", "*", "not_understood", STAY),
)


def lookup(state: State, trigger: str) -> Transition:
    """The transition that ``trigger`` fires in ``state`` (there always is one: the last row)."""
    for wildcard in (False, True):
        for row in TRANSITIONS:
            in_source = ("*" in row.source) if wildcard else (state in row.source)
            if in_source and (trigger in row.triggers or "*" in row.triggers):
                if not wildcard or "*" in row.source:
                    return row
    raise LookupError(f"no transition for {trigger!r} in state {state!r}")  # pragma: no cover


def triggers() -> set[str]:
    """Every trigger the table names explicitly."""
    return {t for row in TRANSITIONS for t in row.triggers if t != "*"}
