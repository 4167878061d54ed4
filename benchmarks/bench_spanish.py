"""Spanish operator lines understood through Apertium: intent and intent+slot accuracy.

Two hand-written sets of Spanish lines with gold English frames (``tests/dialogue/``):
``dev_es.jsonl`` (30 lines, the domain glossary was tuned on it) and ``heldout_es_blind.jsonl``
(60 lines, written and committed before any code, scored once for the report and kept blind:
never tune on its errors). Each is scored with the glossary (``apprentice nlu --lang es``) and
with raw Apertium (no glossary) for comparison; the goal is >= 90 % intent accuracy on the blind
set. Also the time per line (two Apertium runs each; noisy on a loaded machine).

Run: ``.venv/bin/python benchmarks/bench_spanish.py [--errors]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from apprentice.dialogue.nlu.evaluation import evaluate, load_labelled
from apprentice.dialogue.nlu.translated import TranslatingNLU
from apprentice.translation import Glossary, make_translator

DATA = Path(__file__).resolve().parent.parent / "tests" / "dialogue"
SETS = {"development (tuned on)": "dev_es.jsonl", "blind (held apart)": "heldout_es_blind.jsonl"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--errors", action="store_true", help="print the lines got wrong")
    args = parser.parse_args()
    translator = make_translator()
    systems = {
        "glossary + Apertium": TranslatingNLU(translator, "es"),
        "raw Apertium": TranslatingNLU(translator, "es", glossary=Glossary()),
    }
    print(f"{'set':<24} {'system':<20} {'n':>3} {'intent':>8} {'intent+slots':>13} {'ms/line':>8}")
    for set_name, file in SETS.items():
        rows = load_labelled(DATA / file)
        for system, nlu in systems.items():
            times = []
            for row in rows:
                t0 = time.perf_counter()
                nlu.parse(row["text"])
                times.append(time.perf_counter() - t0)
            score = evaluate(nlu, rows)
            exact = 1 - len(score.errors) / score.n
            print(
                f"{set_name:<24} {system:<20} {score.n:>3} {score.intent_accuracy:>8.1%} "
                f"{exact:>13.1%} {1000 * statistics.median(times):>8.0f}"
            )
            if args.errors and system == "glossary + Apertium":
                for e in score.errors:
                    print(f"    {e['text']!r}: gold {e['gold']}, got {e['predicted']}")
    print("goal: >= 90 % intent accuracy on the blind set (glossary + Apertium)")


if __name__ == "__main__":
    main()
