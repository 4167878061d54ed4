"""The spoken form of written operator text: what a speaker says and a recogniser writes.

``"Glue at 25 mm/s!"`` -> ``["glue", "at", "twenty", "five", "millimetres", "per", "second"]``.
References for word error rates, the domain language model and the grammar are all in this form.
"""

from __future__ import annotations

import re

_ONES = ("zero one two three four five six seven eight nine ten eleven twelve thirteen fourteen "
         "fifteen sixteen seventeen eighteen nineteen").split()  # fmt: skip
_TENS = "_ _ twenty thirty forty fifty sixty seventy eighty ninety".split()
_UNITS = {
    "mm/s": "millimetres per second", "cm/s": "centimetres per second", "m/s": "metres per second",
    "in/s": "inches per second", "mm/min": "millimetres per minute", "mm": "millimetres",
    "cm": "centimetres", "%": "percent", "&": "and",
}  # fmt: skip
_TOKEN = re.compile(r"\d+(?:\.\d+)?|[a-z]+/[a-z]+|[a-z]+(?:'[a-z]+)?|%|&")


def number_words(value: int) -> list[str]:
    """An integer 0..999999 in words: ``125`` -> ``["one", "hundred", "twenty", "five"]``."""
    if not isinstance(value, int) or not 0 <= value < 1_000_000:
        raise ValueError(f"value must be an int in [0, 999999], got {value!r}")
    if value < 20:
        return [_ONES[value]]
    if value < 100:
        tens, ones = divmod(value, 10)
        return [_TENS[tens]] + ([_ONES[ones]] if ones else [])
    if value < 1000:
        hundreds, rest = divmod(value, 100)
        return [_ONES[hundreds], "hundred"] + (number_words(rest) if rest else [])
    thousands, rest = divmod(value, 1000)
    return [*number_words(thousands), "thousand"] + (number_words(rest) if rest else [])


def spoken_words(text: str) -> list[str]:
    """Tokenise written text into the words a speaker would say.

    Lower-cases, drops punctuation, writes numbers (``12.5`` -> ``twelve point five``) and unit
    abbreviations (``mm/s``) out in words.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    words: list[str] = []
    for tok in _TOKEN.findall(text.lower().replace("\u2019", "'")):
        if tok[0].isdigit():
            whole, _, frac = tok.partition(".")
            words += number_words(int(whole))
            if frac:
                words += ["point", *(_ONES[int(d)] for d in frac)]
        elif tok in _UNITS:
            words += _UNITS[tok].split()
        elif "/" in tok:
            words += tok.split("/")
        else:
            words.append(tok)
    return words


def spoken(text: str) -> str:
    """:func:`spoken_words` joined by single spaces."""
    return " ".join(spoken_words(text))
