"""The Spanish sentences: a hand-written template for every English one, their slots, and the
orders they quote understood by the Spanish NLU (the real Apertium)."""

from __future__ import annotations

import asyncio
import doctest
import inspect
import re

import pytest
import rdflib

from apprentice.app.session import Session, SessionConfig
from apprentice.dialogue.nlg import NLG
from apprentice.dialogue.nlg_es import (
    DOING_ES,
    EXPECTED_ES,
    TRANSLATED_PIECES,
    SpanishTemplates,
    violation,
)
from apprentice.dialogue.nlg_localised import LocalisedNLG
from apprentice.dialogue.nlu.translated import TranslatingNLU
from apprentice.dialogue.states import State
from apprentice.knowledge import KnowledgeBase
from apprentice.knowledge.validation import Validator, shapes_path
from apprentice.messages import Recommendation, TaskParameters, Violation
from apprentice.translation import ApertiumTranslator

ENGLISH_SENTENCES = sorted(
    name for name, member in inspect.getmembers(NLG, inspect.isfunction) if not name.startswith("_")
)
BEAR_HEAD = TaskParameters(
    figurine="figurine_one", part="head", glue_type="point", speed_mm_s=20, point_spacing_mm=2.5
)


def _parameters(function) -> list[tuple[str, object]]:
    return [(p.name, p.default) for p in inspect.signature(function).parameters.values()]


@pytest.mark.parametrize("name", ENGLISH_SENTENCES)
def test_every_english_sentence_has_a_spanish_template(name):
    """A new NLG method without its Spanish template fails here, rather than being said in
    raw machine translation (LocalisedNLG's last resort)."""
    spanish = getattr(SpanishTemplates, name, None)
    assert spanish is not None, f"SpanishTemplates.{name} is missing (dialogue/nlg_es.py)"
    assert _parameters(spanish) == _parameters(getattr(NLG, name))


def test_the_translated_pieces_are_named_methods():
    assert set(TRANSLATED_PIECES) <= set(ENGLISH_SENTENCES)


def test_every_state_has_its_spanish_hints_and_doing():
    assert set(EXPECTED_ES) == set(State) and set(DOING_ES) == set(State)


class _Refuse:
    """A translator that must not be asked: the sentence is a template."""

    def translate(self, text, source, target):
        raise AssertionError(f"machine-translated: {text!r}")


@pytest.fixture
def nlg():
    return LocalisedNLG(_Refuse(), "es", seed=0)


def test_confirmations_state_every_value_in_spanish(nlg):
    assert nlg.propose(BEAR_HEAD) == (
        "¿Pego la cabeza del oso a 20 milímetros por segundo con puntos de cola separados "
        "2,5 milímetros?"
    )
    resume = nlg.propose_resume(BEAR_HEAD, 0.4)
    assert resume.startswith("¿Pego el resto de la cabeza del oso a 20 milímetros por segundo")
    assert resume.endswith("desde donde me paré al 40 por ciento?")
    restart = nlg.propose_restart(BEAR_HEAD.model_copy(update={"glue_type": "continuous"}), 0.3)
    assert restart == (
        "¿Pego la cabeza del oso a 20 milímetros por segundo con un cordón continuo de cola "
        "desde el principio? El primer 30 por ciento ya tiene cola y recibirá más."
    )
    assert nlg.resume_or_restart(BEAR_HEAD, 0.5).startswith(
        "Me paré tras el 50 por ciento de la cabeza del oso, a 20 milímetros por segundo, con "
    )
    assert nlg.noted({"speed_mm_s": 12.5, "part": "body"}) in (
        "12,5 milímetros por segundo y el cuerpo.",
        "Vale, 12,5 milímetros por segundo y el cuerpo.",
    )
    assert nlg.announce(BEAR_HEAD, "perfect", rest=True).startswith("He pegado el resto de la")


def test_recommendations_in_spanish(nlg):
    recs = [
        Recommendation(parameter="speed_mm_s", value=15, unit="mm/s", glue_type="point",
                       material="wood", minimum=5, maximum=30),
        Recommendation(parameter="point_spacing_mm", value=8, unit="mm", glue_type="point"),
    ]  # fmt: skip
    text = nlg.recommendation(recs, offer=False)
    assert text == (
        "Para el encolado por puntos sobre madera recomiendo una velocidad de 15 milímetros por "
        "segundo (entre 5 y 30) y puntos de cola separados 8 milímetros."
    )
    assert nlg.recommendation([]) == "No tengo ninguna recomendación para eso."


@pytest.fixture(scope="module")
def validator():
    kb = KnowledgeBase.in_memory()
    yield Validator(kb)
    kb.close()


@pytest.mark.parametrize(
    ("params", "expected"),
    [
        (
            TaskParameters(figurine="figurine_one", part="head", glue_type="point",
                           speed_mm_s=500, point_spacing_mm=10),
            "500 milímetros por segundo está fuera del rango para el encolado por puntos sobre "
            "madera: entre 5 y 30 milímetros por segundo.",
        ),
        (
            TaskParameters(figurine="figurine_one", part="head", glue_type="point",
                           speed_mm_s=20, point_spacing_mm=100),
            "Una distancia de 100 milímetros entre los puntos está fuera del rango para el "
            "encolado por puntos sobre madera: entre 4 y 20 milímetros.",
        ),
        (
            TaskParameters(figurine="figurine_one", part="tail"),
            "El oso no tiene ninguna parte llamada tail; sus partes son el cuerpo, la cabeza y "
            "el contorno.",
        ),
        (TaskParameters(figurine="cat"), "No conozco la figura cat; conozco el oso y el conejo."),
        (TaskParameters(figurine="figurine_one"), "Todavía necesito saber qué parte pegar."),
    ],
)  # fmt: skip
def test_the_knowledge_bases_violations_in_spanish(validator, nlg, params, expected):
    report = validator.validate(params)
    assert expected in [violation(v) for v in report.violations]
    assert expected in nlg.violations(report.violations)  # _Refuse: no sentence translated


def _rules() -> list[tuple[str, str | None, str]]:
    """(code, parameter, English message) of every rule in shapes.ttl."""
    aps = rdflib.Namespace("https://w3id.org/apprentice/gluing/shapes#")
    shapes = rdflib.Graph().parse(shapes_path())
    sh = rdflib.Namespace("http://www.w3.org/ns/shacl#")
    rules = set()
    for node, code in shapes.subject_objects(rdflib.URIRef(aps + "code")):
        parameter = shapes.value(node, rdflib.URIRef(aps + "parameter"))
        message = shapes.value(node, sh.message)
        rules.add((str(code), str(parameter) if parameter else None, str(message)))
    return sorted(rules, key=str)


def test_every_rule_of_the_shapes_has_a_spanish_sentence():
    """A rule added to shapes.ttl without its Spanish template fails here (it would be said
    in machine translation)."""
    rules = _rules()
    assert len(rules) >= 10
    for code, parameter, message in rules:
        names = set(re.findall(r"\{(\w+)\}", message)) - {"on_material"}
        params = {
            n: (12.0 if n.endswith(("_mm_s", "_mm", "_ml")) else ["head"] if "known" in n else n)
            for n in names
        }
        v = Violation(code=code, params=params, text=message, path=parameter)
        assert violation(v), f"no Spanish sentence for the rule {code} ({parameter})"


def test_only_the_english_pieces_are_translated():
    asked = []

    class Recording:
        def translate(self, text, source, target):
            asked.append(text)
            return [f"<{text}>"]

    nlg = LocalisedNLG(Recording(), "es")
    assert nlg.error("the arm is out of reach") == "Algo ha fallado: <the arm is out of reach>"
    assert nlg.learned("glue_figurine_two", 30) == (
        "He aprendido a pegar el conejo con 30 núcleos. Queda guardado."
    )
    assert asked == ["the arm is out of reach"]


@pytest.fixture(scope="module")
def spanish_nlu():
    return TranslatingNLU(ApertiumTranslator(), "es")


#: the orders the Spanish sentences quote, and what the operator means by them
QUOTED = {
    "para": "stop",
    "termina la demostración": "teach_stop",
    "continúa": "resume",
    "desde el principio": "restart",
    "reconfigura": "reconfigure",
    "otra vez": "repeat",
    "adiós": "finish",
    "hola": "greet",
    "ayuda": "help",
    "enséñame": "teach_start",
    "vuelve a enseñar la cabeza": "adapt",
    "¿qué velocidad recomiendas?": "ask_recommendation",
    "pega la cabeza a veinte milímetros por segundo en modo puntos": "execute",
}


def _quoted_orders() -> set[str]:
    templates = SpanishTemplates(seed=None)
    said = [
        templates.help(),
        templates.which_of_two(),
        templates.already_learned("figurine_one"),
        templates.demonstration_not_kept("head"),
        templates.demonstration_not_kept(),
        templates.teaching_started(),
        templates.not_understood(),
        templates.busy(State.LEARNING),
        *(templates.stopped() for _ in range(8)),
        *(hint for hints in EXPECTED_ES.values() for hint in hints),
    ]
    return {q for text in said for q in re.findall(r"'([^']+)'", text)}


def test_every_order_the_spanish_sentences_quote_is_understood(spanish_nlu):
    quoted = _quoted_orders()
    assert quoted <= set(QUOTED), quoted - set(QUOTED)
    for text in quoted:
        assert spanish_nlu.parse(text).intent == QUOTED[text], text


async def _greeted_mid_session(language: str, models) -> tuple[str, list[str], list[str]]:
    spanish = language == "es"
    config = SessionConfig(
        models_dir=models,
        nlu=TranslatingNLU(ApertiumTranslator(), "es") if spanish else None,
        nlg=LocalisedNLG(ApertiumTranslator(), "es") if spanish else None,
    )
    async with Session(config) as session:
        await session.settle()
        (opening,) = [text for _, text in session.transcript]
        at_start = await session.say("hola" if spanish else "hello")
        await session.say("el oso" if spanish else "the bear")
        later = await session.say("hola" if spanish else "hello")
        return opening, at_start, later


@pytest.mark.parametrize("language", ["en", "es"])
def test_a_greeting_is_answered_briefly_with_the_pending_question(language, tmp_path):
    opening, at_start, later = asyncio.run(_greeted_mid_session(language, tmp_path))
    hello = "¡Hola!" if language == "es" else "Hello!"
    introduction, question = re.match(r"(.+?[.!]) (\W?[A-Z].+)$", opening).groups()
    assert at_start == [hello, question]  # not the whole introduction again
    assert later[0] == hello and len(later) == 2 and later[1].endswith("?")
    assert introduction not in " ".join(at_start + later)
    assert ("parte" if language == "es" else "part") in later[1]


def test_the_examples_in_the_docstrings_hold():
    from apprentice.dialogue import nlg_es

    assert doctest.testmod(nlg_es).failed == 0
