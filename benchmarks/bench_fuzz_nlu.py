"""Fuzzing the NLU's numbers: absurd slot values, altered values, invalid JSON over fuzzed strings.

Run: ``.venv/bin/python benchmarks/bench_fuzz_nlu.py [--n 10000]``. The strings are the grammar's
own utterances (:func:`apprentice.dialogue.nlu.corpus.generate_utterances`) with their numbers
replaced by fuzzed ones -- signs (``-20``, ``minus twenty``, ``\u221220``), thousands separators,
decimal commas, exponents (``1e-3``, ``1e308``), runs of up to 500 nines, zero, words
(``a thousand``) --, then a third of them mutated character by character, and a tenth pure noise.
For every string it checks the frame that :meth:`NLU.parse` returns:

* **absurd**: a slot value that is infinite, NaN, zero, negative or outside its range
  (:data:`apprentice.dialogue.quantities.QUANTITIES`), or a frame ``json.dumps(...,
  allow_nan=False)`` rejects (the goal is 0);
* **altered**: for a string whose number and unit are known (not mutated, the only value said,
  not negated), a speed or spacing
  in the slots that is not the number said, in millimetres (its sign, magnitude or unit lost);
* **refused**: how many numbers were refused rather than used (that is the intended outcome for
  an absurd number).

Two sets are drawn: a development set (seed 0, looked at while the normaliser was written) and a
held-apart set (seed 1, not looked at), printed side by side.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import time

from apprentice.dialogue.lexicon import NUMBER_WORDS
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.nlu.corpus import generate_utterances
from apprentice.dialogue.quantities import QUANTITIES

_NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])")
_TO_MM = {"mm/s": 1.0, "cm/s": 10.0, "mm": 1.0, "cm": 10.0}
#: a string with one of these words may say a second value, or negate the fuzzed one
_OTHER_VALUES = frozenset(NUMBER_WORDS) | {"not", "no", "rather", "instead", "but", "than"}


def _fuzzed_number(rng: random.Random) -> tuple[str, float | None]:
    """A number as an operator (or an attacker) might type it, and its value (None: unknown)."""
    kind = rng.randrange(10)
    if kind == 0:
        n = rng.randint(1, 500)
        return "9" * n, float("9" * n)
    if kind == 1:
        e = rng.choice([-300, -12, -3, -1, 1, 3, 6, 12, 100, 300, 308, 400])
        m = rng.randint(1, 9)
        return f"{m}e{e}", float(f"{m}e{e}")
    if kind == 2:
        v = rng.randint(1000, 10**9)
        return f"{v:,}", float(v)
    if kind == 3:
        v = rng.randint(1, 200)
        sign = rng.choice(["-", "minus ", "negative ", "\u2212", "- "])
        return f"{sign}{v}", -float(v)
    if kind == 4:
        return rng.choice(["0", "0.0", "0.00", "00"]), 0.0
    if kind == 5:
        a, b = rng.randint(0, 99), rng.randint(1, 9)
        return f"{a},{b}", float(f"{a}.{b}")  # a decimal comma
    if kind == 6:
        return rng.choice(["a thousand", "minus thirty", "two hundred", "zero"]), None
    v = round(rng.uniform(0.01, 300), rng.choice([0, 1, 2]))
    return (str(int(v)) if v.is_integer() else str(v)), v


def _mutate(text: str, rng: random.Random) -> str:
    chars = list(text)
    for _ in range(rng.randint(1, 4)):
        op, i = rng.randrange(3), rng.randrange(len(chars) + 1)
        c = rng.choice("0123456789-+.,eE/ %#\u2212\u00a0\u00b2x")
        if op == 0:
            chars.insert(i, c)
        elif op == 1 and chars:
            del chars[min(i, len(chars) - 1)]
        elif chars:
            chars[min(i, len(chars) - 1)] = c
    return "".join(chars)


def fuzz_set(n: int, seed: int) -> list[tuple[str, float | None, str | None]]:
    """``n`` strings, each with the value and unit of its number when they are known."""
    rng = random.Random(seed)
    base = [t for t, _ in generate_utterances(4 * n, seed=seed)]
    with_numbers = [t for t in base if _NUMBER.search(t)]
    out: list[tuple[str, float | None, str | None]] = []
    while len(out) < n:
        r = rng.random()
        if r < 0.1:
            length = rng.randint(1, 300)
            out.append(("".join(chr(rng.randint(32, 0x2FFF)) for _ in range(length)), None, None))
            continue
        text = rng.choice(with_numbers)
        written, value = _fuzzed_number(rng)
        match = _NUMBER.search(text)
        tail = text[match.end() :].split()
        single = len(_NUMBER.findall(text)) == 1 and not _OTHER_VALUES & set(text.split())
        unit = tail[0] if tail and tail[0] in _TO_MM and single else None
        text = text[: match.start()] + written + text[match.end() :]
        if r < 0.4:
            out.append((_mutate(text, rng), None, None))
        else:
            out.append((text, value, unit))
    return out


def _absurd(frame) -> bool:
    try:
        json.dumps(frame.to_dict(), allow_nan=False)
    except ValueError:
        return True
    for slot, value in frame.slots.items():
        quantity = QUANTITIES.get(slot)
        if quantity is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            return True
        if not quantity.admits(float(value)):
            return True
    return False


def _altered(frame, value: float | None, unit: str | None) -> bool:
    if value is None or unit is None:
        return False
    slot = "speed_mm_s" if unit.endswith("/s") else "point_spacing_mm"
    got = frame.slots.get(slot)
    return got is not None and abs(got - round(value * _TO_MM[unit], 2)) > 1e-6


def run(nlu: NLU, strings) -> dict[str, float]:
    """The counts over one set of fuzzed strings."""
    absurd = altered = refused = known = 0
    examples: list[str] = []
    start = time.perf_counter()
    for text, value, unit in strings:
        frame = nlu.parse(text)
        if _absurd(frame):
            absurd += 1
            if len(examples) < 5:
                examples.append(f"{text[:80]!r} -> {frame.slots}")
        known += value is not None and unit is not None
        altered += _altered(frame, value, unit)
        refused += len(getattr(frame, "refused", ()) or ())
    return {
        "strings": len(strings),
        "absurd": absurd,
        "known value": known,
        "altered": altered,
        "refused numbers": refused,
        "ms per string": 1000 * (time.perf_counter() - start) / len(strings),
        "examples": examples,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="fuzzed strings per set")
    args = parser.parse_args()
    nlu = NLU()
    results = {
        name: run(nlu, fuzz_set(args.n, seed))
        for name, seed in (("development (seed 0)", 0), ("held apart (seed 1)", 1))
    }
    names = list(results)
    print(f"{'':<18}" + "".join(f"{n:>24}" for n in names))
    for key in ("strings", "absurd", "known value", "altered", "refused numbers", "ms per string"):
        cells = "".join(
            f"{results[n][key]:>24.3f}" if key == "ms per string" else f"{results[n][key]:>24d}"
            for n in names
        )
        print(f"{key:<18}{cells}")
    for n in names:
        for example in results[n]["examples"]:
            print(f"absurd in {n}: {example}")


if __name__ == "__main__":
    main()
