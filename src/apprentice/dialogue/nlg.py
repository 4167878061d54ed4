"""Template natural-language generation: what the apprentice says.

Sentences about actions are *realised* from parts rather than written out whole, so one template
serves every tense, mood, subject, object and verb (:func:`realise`):

>>> realise("glue", "the head", complements=["at 30 millimetres per second"])
'I will glue the head at 30 millimetres per second.'
>>> realise("glue", "the head", tense="perfect")
'I have glued the head.'
>>> realise("glue", "the head", mood="question")
'Shall I glue the head?'
>>> realise("teach", "the task", subject="you", tense="progressive")
'You are teaching the task.'

:class:`NLG` builds the apprentice's prompts on top: questions for missing slots, confirmations,
explanations of validation violations (the knowledge base's structured
:class:`~apprentice.messages.Violation`) and of recommendations. Wording varies between
paraphrases, drawn from a seeded random generator so that a session replays identically.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Literal

from apprentice.dialogue.lexicon import FIGURINE_NAMES, PART_NAMES
from apprentice.dialogue.states import State
from apprentice.messages import Recommendation, TaskParameters, Violation

__all__ = [
    "DOING",
    "EXPECTED",
    "NLG",
    "VERBS",
    "describe_parameters",
    "figurine_name",
    "realise",
    "task_phrase",
]

Tense = Literal["present", "future", "perfect", "past", "progressive"]
Mood = Literal["statement", "question", "command"]

#: verb -> (base, third person singular, past, past participle, present participle)
VERBS: dict[str, tuple[str, str, str, str, str]] = {
    "glue": ("glue", "glues", "glued", "glued", "gluing"),
    "learn": ("learn", "learns", "learned", "learned", "learning"),
    "teach": ("teach", "teaches", "taught", "taught", "teaching"),
    "relearn": ("re-learn", "re-learns", "re-learned", "re-learned", "re-learning"),
    "load": ("load", "loads", "loaded", "loaded", "loading"),
    "stop": ("stop", "stops", "stopped", "stopped", "stopping"),
    "record": ("record", "records", "recorded", "recorded", "recording"),
    "use": ("use", "uses", "used", "used", "using"),
    "execute": ("execute", "executes", "executed", "executed", "executing"),
    "show": ("show", "shows", "showed", "shown", "showing"),
    "demonstrate": ("demonstrate", "demonstrates", "demonstrated", "demonstrated", "demonstrating"),
}

_BE = {"i": "am", "you": "are", "we": "are"}
_HAVE = {"i": "have", "you": "have", "we": "have"}
_PARAMETER_NAMES = {
    "speed_mm_s": "speed",
    "glue_type": "glue type",
    "part": "part",
    "figurine": "figurine",
    "point_spacing_mm": "distance between the glue points",
}


#: what the operator may say in each state (the first hints of "help")
EXPECTED: dict[State, tuple[str, ...]] = {
    State.GREETING: ("a figurine to work on",),
    State.CHOOSE_TASK: ("a figurine: the bear or the rabbit",),
    State.FILL_PART: ("a part: the outline, the head or the body",),
    State.FILL_GLUE_TYPE: ("continuous or point gluing",),
    State.FILL_SPACING: ("the distance between glue points, in millimetres",),
    State.FILL_SPEED: ("a speed in millimetres per second", "'what do you recommend'"),
    State.CONFIRM: ("yes", "no", "a change"),
    State.EXECUTING: ("'stop'",),
    State.TEACHING: ("'stop teaching' when you are done",),
    State.ADAPTING: ("'stop teaching' when you are done",),
    State.RECORDING: ("a moment of patience",),
    State.CONFIRM_DEMONSTRATION: ("yes to learn it", "no to show it again"),
    State.LOADING: ("a moment of patience",),
    State.LEARNING: ("a moment of patience",),
    State.REPEAT_OR_FINISH: ("'again'", "'that is all'", "a new task"),
    State.STOPPED: ("'continue from where you stopped'", "'start again'", "'reconfigure'"),
    State.FINISHED: ("'hello' to start again",),
}

#: what the manager is doing in each state, for "what are you doing?"
DOING: dict[State, str] = {
    State.GREETING: "We have just started.",
    State.CHOOSE_TASK: "I am waiting for you to choose a figurine.",
    State.FILL_PART: "I am waiting to hear which part to glue.",
    State.FILL_GLUE_TYPE: "I am waiting to hear whether to glue continuously or in points.",
    State.FILL_SPACING: "I am waiting to hear how far apart the glue points go.",
    State.FILL_SPEED: "I am waiting to hear the gluing speed.",
    State.CONFIRM: "I am waiting for your go-ahead.",
    State.TEACHING: "I am in teaching mode, recording your demonstration.",
    State.ADAPTING: "I am recording the part you are re-teaching.",
    State.RECORDING: "I am taking the demonstration you have just given me.",
    State.CONFIRM_DEMONSTRATION: "I am waiting to know whether to learn your demonstration.",
    State.LEARNING: "I am learning from your demonstration.",
    State.LOADING: "I am loading a learned task.",
    State.REPEAT_OR_FINISH: "I have finished the task and wait to know whether to repeat it.",
    State.STOPPED: "I am stopped.",
    State.FINISHED: "The session is over.",
}

#: what the robot is busy with in the states where it cannot take a command
_BUSY = {
    State.LEARNING: "I am still learning",
    State.LOADING: "I am still loading the task",
    State.RECORDING: "I am still taking your demonstration",
}


def _slot_word(slot: str) -> str:
    return "speed" if slot == "speed_mm_s" else "spacing"


def _third_person(subject: str) -> bool:
    return subject.lower() not in ("i", "you", "we", "they")


def realise(
    verb: str,
    obj: str = "",
    *,
    subject: str = "I",
    tense: Tense = "future",
    mood: Mood = "statement",
    complements: Sequence[str] = (),
    negated: bool = False,
) -> str:
    """One sentence about an action.

    Parameters
    ----------
    verb : str
        Key of :data:`VERBS`.
    obj : str
        The object noun phrase ("the head of the bear"); may be empty.
    subject : str
        "I", "we", "you" or a noun phrase ("the robot"); ignored in commands.
    tense : {"present", "future", "perfect", "past", "progressive"}
    mood : {"statement", "question", "command"}
        A question in the future with I/we is an offer ("Shall I glue ...?").
    complements : sequence of str
        Phrases after the object ("at 30 millimetres per second", "with point glue").
    negated : bool
        "I will not glue ...", "Do not glue ...".

    Raises
    ------
    ValueError
        If ``verb``, ``tense`` or ``mood`` is unknown.
    """
    if verb not in VERBS:
        raise ValueError(f"verb must be one of {sorted(VERBS)}, got {verb!r}")
    if tense not in ("present", "future", "perfect", "past", "progressive"):
        raise ValueError(f"unknown tense {tense!r}")
    if mood not in ("statement", "question", "command"):
        raise ValueError(f"unknown mood {mood!r}")
    base, third, past, participle, ing = VERBS[verb]
    rest = " ".join(p for p in (obj, *complements) if p)
    subj = subject.lower()
    not_ = " not" if negated else ""
    if mood == "command":
        words = f"do not {base}" if negated else base
        return _sentence(f"{words} {rest}", ".")
    s3 = _third_person(subj)
    shown = subject if s3 else ("I" if subj == "i" else subj)
    aux: str | None
    if tense == "future":
        aux, main = ("shall" if subj in ("i", "we") and mood == "question" else "will"), base
    elif tense == "perfect":
        aux, main = ("has" if s3 else _HAVE.get(subj, "have")), participle
    elif tense == "progressive":
        aux, main = ("is" if s3 else _BE.get(subj, "are")), ing
    elif tense == "past":
        aux, main = ("did", base) if (mood == "question" or negated) else (None, past)
    else:  # present
        if mood == "question" or negated:
            aux, main = ("does" if s3 else "do"), base
        else:
            aux, main = None, (third if s3 else base)
    if mood == "question":
        return _sentence(f"{aux}{not_} {shown} {main} {rest}", "?")
    verb_group = f"{aux}{not_} {main}" if aux else main
    return _sentence(f"{shown} {verb_group} {rest}", ".")


def _sentence(text: str, end: str) -> str:
    text = " ".join(text.split())
    return text[:1].upper() + text[1:] + end


def _number(value: float) -> str:
    return f"{value:g}"


def figurine_name(figurine: str | None) -> str:
    """How to name a figurine in a sentence ("the bear"; "the cat" for a workpiece ``cat``)."""
    if figurine is None:
        return "the figurine"
    return FIGURINE_NAMES.get(figurine) or "the " + figurine.replace("_", " ")


def task_phrase(task: str) -> str:
    """How to name a learned task ("glue_figurine_one" -> "gluing the bear")."""
    if task.startswith("glue_") and len(task) > 5:
        return f"gluing {figurine_name(task[5:])}"
    return task.replace("_", " ")


def describe_parameters(p: TaskParameters) -> tuple[str, list[str]]:
    """The object phrase and complements that describe a gluing task.

    >>> obj, more = describe_parameters(TaskParameters(
    ...     part="head", figurine="figurine_one", speed_mm_s=30, glue_type="point",
    ...     point_spacing_mm=10))
    >>> obj
    'the head of the bear'
    >>> more
    ['at 30 millimetres per second', 'with glue points 10 millimetres apart']
    """
    part = PART_NAMES.get(p.part, f"the {p.part}") if p.part else None
    if part is None:
        obj = figurine_name(p.figurine)
    else:
        obj = part if p.figurine is None else f"{part} of {figurine_name(p.figurine)}"
    complements = []
    if p.speed_mm_s is not None:
        complements.append(f"at {_number(p.speed_mm_s)} millimetres per second")
    if p.glue_type == "point":
        spacing = (
            f" {_number(p.point_spacing_mm)} millimetres apart"
            if p.point_spacing_mm is not None
            else ""
        )
        complements.append(f"with glue points{spacing}")
    elif p.glue_type == "continuous":
        complements.append("with a continuous bead of glue")
    return obj, complements


def _join(items: Sequence[str], conjunction: str = "and") -> str:
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" {conjunction} " + items[-1]


class NLG:
    """The apprentice's sentences.

    Parameters
    ----------
    seed : int or None
        Seed of the generator choosing among paraphrases (None: not reproducible).
    """

    def __init__(self, seed: int | None = 0):
        self._rng = random.Random(seed)

    def _pick(self, *options: str) -> str:
        return self._rng.choice(options)

    # -------------------------------------------------------------- social
    def introduction(self) -> str:
        """Opening line of a session, said before its first question."""
        return self._pick("Hello! I am your gluing apprentice.", "Hello, I am ready to help.")

    def opening_question(self) -> str:
        """The session's first question (the one asked again after a greeting)."""
        return self._pick(
            "Which figurine shall we work on: the bear or the rabbit?",
            "Shall we glue the bear or the rabbit today?",
        )

    def acknowledge(self) -> str:
        """A short acknowledgement."""
        return self._pick("Okay.", "Alright.", "Fine.", "Good.")

    def welcome(self) -> str:
        """Answer to thanks."""
        return self._pick("You are welcome.", "Glad to help.")

    def goodbye(self) -> str:
        """Closing line of a session."""
        return self._pick(
            "Goodbye! I have saved everything I learned.",
            "Thank you, goodbye. What I learned is stored for next time.",
        )

    def not_understood(self, text: str = "") -> str:
        """Reply to an utterance the NLU could not understand."""
        return (
            self._pick("Sorry, I did not understand that.", "I am afraid I did not get that.")
            + " "
            + self._pick(
                "You can say 'help' to hear what I understand.", "Could you say it differently?"
            )
        )

    def help(self, expected: Iterable[str] = ()) -> str:
        """What the operator can say, with the replies the current state expects first."""
        hints = list(expected)
        text = (
            "You can tell me what to glue and how, for example 'glue the head at 20 "
            "millimetres per second in point mode', ask me for a recommendation, teach me a "
            "new task, re-teach one part of it, or say 'stop' at any time."
        )
        return text if not hints else f"Right now I expect {_join(hints, 'or')}. " + text

    # -------------------------------------------------------------- slots and confirmation
    def ask_for(self, slot: str, options: Sequence[str] = ()) -> str:
        """Question for a missing slot; ``options`` are the admissible values, if few."""
        opts = [figurine_name(o) if slot == "figurine" else PART_NAMES.get(o, o) for o in options]
        choice = f": {_join(opts, 'or')}" if opts else ""
        if slot == "figurine":
            lead = self._pick("Which figurine shall I work on", "Which figurine is it")
            return f"{lead}{choice}?"
        if slot == "part":
            return self._pick("Which part shall I glue", "What shall I glue") + f"{choice}?"
        if slot == "speed_mm_s":
            return (
                self._pick("At what speed shall I glue?", "How fast shall I glue?")
                + " You can also ask me for a recommendation."
            )
        if slot == "glue_type":
            return self._pick(
                "Continuous or point gluing?", "Shall I lay a continuous bead or glue points?"
            )
        if slot == "point_spacing_mm":
            return self._pick(
                "How far apart shall I put the glue points?",
                "What distance between the glue points?",
            )
        return f"What {_PARAMETER_NAMES.get(slot, slot)} shall I use?"

    def noted(self, changes: Mapping[str, Any], corrected: bool = False) -> str:
        """Acknowledge slot values the operator gave ("Point gluing, then.")."""
        phrases = []
        for slot, value in changes.items():
            if slot == "speed_mm_s":
                phrases.append(f"{_number(value)} millimetres per second")
            elif slot == "glue_type":
                phrases.append(f"{value} gluing")
            elif slot == "part":
                phrases.append(PART_NAMES.get(value, str(value)))
            elif slot == "figurine":
                phrases.append(figurine_name(value))
            elif slot == "point_spacing_mm":
                phrases.append(f"points {_number(value)} millimetres apart")
        if not phrases:
            return self.acknowledge()
        said = _join(phrases)
        if corrected:
            return self._pick(f"Sorry, {said} then.", f"Okay, {said} instead.")
        return self._pick(f"{said[:1].upper()}{said[1:]}.", f"Okay, {said}.")

    def configuration(self, p: TaskParameters) -> str:
        """The task frame so far ("The task so far: the head of the bear at ...")."""
        if not any(getattr(p, k) is not None for k in TaskParameters.model_fields if k != "task"):
            return "Nothing is configured yet."
        obj, complements = describe_parameters(p)
        return "The task so far: " + " ".join([obj, *complements]) + "."

    def propose(self, p: TaskParameters) -> str:
        """Offer to execute the configured task ("Shall I glue the head of the bear ...?")."""
        obj, complements = describe_parameters(p)
        return realise("glue", obj, mood="question", complements=complements)

    def announce(self, p: TaskParameters, tense: Tense = "progressive", rest: bool = False) -> str:
        """Say what is being done or has been done ("I am gluing ...", "I have glued ...");
        ``rest``: the rest of a stopped execution."""
        obj, complements = describe_parameters(p)
        return realise("glue", f"the rest of {obj}" if rest else obj, tense=tense,
                       complements=complements)  # fmt: skip

    def executed(self, p: TaskParameters, summary: dict | None = None) -> str:
        """Report a finished execution, then ask whether to repeat."""
        text = self.announce(p, "perfect")
        if summary and "glue_ml" in summary:
            text += f" I used {summary['glue_ml']:.2f} millilitres of glue."
        return (
            text
            + " "
            + self._pick("Shall I do another one, or are we finished?", "Again, or is that all?")
        )

    # -------------------------------------------------------------- knowledge base
    def violations(
        self, violations: Sequence[Violation], recommendations: Sequence[Recommendation] = ()
    ) -> str:
        """Explain why a task cannot be executed, and what would be admissible."""
        if not violations:
            return ""
        lead = self._pick("I cannot do that yet.", "That will not work.", "There is a problem.")
        reasons = " ".join(v.text for v in violations)
        text = f"{lead} {reasons}"
        wrong = {v.path for v in violations}
        useful = [r for r in recommendations if r.parameter in wrong]
        if useful:
            text += " " + self.recommendation(useful, offer=True)
        return text

    def recommendation(self, recs: Sequence[Recommendation], offer: bool = True) -> str:
        """Put recommendations into words ("For point gluing on wood I recommend ...")."""
        if not recs:
            return "I have no recommendation for that."
        first = recs[0]
        where = f" on {first.material}" if first.material else ""
        parts = []
        for r in recs:
            unit = "millimetres per second" if r.unit == "mm/s" else "millimetres"
            value = f"{_number(r.value)} {unit}"
            what = (
                "a speed of " + value
                if r.parameter == "speed_mm_s"
                else (f"glue points {value} apart" if r.parameter == "point_spacing_mm" else value)
            )
            if r.minimum is not None and r.maximum is not None:
                what += f" (between {_number(r.minimum)} and {_number(r.maximum)})"
            parts.append(what)
        text = f"For {first.glue_type} gluing{where} I recommend {_join(parts)}."
        if offer:
            text += " " + self._pick("Shall I use that?", "Do you want me to use that?")
        return text

    # -------------------------------------------------------------- teaching and models
    def teaching_started(self) -> str:
        """Teaching mode has begun."""
        return (
            "Teaching mode is on: I am compliant now. Guide my glue head along the path, "
            "and say 'stop teaching' when you are done."
        )

    def demonstration_received(self, n_samples: int, duration_s: float) -> str:
        """Ask to confirm a recorded demonstration."""
        return f"I have recorded {n_samples} samples over {duration_s:.1f} seconds. " + self._pick(
            "Shall I learn it?", "Do you want me to keep this demonstration?"
        )

    def learned(self, task: str, n_kernels: int) -> str:
        """A task was learned from a demonstration."""
        what = task_phrase(task)
        what = "to glue" + what[len("gluing") :] if what.startswith("gluing ") else what
        return (
            realise("learn", what, tense="perfect", complements=[f"with {n_kernels} kernels"])
            + " It is stored."
        )

    def adapting(self, part: str) -> str:
        """Partial re-teaching of one part has begun."""
        return (
            f"Show me {PART_NAMES.get(part, part)} again: guide my glue head along it only, "
            "and say 'stop teaching' when you are done."
        )

    def adapted(self, part: str, new: int, old: int, total: int) -> str:
        """A part was re-learned with ``new`` kernels, adjusting ``old`` kernels around it."""
        return realise(
            "relearn",
            PART_NAMES.get(part, part),
            tense="perfect",
            complements=[
                f"with {new} new kernels, adjusting {old} of the old ones "
                f"where it joins ({total} kernels in all)"
            ],
        )

    def loaded(self, task: str) -> str:
        """A learned model was loaded."""
        return realise("load", f"what I learned about {task_phrase(task)}", tense="perfect")

    def list_tasks(self, names: Sequence[str], total: int | None = None) -> str:
        """Which tasks are learned: ``names``, the first of ``total`` (default: all of them)."""
        total = len(names) if total is None else total
        if not names:
            return "I have not learned any task yet. You can teach me one."
        phrases = [task_phrase(n) for n in names]
        if total > len(names):
            return f"I know {total} tasks, among them " + _join(phrases) + "."
        return "I know " + _join(phrases) + "."

    # -------------------------------------------------------------- the session's course
    def session_over(self) -> str:
        """Reply to anything but a greeting once the session has finished."""
        return "The session is over. Say hello to start a new one."

    def hello(self) -> str:
        """Greeting back (the question asked before follows it)."""
        return "Hello!"

    def expected(self, state: State) -> str:
        """Help with what ``state`` expects first."""
        return self.help(EXPECTED.get(state, ()))

    def busy(self, state: State) -> str:
        """Reply to a command while the robot is busy in ``state``."""
        return _BUSY.get(state, "I am gluing right now") + ". Say 'stop' if you want me to stop."

    def status(self, state: State, p: TaskParameters, n_learned: int) -> str:
        """What the robot is doing, the task's configuration and how many tasks it knows."""
        doing = self.announce(p, "progressive") if state == State.EXECUTING else DOING[state]
        return (
            f"{doing} {self.configuration(p)} I know {n_learned} learned "
            f"task{'s' if n_learned != 1 else ''}."
        )

    def glue_left(self, volume_ml: float) -> str:
        """How much glue is left."""
        return f"There are {volume_ml:.1f} millilitres of glue left."

    # -------------------------------------------------------------- values that cannot be used
    def nothing_to_adjust(self, slot: str) -> str:
        """Reply to "faster" (or "wider") when no speed (or spacing) is set."""
        return f"There is no {_slot_word(slot)} set yet."

    def unknown_figurine(self, figurine: str, known: Iterable[str]) -> str:
        """A figurine the knowledge base does not know, and those it does."""
        names = " and ".join(figurine_name(f) for f in known)
        return f"I do not know {figurine_name(figurine)}. I know {names}."

    def not_positive(self, slot: str) -> str:
        """A speed or spacing of zero or less."""
        return f"The {_slot_word(slot)} must be more than zero."

    def cannot_use(self, reason: str) -> str:
        """A value the task parameters refuse, with the reason."""
        return f"I cannot use that: {reason}."

    def next_time(self, changes: Mapping[str, Any]) -> str:
        """Changes said while the robot works, kept for the next run."""
        return f"I will use {self.noted(changes).rstrip('.').lower()} next time."

    # -------------------------------------------------------------- configuring
    def what_to_change(self) -> str:
        """After a "no" to a proposal."""
        return "What shall I change?"

    def switched(self, figurine: str) -> str:
        """The task switched to another figurine."""
        return f"Okay, {figurine_name(figurine)}."

    def reconfiguring(self) -> str:
        """The task's parameters are cleared to be asked again."""
        return "Okay, let us configure the task again."

    def which_glue_type(self, recommendations: Sequence[str] = ()) -> str:
        """Ask for the glue type, after the recommendations for each (if given)."""
        if recommendations:
            return " ".join(recommendations) + " Which glue type do you want?"
        return "For which glue type: continuous or point?"

    # -------------------------------------------------------------- teaching
    def not_learned(self, figurine: str, reteach: bool = False) -> str:
        """A task not learned yet: offer teaching mode, or (``reteach``) say there is nothing to
        re-teach."""
        if reteach:
            return (
                f"I have not learned to glue {figurine_name(figurine)} yet, "
                "so there is nothing to re-teach."
            )
        return (
            f"I have not learned to glue {figurine_name(figurine)} yet. "
            "Shall we start teaching mode?"
        )

    def which_figurine_to_teach(self, figurines: Iterable[str]) -> str:
        """Ask which figurine the operator will teach."""
        names = " or ".join(figurine_name(f) for f in figurines)
        return f"Which figurine will you teach me: {names}?"

    def no_teaching(self) -> str:
        """Teaching mode cancelled."""
        return "Okay, no teaching then."

    def already_teaching(self) -> str:
        """Reply to "start teaching" in teaching mode."""
        return "We are in teaching mode already. Guide my glue head, then say 'stop teaching'."

    def recording_failed(self, message: str) -> str:
        """The demonstration could not be taken."""
        return f"I could not record a demonstration: {message}"

    def learning_now(self) -> str:
        """The demonstration is being learned."""
        return "Learning it now."

    def demonstration_forgotten(self) -> str:
        """The operator did not want the demonstration."""
        return (
            "Okay, I have forgotten it. Show me again, and say 'stop teaching' when you are done."
        )

    def show_again(self, message: str) -> str:
        """Learning failed: why, and ask for the demonstration again."""
        return self.error(message) + " Please show me again."

    def learned_late(self, skill: str, task: str) -> str:
        """A learning that finished after a stop: it is stored all the same."""
        what = "learning" if skill == "teach" else "re-learning"
        return f"By the way, I have finished {what} {task_phrase(task)}; it is stored."

    def demonstration_not_kept(self, part: str = "") -> str:
        """A demonstration taken while the operator said stop is dropped."""
        again = f"reteach the {part}" if part else "start teaching"
        return (
            "The demonstration I was taking when you said stop is not kept; "
            f"say '{again}' to show it again."
        )

    def cannot_load(self, message: str) -> str:
        """A learned task could not be loaded."""
        return f"I cannot load that task: {message}"

    # -------------------------------------------------------------- stop and errors
    def stopped(self, reason: str = "") -> str:
        """The robot has been stopped."""
        text = realise("stop", "", tense="perfect")
        if reason:
            text += f" {reason}"
        return (
            text
            + " "
            + self._pick(
                "Say 'continue' to glue the rest, 'start again' to begin anew, or 'reconfigure'"
                " to change the task.",
                "Shall I continue, start again, or do you want to change something?",
            )
        )

    def alarm(self, source: str, message: str) -> str:
        """A watchdog alarm stopped the robot."""
        return f"Alarm from the {source}: {message} " + self.stopped()

    def stopped_before_moving(self) -> str:
        """A stop that came before the robot began to move."""
        return "The robot had not started to move yet."

    def stopped_after(self, fraction: float) -> str:
        """How much of the path was done when the robot stopped."""
        return f"The robot stopped after {100 * fraction:.0f} percent of the path."

    def error(self, message: str) -> str:
        """Explain a failure of a skill."""
        return f"Something went wrong: {message}"

    # -------------------------------------------------------------- confirmations
    def propose_resume(self, p: TaskParameters, phase: float) -> str:
        """Offer to glue the rest of a stopped execution (every value stated)."""
        obj, complements = describe_parameters(p)
        question = realise("glue", f"the rest of {obj}", mood="question", complements=complements)
        return f"{question[:-1]}, from where I stopped at {100 * phase:.0f} percent?"

    def propose_restart(self, p: TaskParameters, phase: float | None = None) -> str:
        """Offer to glue a stopped task again from the beginning (every value stated)."""
        obj, complements = describe_parameters(p)
        text = realise("glue", obj, mood="question", complements=[*complements, "from the start"])
        if phase:
            text += f" The first {100 * phase:.0f} percent already have glue and will get more."
        return text

    def resume_or_restart(self, p: TaskParameters, phase: float) -> str:
        """Ask whether to continue a stopped execution or start it again (every value stated)."""
        obj, complements = describe_parameters(p)
        done = realise("stop", "", tense="past")[:-1]
        return (
            f"{done} after {100 * phase:.0f} percent of {obj}, {', '.join(complements)}. "
            "Shall I continue from where I stopped, or start again from the beginning?"
        )

    def which_of_two(self) -> str:
        """A yes to an either-or question."""
        return "Please say 'continue' to glue the rest, or 'from the beginning' to start again."

    def nothing_to_resume(self) -> str:
        """A request to continue when no execution was stopped half-way."""
        return "There is nothing to continue: no gluing of this task was stopped half-way."

    def refused(self, sentence: str, slot: str, kept: object | None) -> str:
        """A number that cannot be used, and the value that stays (if one was set)."""
        if kept is None:
            return sentence
        return f"{sentence} The {_PARAMETER_NAMES[slot]} stays at {self.value(slot, kept)}."

    def value(self, slot: str, value: Any) -> str:
        """A slot's value in words ("30 millimetres per second")."""
        if slot == "speed_mm_s":
            return f"{_number(value)} millimetres per second"
        if slot == "point_spacing_mm":
            return f"{_number(value)} millimetres"
        return PART_NAMES.get(value, str(value)) if slot == "part" else str(value)

    def derived(self, target: str, source: str) -> str:
        """A task made as a copy of another."""
        return (
            f"Okay: {figurine_name(target)} starts as a copy of what I learned for "
            f"{figurine_name(source)}."
        )

    def already_learned(self, target: str) -> str:
        """A copy refused because the target's task is learned already."""
        return (
            f"I have learned to glue {figurine_name(target)} already; I keep its task. Say "
            "'reteach the head' (or another part) to change a part of it."
        )

    def glue_points(self, n: int | None, p: TaskParameters) -> str:
        """Answer "how many glue points will that be?"."""
        if p.glue_type != "point":
            return "None: the task is set to continuous gluing, a bead without points."
        if n is None:
            return "I cannot count them yet: I need the part and the distance between the points."
        obj, _ = describe_parameters(p.model_copy(update={"speed_mm_s": None}))
        return (
            f"That will be {n} glue points along {obj}, "
            f"{_number(p.point_spacing_mm or 0.0)} millimetres apart."
        )
