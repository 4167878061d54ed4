"""The apprentice's sentences written in Spanish, so that no sentence is a raw machine translation.

:class:`SpanishTemplates` has a method for every sentence of
:class:`~apprentice.dialogue.nlg.NLG`, with the same signature (a test checks it), written by
hand with its slots: the greeting, the questions, the confirmations that state every value, the
knowledge base's violations (one template per rule code, :func:`violation`) and
recommendations, teaching, stop and the errors.

What stays machine-translated is only the *English pieces* a sentence is handed from elsewhere
(:data:`TRANSLATED_PIECES`): a skill's error message, a watchdog alarm's message, a refused
number's explanation and the reason the task parameters give; and the sentence of a violation
whose rule code has no template here (a rule added to ``shapes.ttl`` later). Each is put into a
Spanish sentence around it; :class:`~apprentice.dialogue.nlg_localised.LocalisedNLG` translates
it with the ``translate`` it gives.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from apprentice.dialogue.states import State
from apprentice.messages import Recommendation, TaskParameters, Violation
from apprentice.translation import Glossary

__all__ = [
    "DOING_ES",
    "EXPECTED_ES",
    "FIGURINES_ES",
    "GLOSSARY",
    "PARTS_ES",
    "TRANSLATED_PIECES",
    "SpanishTemplates",
    "describe_parameters",
    "violation",
]

FIGURINES_ES = {"figurine_one": "el oso", "figurine_two": "el conejo", "figurine_three": "el pato"}
PARTS_ES = {"outline": "el contorno", "head": "la cabeza", "body": "el cuerpo"}
_GLUE_TYPES_ES = {"continuous": "continuo", "point": "por puntos"}
_MATERIALS_ES = {"wood": "madera", "plastic": "plástico"}
_SOURCES_ES = {"watchdog": "el vigilante", "robot": "el robot", "operator": "el operario"}
#: a slot's name as the subject of a sentence ("La velocidad se queda en ...")
_PARAMETERS_ES = {
    "speed_mm_s": "la velocidad",
    "glue_type": "el tipo de cola",
    "part": "la parte",
    "figurine": "la figura",
    "point_spacing_mm": "la distancia entre los puntos de cola",
}

#: the English pieces a Spanish sentence is handed and translates (method: its piece)
TRANSLATED_PIECES: dict[str, str] = {
    "error": "the skill's error message",
    "show_again": "the learning's error message",
    "recording_failed": "the recording's error message",
    "cannot_load": "the loading's error message",
    "alarm": "the watchdog alarm's message",
    "cannot_use": "the reason the task parameters refuse a value",
    "refused": "the explanation of a refused number (dialogue/quantities.py)",
    "violations": "the sentence of a rule code without a template here",
    "stopped": "the reason of the stop, when given",
}

#: around the eng-spa translation of the English pieces: Apertium makes "the head" "la jefa"
#: (the boss), so the domain's nouns are put in Spanish first (passed through)
GLOSSARY = Glossary(
    before=[
        (r"\bthe head\b", "la cabeza"),
        (r"\bthe body\b", "el cuerpo"),
        (r"\bthe outline\b", "el contorno"),
        (r"\bpoint gluing\b", "encolado por puntos"),
        (r"\bcontinuous gluing\b", "encolado continuo"),
    ]
)

#: what the operator may say in each state, in Spanish (the first hints of "ayuda"); every
#: quoted order is one the Spanish NLU understands (tests/dialogue/test_spanish_nlg.py)
EXPECTED_ES: dict[State, tuple[str, ...]] = {
    State.GREETING: ("una figura con la que trabajar",),
    State.CHOOSE_TASK: ("una figura: el oso o el conejo",),
    State.FILL_PART: ("una parte: el contorno, la cabeza o el cuerpo",),
    State.FILL_GLUE_TYPE: ("cola continua o por puntos",),
    State.FILL_SPACING: ("la distancia entre los puntos de cola, en milímetros",),
    State.FILL_SPEED: ("una velocidad en milímetros por segundo", "'¿qué velocidad recomiendas?'"),
    State.CONFIRM: ("sí", "no", "un cambio"),
    State.EXECUTING: ("'para'",),
    State.TEACHING: ("'termina la demostración' cuando acabes",),
    State.ADAPTING: ("'termina la demostración' cuando acabes",),
    State.RECORDING: ("un momento de paciencia",),
    State.CONFIRM_DEMONSTRATION: ("sí para aprenderla", "no para enseñármela otra vez"),
    State.LOADING: ("un momento de paciencia",),
    State.LEARNING: ("un momento de paciencia",),
    State.REPEAT_OR_FINISH: ("'otra vez'", "'adiós'", "una tarea nueva"),
    State.STOPPED: ("'continúa'", "'desde el principio'", "'reconfigura'"),
    State.FINISHED: ("'hola' para empezar otra vez",),
}

#: what the manager is doing in each state, for "¿qué haces?"
DOING_ES: dict[State, str] = {
    State.GREETING: "Acabamos de empezar.",
    State.CHOOSE_TASK: "Espero a que elijas una figura.",
    State.FILL_PART: "Espero a saber qué parte pegar.",
    State.FILL_GLUE_TYPE: "Espero a saber si pego de forma continua o por puntos.",
    State.FILL_SPACING: "Espero a saber a qué distancia van los puntos de cola.",
    State.FILL_SPEED: "Espero a saber la velocidad de encolado.",
    State.CONFIRM: "Espero tu visto bueno.",
    State.EXECUTING: "Estoy pegando.",
    State.TEACHING: "Estoy en modo de enseñanza, grabando tu demostración.",
    State.ADAPTING: "Estoy grabando la parte que me vuelves a enseñar.",
    State.RECORDING: "Estoy tomando la demostración que me acabas de dar.",
    State.CONFIRM_DEMONSTRATION: "Espero a saber si aprendo tu demostración.",
    State.LEARNING: "Estoy aprendiendo de tu demostración.",
    State.LOADING: "Estoy cargando una tarea aprendida.",
    State.REPEAT_OR_FINISH: "He terminado la tarea y espero a saber si la repito.",
    State.STOPPED: "Estoy parado.",
    State.FINISHED: "La sesión ha terminado.",
}

_BUSY_ES = {
    State.LEARNING: "Todavía estoy aprendiendo",
    State.LOADING: "Todavía estoy cargando la tarea",
    State.RECORDING: "Todavía estoy tomando tu demostración",
}

#: the knowledge base's "missing_parameter" rule, per parameter
_MISSING_ES = {
    "figurine": "qué figura pegar",
    "part": "qué parte pegar",
    "glue_type": "si pego de forma continua o por puntos",
    "speed_mm_s": "la velocidad de encolado",
    "point_spacing_mm": "la distancia entre los puntos de cola",
}


# ------------------------------------------------------------------ words and phrases
def _join(items: Iterable[str], conjunction: str = "y") -> str:
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" {conjunction} {items[-1]}"


def _number(value: float) -> str:
    """A number as Spanish writes it: a decimal comma (espeak-ng reads "2,5" "dos coma cinco")."""
    return f"{value:g}".replace(".", ",")


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def _de(phrase: str) -> str:
    """ "de" + a noun phrase, contracted ("de el oso" -> "del oso")."""
    return "del " + phrase[3:] if phrase.startswith("el ") else "de " + phrase


def figurine_name(figurine: str | None) -> str:
    """A figurine in a sentence ("el oso"; "la figura gato" for a workpiece ``gato``)."""
    if figurine is None:
        return "la figura"
    key = figurine.replace(" ", "_")  # the knowledge base's labels: "figurine one"
    return FIGURINES_ES.get(key) or "la figura " + figurine.replace("_", " ")


def part_name(part: str) -> str:
    """A part in a sentence ("la cabeza"; "la parte ala" for a part not shipped)."""
    return PARTS_ES.get(part) or f"la parte {part}"


def task_phrase(task: str) -> str:
    """A learned task as an infinitive phrase ("glue_figurine_one" -> "pegar el oso",
    "glue_figurine_one/head" -> "pegar la cabeza del oso")."""
    if not (task.startswith("glue_") and len(task) > 5):
        return task.replace("_", " ")
    figurine, _, part = task[5:].partition("/")
    what = figurine_name(figurine)
    return f"pegar {part_name(part)} {_de(what)}" if part else f"pegar {what}"


def _glue(glue_type: str) -> str:
    """ "el encolado continuo", "el encolado por puntos"."""
    return f"el encolado {_GLUE_TYPES_ES.get(glue_type, glue_type)}"


def _on_material(material: str | None) -> str:
    return f" sobre {_MATERIALS_ES.get(material, material)}" if material else ""


def describe_parameters(p: TaskParameters) -> tuple[str, list[str]]:
    """The object phrase and complements that describe a gluing task, in Spanish.

    >>> obj, more = describe_parameters(TaskParameters(
    ...     part="head", figurine="figurine_one", speed_mm_s=30, glue_type="point",
    ...     point_spacing_mm=2.5))
    >>> obj
    'la cabeza del oso'
    >>> more
    ['a 30 milímetros por segundo', 'con puntos de cola separados 2,5 milímetros']
    """
    if p.part is None:
        obj = figurine_name(p.figurine)
    else:
        part = part_name(p.part)
        obj = part if p.figurine is None else f"{part} {_de(figurine_name(p.figurine))}"
    complements = []
    if p.speed_mm_s is not None:
        complements.append(f"a {_number(p.speed_mm_s)} milímetros por segundo")
    if p.glue_type == "point":
        spacing = (
            f" separados {_number(p.point_spacing_mm)} milímetros"
            if p.point_spacing_mm is not None
            else ""
        )
        complements.append(f"con puntos de cola{spacing}")
    elif p.glue_type == "continuous":
        complements.append("con un cordón continuo de cola")
    return obj, complements


def _value(slot: str, value: Any) -> str:
    if slot == "speed_mm_s":
        return f"{_number(value)} milímetros por segundo"
    if slot == "point_spacing_mm":
        return f"{_number(value)} milímetros"
    if slot == "part":
        return part_name(str(value))
    if slot == "figurine":
        return figurine_name(str(value))
    if slot == "glue_type":
        return "cola continua" if value == "continuous" else "cola por puntos"
    return str(value)


def violation(v: Violation) -> str | None:
    """The Spanish sentence of one broken rule, from its code and values; None for a code
    without a template (the caller translates the English sentence then)."""
    q = v.params
    if v.code == "missing_parameter" and v.path in _MISSING_ES:
        return f"Todavía necesito saber {_MISSING_ES[v.path]}."
    if v.code == "unknown_figurine":
        known = _join(figurine_name(str(f)) for f in q.get("known_figurines") or ())
        return f"No conozco la figura {q.get('figurine')}; conozco {known}."
    if v.code == "unknown_part":
        parts = _join(part_name(str(p)) for p in q.get("known_parts") or ())
        whose = _capital(figurine_name(str(q.get("figurine_label"))))
        return f"{whose} no tiene ninguna parte llamada {q.get('part')}; sus partes son {parts}."
    if v.code == "invalid_speed":
        return "La velocidad debe ser un único número positivo de milímetros por segundo."
    if v.code == "speed_out_of_range" and q.get("speed_mm_s") is not None:
        speed = f"{_number(q['speed_mm_s'])} milímetros por segundo"
        where = (
            f"del rango para {_glue(q['glue_type'])}{_on_material(q.get('material'))}"
            if q.get("glue_type")
            else "de todos los rangos de encolado"
        )
        return (
            f"{speed} está fuera {where}: entre {_number(q['min_mm_s'])} y "
            f"{_number(q['max_mm_s'])} milímetros por segundo."
        )
    if v.code == "spacing_out_of_range" and q.get("point_spacing_mm") is not None:
        return (
            f"Una distancia de {_number(q['point_spacing_mm'])} milímetros entre los puntos está "
            f"fuera del rango para el encolado por puntos{_on_material(q.get('material'))}: "
            f"entre {_number(q['min_mm'])} y {_number(q['max_mm'])} milímetros."
        )
    if v.code == "tool_not_owned":
        return f"El robot {q.get('robot')} no tiene montada la herramienta {q.get('tool')}."
    if v.code == "missing_capability":
        return f"El robot {q.get('robot')} no sabe hacer {q.get('capability')}."
    if v.code == "not_enough_glue" and q.get("needed_ml") is not None:
        return (
            f"Pegar {part_name(str(q.get('part')))} necesita unos {_number(q['needed_ml'])} "
            f"mililitros de cola, pero solo quedan {_number(q.get('level_ml') or 0)} en el "
            "cartucho."
        )
    return None


class SpanishTemplates:
    """Spanish sentences for every method of :class:`~apprentice.dialogue.nlg.NLG`.

    Parameters
    ----------
    seed : int or None
        Seed of the choice among paraphrases.
    translate : callable, optional
        English -> Spanish, for the English pieces a sentence is handed
        (:data:`TRANSLATED_PIECES`); identity by default.
    """

    glossary = GLOSSARY

    def __init__(self, seed: int | None = 0, translate: Callable[[str], str] | None = None):
        self._rng = random.Random(seed)
        self.translate = translate or (lambda text: text)

    def _pick(self, *options: str) -> str:
        return self._rng.choice(options)

    # -------------------------------------------------------------- social
    def introduction(self) -> str:
        """Opening line of a session, said before its first question."""
        return self._pick("¡Hola! Soy tu aprendiz de encolado.", "Hola, estoy listo para ayudar.")

    def opening_question(self) -> str:
        """The session's first question (the one asked again after a greeting)."""
        return self._pick(
            "¿Con qué figura trabajamos: el oso o el conejo?", "¿Pegamos hoy el oso o el conejo?"
        )

    def hello(self) -> str:
        """Greeting back (the question asked before follows it)."""
        return "¡Hola!"

    def acknowledge(self) -> str:
        """A short acknowledgement."""
        return self._pick("Vale.", "De acuerdo.", "Bien.")

    def welcome(self) -> str:
        """Answer to thanks."""
        return self._pick("De nada.", "Encantado de ayudar.")

    def goodbye(self) -> str:
        """Closing line of a session."""
        return self._pick(
            "¡Adiós! He guardado todo lo que he aprendido.",
            "Gracias, adiós. Lo que he aprendido queda guardado para la próxima vez.",
        )

    def session_over(self) -> str:
        """Reply once the session has finished."""
        return "La sesión ha terminado. Di hola para empezar otra."

    def not_understood(self, text: str = "") -> str:
        """Reply to an utterance that was not understood."""
        return self._pick("Perdona, no lo he entendido.", "Me temo que no te he entendido.") + (
            " "
            + self._pick("Di 'ayuda' para saber lo que entiendo.", "¿Puedes decirlo de otra forma?")
        )

    def help(self, expected: Iterable[str] = ()) -> str:
        """What the operator can say, with the replies the current state expects first."""
        hints = list(expected)
        text = (
            "Puedes decirme qué pegar y cómo, por ejemplo 'pega la cabeza a veinte milímetros "
            "por segundo en modo puntos', pedirme una recomendación, enseñarme una tarea nueva, "
            "volver a enseñarme una parte, o decir 'para' en cualquier momento."
        )
        return text if not hints else f"Ahora espero {_join(hints, 'o')}. " + text

    def expected(self, state: State) -> str:
        """Help with what ``state`` expects first."""
        return self.help(EXPECTED_ES.get(state, ()))

    # -------------------------------------------------------------- slots and confirmation
    def ask_for(self, slot: str, options: Sequence[str] = ()) -> str:
        """Question for a missing slot; ``options`` are the admissible values, if few."""
        choice = f": {_join([_value(slot, o) for o in options], 'o')}" if options else ""
        if slot == "figurine":
            return self._pick("¿Con qué figura trabajo", "¿Qué figura es") + f"{choice}?"
        if slot == "part":
            return self._pick("¿Qué parte pego", "¿Qué pego") + f"{choice}?"
        if slot == "speed_mm_s":
            return (
                self._pick("¿A qué velocidad pego?", "¿Con qué rapidez pego?")
                + " También puedes pedirme una recomendación."
            )
        if slot == "glue_type":
            return self._pick("¿Cola continua o por puntos?", "¿Un cordón continuo o puntos?")
        if slot == "point_spacing_mm":
            return self._pick(
                "¿A qué distancia pongo los puntos de cola?",
                "¿Qué distancia entre los puntos de cola?",
            )
        return f"¿Qué valor uso para {_PARAMETERS_ES.get(slot, slot)}?"

    def _noted_phrases(self, changes: Mapping[str, Any]) -> list[str]:
        phrases = []
        for slot, value in changes.items():
            if slot == "point_spacing_mm":
                phrases.append(f"puntos separados {_number(value)} milímetros")
            elif slot in ("speed_mm_s", "glue_type", "part", "figurine"):
                phrases.append(_value(slot, value))
        return phrases

    def noted(self, changes: Mapping[str, Any], corrected: bool = False) -> str:
        """Acknowledge slot values the operator gave ("Cola por puntos, entonces.")."""
        phrases = self._noted_phrases(changes)
        if not phrases:
            return self.acknowledge()
        said = _join(phrases)
        if corrected:
            return self._pick(f"Perdona, entonces {said}.", f"Vale, {said} en su lugar.")
        return self._pick(f"{_capital(said)}.", f"Vale, {said}.")

    def configuration(self, p: TaskParameters) -> str:
        """The task frame so far ("La tarea hasta ahora: la cabeza del oso a ...")."""
        if not any(getattr(p, k) is not None for k in TaskParameters.model_fields if k != "task"):
            return "Todavía no hay nada configurado."
        obj, complements = describe_parameters(p)
        return "La tarea hasta ahora: " + " ".join([obj, *complements]) + "."

    def propose(self, p: TaskParameters) -> str:
        """Offer to execute the configured task ("¿Pego la cabeza del oso a ...?")."""
        obj, complements = describe_parameters(p)
        return f"¿Pego {' '.join([obj, *complements])}?"

    def announce(self, p: TaskParameters, tense: str = "progressive", rest: bool = False) -> str:
        """Say what is being done or has been done ("Estoy pegando ...", "He pegado ...");
        ``rest``: the rest of a stopped execution."""
        obj, complements = describe_parameters(p)
        verb = {
            "progressive": "Estoy pegando",
            "perfect": "He pegado",
            "future": "Pegaré",
            "past": "Pegué",
            "present": "Pego",
        }[tense]
        what = f"el resto {_de(obj)}" if rest else obj
        return f"{verb} {' '.join([what, *complements])}."

    def executed(self, p: TaskParameters, summary: dict | None = None) -> str:
        """Report a finished execution, then ask whether to repeat."""
        text = self.announce(p, "perfect")
        if summary and "glue_ml" in summary:
            text += f" He usado {_number(round(summary['glue_ml'], 2))} mililitros de cola."
        return text + " " + self._pick("¿Hago otra, o hemos terminado?", "¿Otra vez, o ya está?")

    # -------------------------------------------------------------- knowledge base
    def violations(
        self, violations: Sequence[Violation], recommendations: Sequence[Recommendation] = ()
    ) -> str:
        """Explain why a task cannot be executed, and what would be admissible."""
        if not violations:
            return ""
        lead = self._pick("Todavía no puedo hacerlo.", "Así no va a funcionar.", "Hay un problema.")
        reasons = " ".join(violation(v) or self.translate(v.text) for v in violations)
        text = f"{lead} {reasons}"
        wrong = {v.path for v in violations}
        useful = [r for r in recommendations if r.parameter in wrong]
        if useful:
            text += " " + self.recommendation(useful, offer=True)
        return text

    def recommendation(self, recs: Sequence[Recommendation], offer: bool = True) -> str:
        """Put recommendations into words ("Para el encolado por puntos sobre madera recomiendo
        ...")."""
        if not recs:
            return "No tengo ninguna recomendación para eso."
        first = recs[0]
        parts = []
        for r in recs:
            unit = "milímetros por segundo" if r.unit == "mm/s" else "milímetros"
            value = f"{_number(r.value)} {unit}"
            what = (
                "una velocidad de " + value
                if r.parameter == "speed_mm_s"
                else (f"puntos de cola separados {value}" if r.parameter == "point_spacing_mm"
                      else value)
            )  # fmt: skip
            if r.minimum is not None and r.maximum is not None:
                what += f" (entre {_number(r.minimum)} y {_number(r.maximum)})"
            parts.append(what)
        where = _on_material(first.material)
        text = f"Para {_glue(first.glue_type)}{where} recomiendo {_join(parts)}."
        if offer:
            text += " " + self._pick("¿Lo uso?", "¿Quieres que lo use?")
        return text

    # -------------------------------------------------------------- teaching and models
    def teaching_started(self) -> str:
        """Teaching mode has begun."""
        return (
            "El modo de enseñanza está activado: ahora soy flexible. Guía mi cabezal de cola a "
            "lo largo del recorrido y di 'termina la demostración' cuando acabes."
        )

    def demonstration_received(self, n_samples: int, duration_s: float) -> str:
        """Ask to confirm a recorded demonstration."""
        return (
            f"He grabado {n_samples} muestras en {_number(round(duration_s, 1))} segundos. "
            + self._pick("¿La aprendo?", "¿Quieres que guarde esta demostración?")
        )

    def learned(self, task: str, n_kernels: int) -> str:
        """A task was learned from a demonstration."""
        what = task_phrase(task)
        what = "a " + what if what.startswith("pegar ") else what
        return f"He aprendido {what} con {n_kernels} núcleos. Queda guardado."

    def adapting(self, part: str) -> str:
        """Partial re-teaching of one part has begun."""
        return (
            f"Enséñame otra vez {part_name(part)}: guía mi cabezal de cola solo a lo largo de "
            "esa parte y di 'termina la demostración' cuando acabes."
        )

    def adapted(self, part: str, new: int, old: int, total: int) -> str:
        """A part was re-learned with ``new`` kernels, adjusting ``old`` kernels around it."""
        return (
            f"He vuelto a aprender {part_name(part)} con {new} núcleos nuevos, ajustando {old} "
            f"de los antiguos donde se une ({total} núcleos en total)."
        )

    def loaded(self, task: str) -> str:
        """A learned model was loaded."""
        return f"He cargado lo que aprendí para {task_phrase(task)}."

    def list_tasks(self, names: Sequence[str], total: int | None = None) -> str:
        """Which tasks are learned: ``names``, the first of ``total`` (default: all of them)."""
        total = len(names) if total is None else total
        if not names:
            return "Todavía no he aprendido ninguna tarea. Puedes enseñarme una."
        phrases = _join(task_phrase(n) for n in names)
        if total > len(names):
            return f"Conozco {total} tareas, entre ellas {phrases}."
        return f"Sé {phrases}."

    # -------------------------------------------------------------- the session's course
    def busy(self, state: State) -> str:
        """Reply to a command while the robot is busy in ``state``."""
        return _BUSY_ES.get(state, "Ahora mismo estoy pegando") + ". Di 'para' si quieres que pare."

    def status(self, state: State, p: TaskParameters, n_learned: int) -> str:
        """What the robot is doing, the task's configuration and how many tasks it knows."""
        doing = self.announce(p, "progressive") if state == State.EXECUTING else DOING_ES[state]
        tasks = "una tarea aprendida" if n_learned == 1 else f"{n_learned} tareas aprendidas"
        return f"{doing} {self.configuration(p)} Conozco {tasks}."

    def glue_left(self, volume_ml: float) -> str:
        """How much glue is left."""
        return f"Quedan {_number(round(volume_ml, 1))} mililitros de cola."

    # -------------------------------------------------------------- values that cannot be used
    def nothing_to_adjust(self, slot: str) -> str:
        """Reply to "más rápido" (or "más separados") when no speed (or spacing) is set."""
        what = "ninguna velocidad" if slot == "speed_mm_s" else "ninguna distancia"
        return f"Todavía no hay {what} fijada."

    def unknown_figurine(self, figurine: str, known: Iterable[str]) -> str:
        """A figurine the knowledge base does not know, and those it does."""
        return f"No conozco {figurine_name(figurine)}. Conozco {_join(map(figurine_name, known))}."

    def not_positive(self, slot: str) -> str:
        """A speed or spacing of zero or less."""
        what = "La velocidad" if slot == "speed_mm_s" else "La distancia"
        return f"{what} debe ser mayor que cero."

    def cannot_use(self, reason: str) -> str:
        """A value the task parameters refuse, with the reason (translated)."""
        return f"No puedo usar eso: {self.translate(reason).rstrip('.')}."

    def next_time(self, changes: Mapping[str, Any]) -> str:
        """Changes said while the robot works, kept for the next run."""
        said = _join(self._noted_phrases(changes)) or "lo que has dicho"
        return f"La próxima vez usaré {said}."

    def refused(self, sentence: str, slot: str, kept: object | None) -> str:
        """A number that cannot be used (``sentence``, English, translated), and the value
        that stays (if one was set)."""
        said = self.translate(sentence) if sentence else ""
        if kept is None:
            return said
        stays = f"{_capital(_PARAMETERS_ES[slot])} se queda en {self.value(slot, kept)}."
        return f"{said} {stays}".strip()

    def value(self, slot: str, value: Any) -> str:
        """A slot's value in words ("30 milímetros por segundo")."""
        return _value(slot, value)

    # -------------------------------------------------------------- configuring
    def what_to_change(self) -> str:
        """After a "no" to a proposal."""
        return "¿Qué cambio?"

    def switched(self, figurine: str) -> str:
        """The task switched to another figurine."""
        return f"Vale, {figurine_name(figurine)}."

    def reconfiguring(self) -> str:
        """The task's parameters are cleared to be asked again."""
        return "Vale, configuremos la tarea de nuevo."

    def which_glue_type(self, recommendations: Sequence[str] = ()) -> str:
        """Ask for the glue type, after the recommendations for each (if given)."""
        if recommendations:
            return " ".join(recommendations) + " ¿Qué tipo de cola quieres?"
        return "¿Para qué tipo de cola: continua o por puntos?"

    # -------------------------------------------------------------- teaching
    def not_learned(self, figurine: str, reteach: bool = False) -> str:
        """A task not learned yet: offer teaching mode, or (``reteach``) say there is nothing to
        re-teach."""
        lead = f"Todavía no he aprendido a pegar {figurine_name(figurine)}"
        if reteach:
            return f"{lead}, así que no hay nada que volver a enseñar."
        return f"{lead}. ¿Empezamos el modo de enseñanza?"

    def which_figurine_to_teach(self, figurines: Iterable[str]) -> str:
        """Ask which figurine the operator will teach."""
        return f"¿Qué figura me vas a enseñar: {_join(map(figurine_name, figurines), 'o')}?"

    def no_teaching(self) -> str:
        """Teaching mode cancelled."""
        return "Vale, sin enseñanza entonces."

    def already_teaching(self) -> str:
        """Reply to "enséñame" in teaching mode."""
        return (
            "Ya estamos en modo de enseñanza. Guía mi cabezal de cola y luego di 'termina la "
            "demostración'."
        )

    def recording_failed(self, message: str) -> str:
        """The demonstration could not be taken."""
        return f"No he podido grabar una demostración: {self.translate(message)}"

    def learning_now(self) -> str:
        """The demonstration is being learned."""
        return "La estoy aprendiendo ahora."

    def demonstration_forgotten(self) -> str:
        """The operator did not want the demonstration."""
        return (
            "Vale, la he olvidado. Enséñamela otra vez y di 'termina la demostración' cuando "
            "acabes."
        )

    def show_again(self, message: str) -> str:
        """Learning failed: why, and ask for the demonstration again."""
        return self.error(message) + " Por favor, enséñamela otra vez."

    def learned_late(self, skill: str, task: str) -> str:
        """A learning that finished after a stop: it is stored all the same."""
        what = "aprender" if skill == "teach" else "volver a aprender"
        return f"Por cierto, he terminado de {what} a {task_phrase(task)}; queda guardado."

    def demonstration_not_kept(self, part: str = "") -> str:
        """A demonstration taken while the operator said stop is dropped."""
        again = f"vuelve a enseñar {part_name(part)}" if part else "enséñame"
        return (
            "La demostración que estaba tomando cuando dijiste 'para' no se guarda; "
            f"di '{again}' para enseñármela otra vez."
        )

    def cannot_load(self, message: str) -> str:
        """A learned task could not be loaded."""
        return f"No puedo cargar esa tarea: {self.translate(message)}"

    # -------------------------------------------------------------- stop and errors
    def stopped(self, reason: str = "") -> str:
        """The robot has been stopped."""
        return (
            "Me he parado."
            + (f" {self.translate(reason)}" if reason else "")
            + " "
            + self._pick(
                "Di 'continúa' para pegar el resto, 'desde el principio' para volver a empezar, "
                "o 'reconfigura' para cambiar la tarea.",
                "¿Continúo, empiezo desde el principio o quieres cambiar algo?",
            )
        )

    def alarm(self, source: str, message: str) -> str:
        """A watchdog alarm stopped the robot."""
        who = _SOURCES_ES.get(source, source)
        return f"Alarma {_de(who)}: {self.translate(message)} " + self.stopped()

    def stopped_before_moving(self) -> str:
        """A stop that came before the robot began to move."""
        return "El robot todavía no había empezado a moverse."

    def stopped_after(self, fraction: float) -> str:
        """How much of the path was done when the robot stopped."""
        return f"El robot se ha parado tras el {100 * fraction:.0f} por ciento del recorrido."

    def error(self, message: str) -> str:
        """Explain a failure of a skill (its message translated)."""
        return f"Algo ha fallado: {self.translate(message)}"

    # -------------------------------------------------------------- confirmations
    def propose_resume(self, p: TaskParameters, phase: float) -> str:
        """Offer to glue the rest of a stopped execution (every value stated)."""
        obj, complements = describe_parameters(p)
        what = " ".join([f"el resto {_de(obj)}", *complements])
        return f"¿Pego {what}, desde donde me paré al {100 * phase:.0f} por ciento?"

    def propose_restart(self, p: TaskParameters, phase: float | None = None) -> str:
        """Offer to glue a stopped task again from the beginning (every value stated)."""
        obj, complements = describe_parameters(p)
        text = f"¿Pego {' '.join([obj, *complements])} desde el principio?"
        if phase:
            text += f" El primer {100 * phase:.0f} por ciento ya tiene cola y recibirá más."
        return text

    def resume_or_restart(self, p: TaskParameters, phase: float) -> str:
        """Ask whether to continue a stopped execution or start it again (every value stated)."""
        obj, complements = describe_parameters(p)
        return (
            f"Me paré tras el {100 * phase:.0f} por ciento {_de(obj)}, {', '.join(complements)}. "
            "¿Continúo desde donde me paré o empiezo de nuevo desde el principio?"
        )

    def which_of_two(self) -> str:
        """A yes to an either-or question."""
        return (
            "Por favor, di 'continúa' para pegar el resto o 'desde el principio' para volver a "
            "empezar."
        )

    def nothing_to_resume(self) -> str:
        """A request to continue when no execution was stopped half-way."""
        return "No hay nada que continuar: ningún encolado de esta tarea se paró a medias."

    def derived(self, target: str, source: str) -> str:
        """A task made as a copy of another."""
        return (
            f"Vale: {figurine_name(target)} empieza como una copia de lo que aprendí para "
            f"{figurine_name(source)}."
        )

    def already_learned(self, target: str) -> str:
        """A copy refused because the target's task is learned already."""
        return (
            f"Ya he aprendido a pegar {figurine_name(target)}; conservo su tarea. Di 'vuelve a "
            "enseñar la cabeza' (u otra parte) para cambiar una parte."
        )

    def glue_points(self, n: int | None, p: TaskParameters) -> str:
        """Answer "¿cuántos puntos de cola serán?"."""
        if p.glue_type != "point":
            return (
                "Ninguno: la tarea está configurada para encolado continuo, un cordón sin puntos."
            )
        if n is None:
            return "Todavía no puedo contarlos: necesito la parte y la distancia entre los puntos."
        obj, _ = describe_parameters(p.model_copy(update={"speed_mm_s": None, "glue_type": None}))
        return (
            f"Serán {n} puntos de cola a lo largo {_de(obj)}, separados "
            f"{_number(p.point_spacing_mm or 0.0)} milímetros."
        )
