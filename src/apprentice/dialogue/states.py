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

__all__ = [
    "CONFIGURE",
    "START",
    "STATES",
    "STAY",
    "TRANSITIONS",
    "Transition",
    "lookup",
    "triggers",
]

#: state -> what the manager is doing there (documentation and the diagram's tooltips)
STATES: dict[str, str] = {
    "greeting": "the session has begun; waiting for the operator's first words",
    "choose_task": "asking which figurine (task) to work on",
    "fill_part": "asking which part of the figurine to glue",
    "fill_glue_type": "asking for continuous or point gluing",
    "fill_spacing": "asking for the distance between glue points (point mode)",
    "fill_speed": "asking for the gluing speed",
    "confirm": "all parameters valid; asking whether to execute (or to teach a new task)",
    "executing": "the robot is gluing; only a stop (or an alarm) interrupts",
    "teaching": "teaching mode: the operator guides the arm along the whole path",
    "adapting": "partial re-teaching: the operator guides the arm along one part only",
    "recording": "taking the demonstration the operator has just given (the arm's measurements)",
    "confirm_demonstration": "a demonstration was recorded; asking whether to learn it",
    "learning": "learning (or re-learning a part of) a task from the demonstration",
    "loading": "loading a learned task's model from the knowledge base",
    "repeat_or_finish": "the task is done; asking whether to repeat it or finish",
    "stopped": "the robot was stopped (operator, alarm or error); waiting for what next",
    "finished": "the session is over",
}

START = "greeting"
STAY = "="

#: the states a change of configuration may lead to (the next missing slot, the proposal, or an
#: error the knowledge base reports that no slot can fix)
CONFIGURE: tuple[str, ...] = (
    "choose_task",
    "fill_part",
    "fill_glue_type",
    "fill_spacing",
    "fill_speed",
    "confirm",
    "teaching",
    "adapting",
    "stopped",
)

#: what an operator may ask for while the robot is busy (answered with "one moment")
_COMMANDS = (
    "set_parameters",
    "correct",
    "execute",
    "restart",
    "repeat",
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
_FILLING = ("choose_task", "fill_part", "fill_glue_type", "fill_spacing", "fill_speed")
_READY = ("greeting", *_FILLING, "confirm", "repeat_or_finish", "stopped")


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
    _t("finished", "greet", "restart_session", "greeting"),
    _t("finished", ("stop", "alarm"), "stop", "finished"),
    _t("finished", "*", "session_over", STAY),
    # --- while the robot glues, only a stop, an alarm or the outcome matter
    _t("executing", "execute_done", "executed", "repeat_or_finish"),
    _t("executing", ("set_parameters", "correct"), "note_for_next_time", STAY),
    _t(
        "executing",
        (
            "execute",
            "restart",
            "repeat",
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
    _t("executing", "ask_recommendation", "recommend", STAY),
    _t(("teaching", "adapting"), ("set_parameters", "correct"), "note_for_next_time", STAY),
    # --- teaching: the whole path, then a part of it
    _t("teaching", ("teach_stop", "finish", "affirm"), "end_teaching", "recording"),
    _t("teaching", ("deny", "reconfigure"), "cancel_teaching", CONFIGURE),
    _t("teaching", "teach_start", "already_teaching", STAY),
    _t("adapting", ("teach_stop", "finish", "affirm"), "end_adapting", "recording"),
    _t("recording", "record_done", "recorded", "confirm_demonstration"),
    _t("recording", "record_failed", "recording_failed", ("teaching", "adapting")),
    _t("adapting", ("deny", "reconfigure"), "cancel_teaching", CONFIGURE),
    _t(
        "confirm_demonstration",
        ("affirm", "accept_recommendation"),
        "learn_demonstration",
        "learning",
    ),
    _t("confirm_demonstration", "deny", "reject_demonstration", ("teaching", "adapting")),
    _t("learning", "teach_done", "learned", CONFIGURE),
    _t("learning", "adapt_done", "adapted", CONFIGURE),
    _t("learning", ("teach_failed", "adapt_failed"), "learning_failed", ("teaching", "adapting")),
    # --- loading a learned model
    _t("loading", "load_done", "loaded", CONFIGURE),
    _t("loading", "load_failed", "load_failed", "choose_task"),
    _t(("recording", "learning", "loading"), _COMMANDS, "busy", STAY),
    # --- proposals and their answers
    _t("confirm", ("affirm", "execute"), "confirmed", ("executing", "teaching", *CONFIGURE)),
    _t("confirm", "deny", "what_to_change", STAY),
    _t(_FILLING, ("affirm", "accept_recommendation"), "accept_or_reask", CONFIGURE),
    _t(_FILLING, "deny", "reask", STAY),
    _t("greeting", ("affirm", "deny"), "ask_task", "choose_task"),
    _t(
        "repeat_or_finish",
        ("repeat", "affirm", "restart", "execute"),
        "execute_again",
        ("executing", *CONFIGURE),
    ),
    _t("repeat_or_finish", ("deny", "finish"), "goodbye", "finished"),
    _t(
        "stopped",
        ("restart", "repeat", "affirm", "execute"),
        "execute_again",
        ("executing", *CONFIGURE),
    ),
    _t("stopped", "deny", "what_to_change", STAY),
    # --- configuring, from any state where the robot is ready
    _t(_READY, ("set_parameters", "correct"), "set_parameters", CONFIGURE),
    _t(_READY, "switch_task", "switch_task", CONFIGURE),
    _t(_READY, "reconfigure", "reconfigure", CONFIGURE),
    _t(_READY, "ask_recommendation", "recommend", STAY),
    _t(_READY, "accept_recommendation", "accept_recommendation", CONFIGURE),
    _t(_READY, ("execute", "restart", "repeat"), "execute", ("executing", *CONFIGURE)),
    _t(_READY, "teach_start", "start_teaching", ("teaching", "choose_task")),
    _t(_READY, "adapt", "start_adapting", ("adapting", *CONFIGURE)),
    _t(_READY, "load_model", "load_model", ("loading", "choose_task")),
    _t(_READY, "finish", "goodbye", "finished"),
    _t(_READY, "greet", "greet", STAY),
    # --- anywhere
    _t("*", "stop", "stop", "stopped"),
    _t("*", "alarm", "alarm", "stopped"),
    _t("*", "execute_stopped", "execution_stopped", "stopped"),
    _t("*", "execute_failed", "execution_failed", ("stopped", *CONFIGURE)),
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


def lookup(state: str, trigger: str) -> Transition:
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
