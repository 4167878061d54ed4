"""The apprentice's sentences written in Spanish, where a template beats a machine translation.

:class:`SpanishTemplates` holds the sentences said most often (the greeting, the questions for
missing slots, stop, help, goodbye), written by hand with the same signatures as
:class:`~apprentice.dialogue.nlg.NLG`'s methods; :class:`~apprentice.dialogue.nlg_localised.
LocalisedNLG` uses them, and translates the English of every other sentence.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Sequence

from apprentice.dialogue.states import State
from apprentice.translation import Glossary

__all__ = ["EXPECTED_ES", "FIGURINES_ES", "GLOSSARY", "PARTS_ES", "SpanishTemplates"]

FIGURINES_ES = {"figurine_one": "el oso", "figurine_two": "el conejo", "figurine_three": "el pato"}
PARTS_ES = {"outline": "el contorno", "head": "la cabeza", "body": "el cuerpo"}

#: around the eng-spa translation of the sentences without a template: Apertium makes "the head"
#: "la jefa" (the boss), so the domain's nouns are put in Spanish first (passed through)
GLOSSARY = Glossary(
    before=[
        (r"\bthe head\b", "la cabeza"),
        (r"\bthe body\b", "el cuerpo"),
        (r"\bthe outline\b", "el contorno"),
        (r"\bpoint gluing\b", "encolado por puntos"),
        (r"\bcontinuous gluing\b", "encolado continuo"),
    ]
)

#: what the operator may say in each state, in Spanish (the first hints of "ayuda")
EXPECTED_ES: dict[State, tuple[str, ...]] = {
    State.GREETING: ("una figura con la que trabajar",),
    State.CHOOSE_TASK: ("una figura: el oso o el conejo",),
    State.FILL_PART: ("una parte: el contorno, la cabeza o el cuerpo",),
    State.FILL_GLUE_TYPE: ("cola continua o por puntos",),
    State.FILL_SPACING: ("la distancia entre los puntos de cola, en milímetros",),
    State.FILL_SPEED: ("una velocidad en milímetros por segundo", "'¿qué recomiendas?'"),
    State.CONFIRM: ("sí", "no", "un cambio"),
    State.EXECUTING: ("'para'",),
}


def _join(items: Sequence[str], conjunction: str = "y") -> str:
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" {conjunction} {items[-1]}"


def _name(slot: str, value: str) -> str:
    return (FIGURINES_ES if slot == "figurine" else PARTS_ES).get(value, value)


class SpanishTemplates:
    """Spanish sentences for the methods of :class:`~apprentice.dialogue.nlg.NLG` named here.

    Parameters
    ----------
    seed : int or None
        Seed of the choice among paraphrases.
    translate : callable, optional
        English -> Spanish, for the English pieces a sentence is given (a stop's reason, the
        manager's hints); identity by default.
    """

    glossary = GLOSSARY

    def __init__(self, seed: int | None = 0, translate: Callable[[str], str] | None = None):
        self._rng = random.Random(seed)
        self.translate = translate or (lambda text: text)

    def _pick(self, *options: str) -> str:
        return self._rng.choice(options)

    def greeting(self) -> str:
        """Opening line of a session."""
        return (
            self._pick("¡Hola! Soy tu aprendiz de encolado.", "Hola, estoy listo para ayudar.")
            + " "
            + self._pick(
                "¿Con qué figura trabajamos: el oso o el conejo?",
                "¿Pegamos hoy el oso o el conejo?",
            )
        )

    def hello(self) -> str:
        """Greeting back."""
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
        """What the operator can say."""
        hints = [self.translate(h) for h in expected]
        text = (
            "Puedes decirme qué pegar y cómo, por ejemplo 'pega la cabeza a veinte milímetros "
            "por segundo en modo puntos', pedirme una recomendación, enseñarme una tarea nueva, "
            "volver a enseñarme una parte, o decir 'para' en cualquier momento."
        )
        return text if not hints else f"Ahora espero {_join(hints, 'o')}. " + text

    def expected(self, state: State) -> str:
        """Help with what ``state`` expects first."""
        return self.help(EXPECTED_ES.get(state, ()))

    def ask_for(self, slot: str, options: Sequence[str] = ()) -> str:
        """Question for a missing slot; ``options`` are the admissible values, if few."""
        choice = f": {_join([_name(slot, o) for o in options], 'o')}" if options else ""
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
        return "¿Qué valor uso?"

    def switched(self, figurine: str) -> str:
        """The task switched to another figurine."""
        return f"Vale, {_name('figurine', figurine)}."

    def teaching_started(self) -> str:
        """Teaching mode has begun."""
        return (
            "El modo de enseñanza está activado: ahora soy flexible. Guía mi cabezal de cola a "
            "lo largo del recorrido y di 'termina la demostración' cuando acabes."
        )

    def stopped(self, reason: str = "") -> str:
        """The robot has been stopped."""
        return (
            "Me he parado."
            + (f" {self.translate(reason)}" if reason else "")
            + " "
            + self._pick(
                "¿Continúo, empiezo de nuevo o quieres cambiar algo?",
                "¿Sigo desde donde me paré, vuelvo a empezar o cambiamos algo?",
            )
        )

    def reconfiguring(self) -> str:
        """The task's parameters are cleared to be asked again."""
        return "Vale, configuremos la tarea de nuevo."
