"""The operator's language as data: canonical sentences, generated utterances, vocabulary.

Everything here is derived from the NLU grammar (:mod:`apprentice.dialogue.nlu.grammar`) and the
domain lexicon (:mod:`apprentice.dialogue.lexicon`), so the NLU, its statistical fallback and the
speech recogniser's language model all speak the same language:

* :func:`operator_sentences` -- the most common operator sentences, in spoken form;
* :func:`generate_utterances` -- random sentences expanded from the grammar with their gold
  frames (written form with abbreviations and digits, or spoken form);
* :func:`vocabulary` -- every word the grammar and the lexicon can produce;
* :func:`jsgf` -- the grammar as a JSGF grammar for a speech recogniser;
* :data:`HAND_WRITTEN_VARIANTS` -- extra training sentences for the classifier written by hand
  (none of them is in the held-out test set).
"""

from __future__ import annotations

import random
import re

from apprentice.dialogue.frame import Frame
from apprentice.dialogue.lexicon import (
    FIGURINE_ALIASES,
    FIGURINE_NOUNS,
    FILLERS,
    GLUE_TYPES,
    NUMBER_WORDS,
    ORDINALS,
    PARAMETER_WORDS,
    PARTS,
)
from apprentice.dialogue.nlu.entities import VALUE_SLOTS
from apprentice.dialogue.nlu.grammar import REQUEST_FRAME, RULES

__all__ = [
    "HAND_WRITTEN_VARIANTS",
    "generate_utterances",
    "jsgf",
    "number_to_words",
    "operator_sentences",
    "vocabulary",
]

_OPERATOR_SENTENCES: tuple[str, ...] = (
    "hello",
    "good morning",
    "yes",
    "no",
    "okay",
    "that is right",
    "thank you",
    "stop",
    "stop the robot",
    "emergency stop",
    "start teaching mode",
    "i will show you a new task",
    "stop teaching",
    "the demonstration is finished",
    "glue the outline",
    "glue the head",
    "glue the body",
    "glue the head at thirty millimetres per second point mode",
    "glue the outline at twenty millimetres per second in continuous mode",
    "set the speed to twenty five millimetres per second",
    "use continuous glue",
    "use point glue",
    "point mode",
    "continuous mode",
    "points five millimetres apart",
    "no point gluing",
    "no i meant the head",
    "a bit faster",
    "slower",
    "start gluing",
    "execute the task",
    "restart the execution",
    "continue",
    "do it again",
    "repeat",
    "change the parameters",
    "reteach the head",
    "redo the body",
    "switch to the rabbit",
    "switch to figurine two",
    "take the bear",
    "next figurine",
    "what speed do you recommend",
    "what speed do you recommend for point gluing",
    "what spacing do you recommend",
    "use the recommended speed",
    "load the learned model for the bear",
    "load the model for figurine one",
    "which tasks do you know",
    "what is the status",
    "how much glue is left",
    "help",
    "what did you say",
    "that is all",
    "goodbye",
)

#: hand-written training sentences for the classifier (text, intent); not in the held-out set
HAND_WRITTEN_VARIANTS: tuple[tuple[str, str], ...] = (
    ("hi there robot how are things", "greet"),
    ("morning", "greet"),
    ("hey apprentice", "greet"),
    ("yes that is what i want", "affirm"),
    ("sure thing", "affirm"),
    ("yes do that", "affirm"),
    ("that is correct go on", "affirm"),
    ("no that is not what i said", "deny"),
    ("no do not", "deny"),
    ("wrong answer", "deny"),
    ("freeze right now", "stop"),
    ("stop moving", "stop"),
    ("stop stop stop", "stop"),
    ("quit moving the arm", "stop"),
    ("halt the arm immediately", "stop"),
    ("i will guide your arm now", "teach_start"),
    ("you will learn a new path from me", "teach_start"),
    ("time to learn something new", "teach_start"),
    ("ready to be taught", "teach_start"),
    ("okay that was the whole path", "teach_stop"),
    ("i have finished the movement", "teach_stop"),
    ("recording can stop", "teach_stop"),
    ("run the gluing program", "execute"),
    ("go ahead and glue", "execute"),
    ("apply the adhesive", "execute"),
    ("start working", "execute"),
    ("pick up where you stopped", "restart"),
    ("resume the gluing", "restart"),
    ("once again please", "repeat"),
    ("glue one more", "repeat"),
    ("same thing once more", "repeat"),
    ("the settings need to change", "reconfigure"),
    ("let us set things up differently", "reconfigure"),
    ("the head needs another demonstration", "adapt"),
    ("i will show you only the head again", "adapt"),
    ("the body came out wrong let me fix it", "adapt"),
    ("work on the other figurine", "switch_task"),
    ("let us move on to the next piece", "switch_task"),
    ("what is your advice on the speed", "ask_recommendation"),
    ("which speed is best", "ask_recommendation"),
    ("what would you suggest for the spacing", "ask_recommendation"),
    ("fine take your suggestion", "accept_recommendation"),
    ("use what you recommended", "accept_recommendation"),
    ("bring up the stored model", "load_model"),
    ("load what you learned for the bear", "load_model"),
    ("what have you been taught so far", "list_tasks"),
    ("what jobs do you know", "list_tasks"),
    ("are you busy", "status"),
    ("what is going on", "status"),
    ("what are the settings right now", "status"),
    ("i am lost", "help"),
    ("what are my options", "help"),
    ("could you say that once more", "say_again"),
    ("i did not get that", "say_again"),
    ("that is it for today", "finish"),
    ("we can stop here for today", "finish"),
    ("thanks a lot for your help", "thanks"),
    ("the speed should be higher", "set_parameters"),
    ("make the points closer together", "set_parameters"),
)

_SPEEDS = (5, 8, 10, 12, 15, 20, 25, 30, 35, 40, 45, 50, 60, 70, 75, 80, 100, 120, 12.5, 22.5)
_SPACINGS = (2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 2.5)
#: the unit words the normaliser reads (``normalise._UNIT_PHRASES``), singular ones too ("one
#: millimetre"; Whisper writes "twenty millimetre per second" as often as not)
_UNIT_WORDS = (
    "millimetres",
    "millimeters",
    "millimetre",
    "millimeter",
    "centimetres",
    "centimeters",
    "centimetre",
    "centimeter",
    "per",
    "second",
    "a",
    "mm",
    "cm",
    "mm/s",
    "cm/s",
)
_ONES = {v: k for k, v in NUMBER_WORDS.items() if v < 20}
_TENS = {v: k for k, v in NUMBER_WORDS.items() if v >= 20}


def number_to_words(value: float) -> str:
    """English words for a number 0 <= value < 1000, one decimal at most (``12.5`` -> ``"twelve
    point five"``)."""
    if not 0 <= value < 1000:
        raise ValueError(f"value must be in [0, 1000), got {value!r}")
    whole = int(value)
    decimal = round((value - whole) * 10)
    words: list[str] = []
    if whole >= 100:
        words += [_ONES[whole // 100], "hundred"]
        whole %= 100
        if whole:
            words.append("and")
    if whole >= 20:
        words.append(_TENS[whole - whole % 10])
        whole %= 10
        if whole:
            words.append(_ONES[whole])
    elif whole or not words:
        words.append(_ONES[whole])
    if decimal:
        words += ["point", _ONES[decimal]]
    return " ".join(words)


def _num(value: float, rng: random.Random, spoken: bool) -> str:
    if spoken or rng.random() < 0.35:
        return number_to_words(value)
    return f"{value:g}"


def _speed_surface(value: float, rng: random.Random, spoken: bool) -> str:
    if value % 10 == 0 and rng.random() < 0.2:
        cm = value / 10
        return f"{_num(cm, rng, spoken)} " + rng.choice(
            ("centimetres per second", "centimeters per second")
            if spoken
            else ("cm/s", "centimetres per second", "cm per second")
        )
    units: tuple[str, ...] = (
        "millimetres per second",
        "millimeters per second",
        "millimetres a second",
    )
    if not spoken:
        units += ("mm/s", "mm/s", "mm per second", "mm/sec")
    return f"{_num(value, rng, spoken)} {rng.choice(units)}"


def _surface(slot: str, rng: random.Random, spoken: bool) -> tuple[str, object]:
    """One surface form of a slot and its canonical value."""
    if slot == "speed_mm_s":
        value = float(rng.choice(_SPEEDS))
        return _speed_surface(value, rng, spoken), value
    if slot == "point_spacing_mm":
        value = float(rng.choice(_SPACINGS))
        unit = rng.choice(("millimetres", "millimeters") if spoken else ("mm", "millimetres"))
        return f"{_num(value, rng, spoken)} {unit}", value
    if slot == "glue_type":
        word = rng.choice(sorted(GLUE_TYPES))
        return word, GLUE_TYPES[word]
    if slot == "part":
        word = rng.choice(sorted(PARTS))
        return word, PARTS[word]
    if slot == "figurine":
        number = rng.choice((1, 2, 3))
        name = ("figurine_one", "figurine_two", "figurine_three")[number - 1]
        aliases = sorted(a for a, v in FIGURINE_ALIASES.items() if v == name)
        ordinal = next(k for k, v in ORDINALS.items() if v == number)
        noun = rng.choice(FIGURINE_NOUNS[:3])
        forms = [rng.choice(aliases), f"{noun} {_num(number, rng, spoken)}", f"{ordinal} {noun}"]
        return rng.choice(forms), name
    if slot == "parameter":
        word = rng.choice(sorted(PARAMETER_WORDS))
        return word, PARAMETER_WORDS[word]
    if slot == "number":
        value = float(rng.choice(_SPEEDS))
        return _num(value, rng, spoken), value
    raise ValueError(f"unknown slot {slot!r}")


def _parameter_word(slot: str, rng: random.Random) -> str:
    return rng.choice(sorted(w for w, p in PARAMETER_WORDS.items() if p == slot))


def _realise(words: list[str], rng: random.Random, spoken: bool) -> tuple[str, dict]:
    """Fill the slot placeholders of a sampled template; returns text and gold slots."""
    has_parameter = "{parameter}" in words
    value_slot = rng.choice(
        ("speed_mm_s", "glue_type", "point_spacing_mm", "part") if has_parameter else VALUE_SLOTS
    )
    out: list[str] = []
    slots: dict[str, object] = {}
    named: list[str] = []
    for k, w in enumerate(words):
        if not (w.startswith("{") and w.endswith("}")):
            out.append(w)
            continue
        slot = w[1:-1]
        if slot == "parameter" and "{value}" in words:
            out.append(_parameter_word(value_slot, rng))
            continue
        if slot == "value":
            slot = value_slot
        text, value = _surface(slot, rng, spoken)
        previous = words[k - 1] if k else ""
        out.append(text)
        if previous not in ("not", "of"):  # "not {value}", "instead of {value}" are negated
            slots.pop(slot, None)
            slots[slot] = value
            if slot == "figurine":
                named.append(str(value))
    parameter = slots.get("parameter")
    if parameter in slots:
        del slots["parameter"]
    if len(named) > 1:
        slots["figurines"] = named
    return " ".join(out), slots


def generate_utterances(n: int, seed: int = 0, spoken: bool = False) -> list[tuple[str, Frame]]:
    """Random operator utterances expanded from the grammar, with their gold frames.

    Every rule is drawn equally often, then one of its templates, then the optional parts
    (each kept with probability 1/2) and the slot values with a random surface form
    ("30 mm/s", "thirty millimetres per second", "3 cm/s", "the bear", "figurine two").

    Parameters
    ----------
    n : int
        Number of utterances, >= 0.
    seed : int
        Seed of the random generator (the output is a pure function of ``n``, ``seed`` and
        ``spoken``).
    spoken : bool
        If True, numbers and units are spelled out as a speaker would say them and no filler words
        are added; otherwise digits and abbreviations ("mm/s") are mixed in and a filler word
        ("please", "uh") is sometimes added.

    Returns
    -------
    list of (str, Frame)
        The text and its gold frame (intent, slots, and ``rule`` naming the grammar rule).
    """
    if not isinstance(n, int) or n < 0:
        raise ValueError(f"n must be a non-negative int, got {n!r}")
    rng = random.Random(seed)
    fillers = sorted(FILLERS & {"please", "uh", "um", "now", "just"})
    out: list[tuple[str, Frame]] = []
    for _ in range(n):
        rule = rng.choice(RULES)
        template = rng.choice(rule.parsed)
        text, slots = _realise(template.sample(rng), rng, spoken)
        if not spoken and rng.random() < 0.2:
            filler = rng.choice(fillers)
            text = f"{filler} {text}" if rng.random() < 0.5 else f"{text} {filler}"
        frame = Frame(intent=rule.intent, slots={**slots, **rule.slots}, text=text, rule=rule.name)
        out.append((text, frame))
    return out


def operator_sentences() -> list[str]:
    """The most common operator sentences of the gluing domain, in spoken form (lower case, numbers
    and units as words), one short utterance each."""
    return list(_OPERATOR_SENTENCES)


def vocabulary() -> set[str]:
    """Every word the grammar, the lexicon and the number words can produce (lower case)."""
    words: set[str] = set()
    for rule in RULES:
        for template in rule.parsed:
            words |= template.words
    words |= REQUEST_FRAME.words
    for table in (GLUE_TYPES, PARTS, FIGURINE_ALIASES, PARAMETER_WORDS, NUMBER_WORDS, ORDINALS):
        for phrase in table:
            words.update(phrase.split())
    words.update(FIGURINE_NOUNS)
    words.update(FILLERS)
    words.update(_UNIT_WORDS)
    words.update(("hundred", "and", "point", "number"))
    for sentence in _OPERATOR_SENTENCES:
        words.update(sentence.split())
    return words


def _jsgf_name(name: str) -> str:
    return re.sub(r"[^a-z0-9_]", "_", name)


def jsgf(name: str = "apprentice") -> str:
    """The grammar as a JSGF grammar: one public rule per grammar rule, slots as sub-rules.

    Numbers are spelled out (``<number>`` covers 0-999 with "point" decimals), so the grammar can
    drive a speech recogniser directly.
    """
    lines = ["#JSGF V1.0;", f"grammar {name};", ""]
    digit = " | ".join(_ONES[v] for v in range(1, 10))
    lines += [
        f"<digit> = ( {digit} );",
        "<teen> = ( " + " | ".join(_ONES[v] for v in range(10, 20)) + " );",
        "<tens> = ( " + " | ".join(_TENS.values()) + " ) [ <digit> ];",
        "<under_hundred> = ( <digit> | <teen> | <tens> );",
        "<number> = ( [ <digit> hundred [ and ] ] <under_hundred> | <digit> hundred | zero )"
        " [ point <digit> ];",
        "<speed_unit> = ( millimetres | millimeters | centimetres | centimeters ) ( per | a )"
        " second;",
        "<speed_mm_s> = <number> <speed_unit>;",
        "<point_spacing_mm> = <number> ( millimetres | millimeters );",
    ]
    for slot, table in (("glue_type", GLUE_TYPES), ("part", PARTS), ("parameter", PARAMETER_WORDS)):
        lines.append(f"<{slot}> = ( " + " | ".join(sorted(table)) + " );")
    nouns = " | ".join(FIGURINE_NOUNS)
    ordinals = " | ".join(ORDINALS)
    aliases = " | ".join(sorted(FIGURINE_ALIASES))
    lines.append(
        f"<figurine> = ( {aliases} | ( {nouns} ) ( one | two | three )"
        f" | ( {ordinals} ) ( {nouns} ) );"
    )
    lines.append(
        "<value> = ( <speed_mm_s> | <point_spacing_mm> | <glue_type> | <part> | <figurine> );"
    )
    lines.append("")
    for rule in RULES:
        body = " | ".join(f"( {t.jsgf()} )" for t in rule.parsed)
        lines.append(f"public <{_jsgf_name(rule.name)}> = {body};")
    return "\n".join(lines) + "\n"
