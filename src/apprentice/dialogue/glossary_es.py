"""The Spanish domain glossary: what Apertium's spa-eng pair gets wrong in the operator's words.

Raw Apertium makes "pega la cabeza a treinta milímetros por segundo" into "It #paste the head
to thirty millimetres by second" and "detén el robot" into "Detain the robot". ``before``
puts the domain words in English before the translation (Apertium passes a word it does not
know through, marked ``*``); ``after`` turns the translation's third person (Spanish
imperatives are translated as "It changes ...") into the English imperative and mends the
domain's phrases. Tuned on ``tests/dialogue/dev_es.jsonl`` only, never on the blind set.
"""

from __future__ import annotations

from apprentice.translation import Glossary

__all__ = ["SPANISH"]

_B = r"(?<!\w)"  # a word boundary that works before accented letters
_E = r"(?!\w)"

SPANISH = Glossary(
    before=[
        # units and numbers before anything else reads them
        (rf"{_B}mil[ií]metros?\s+(por|al|cada|/)\s+segundo{_E}", " mm/s"),
        (rf"{_B}cent[ií]metros?\s+(por|al|cada|/)\s+segundo{_E}", " cm/s"),
        (rf"{_B}mil[ií]metros?{_E}", " mm"),
        # stop, from anywhere
        (rf"{_B}(det[eé]n(te|ga|gase)?|alto|frena){_E}", "stop"),
        # "para" is also "for": a stop only where an order stands, at the start
        (
            rf"^[¡\s]*(espera,?\s*)?p[aá]ra(te)?{_E}"
            r"(?=\s*([!.,]|$|ya|ahora|todo|el robot|el brazo))",
            "stop",
        ),
        (rf"{_B}parada\s+de\s+emergencia{_E}", "emergency stop"),
        # gluing
        (
            rf"{_B}(pega|pegue|pegar|encola|aplica\s+(la\s+)?(cola|pegamento)\s+(a|en))(?=\s)",
            "glue",
        ),
        (rf"{_B}(pegamento|cola)\s+continu[oa]{_E}", "continuous glue"),
        (rf"{_B}(pegamento|cola){_E}", "glue"),
        (rf"{_B}(en\s+)?modo\s+(de\s+)?puntos{_E}", " point mode"),
        (rf"{_B}(con\s+)?puntos{_E}", " with dots"),
        (rf"{_B}continu[oa]{_E}", "continuous"),
        # the figurines and parts Apertium would gender or miss
        (rf"{_B}el\s+contorno{_E}", "the outline"),
        (rf"{_B}contorno{_E}", "outline"),
        (rf"{_B}pato{_E}", "duck"),
        (rf"{_B}figura{_E}", "figurine"),
        # questions Apertium words badly
        (rf"{_B}qu[eé] haces{_E}", "what are you doing"),
        (rf"{_B}qu[eé] puedo decir(te|le)?{_E}", "what can I say"),
        (rf"{_B}c[oó]mo dices{_E}", "pardon"),
        # teaching
        (rf"{_B}(vuelve\s+a\s+enseñar|re-?enseña)(te)?{_E}", "redo"),
        (rf"{_B}modo\s+de\s+enseñanza{_E}", "teaching mode"),
    ],
    after=[
        (r"\bmillimetres? by second\b", "mm/s"),
        (r"\bby second\b", "per second"),
        (r"\bmore slowly\b", "slower"),
        (r"\bupload", "load"),
        (r"\b(which|what) (\w+) recommend( me)?\b", r"\1 \2 do you recommend"),
        # Apertium translates the tú imperative as a third person: "It changes to the rabbit"
        (r"^(it|he|she) (goes)\b", r"go"),
        (r"^(it|he|she) (\w+?)(ch|sh|ss|x)es\b", r"\2\3"),
        (r"^(it|he|she) (\w+?)ies\b", r"\2y"),
        (r"^(it|he|she) (\w+?[^s])s\b", r"\2"),
        (r"^(it|he|she) (\w+)\b", r"\2"),
    ],
)
