"""Choosing Whisper's agreement rule on the development data, and what it gives there.

Development sets only, none held apart: the espeak-ng *training* voices
(``data/speech/whisper_nbest.jsonl``, read by a corrector trained on the other voices, 4 folds
by voice), and each development family (:data:`apprentice.speech.calibration.
DEVELOPMENT_FAMILIES`, espeak-ng and Flite) of every ``speech-bench --save`` file given. Two
sweeps: every setting of :data:`~apprentice.speech.calibration.SWEEP` (strict readings only),
and :func:`~apprentice.speech.calibration.loose_sweep` around the shipped rule (the loose
readings of session 8, second round). Printed are each set's frontier, the setting
:func:`~apprentice.speech.calibration.choose` picks (most intent+slot accuracy minus five times
the confident wrong commands, summed over the sets; for the loose sweep, with no set's confident
wrong commands above the shipped strict rule's), and the figures of the shipped
:data:`~apprentice.speech.pipeline.WHISPER_RULE`.

    apprentice speech-bench --sentences operator --families espeak-ng,flite --seed 2 \\
        --recognisers whisper --save op2.jsonl
    apprentice speech-bench --sentences data/speech/dev_paraphrases.tsv --espeak-voices train \\
        --families espeak-ng,flite --conditions "clean,white 10 dB,babble 10 dB" --seed 9 \\
        --recognisers whisper --save dev9.jsonl
    .venv/bin/python benchmarks/bench_agreement.py op2.jsonl dev9.jsonl    # a few minutes
"""

from __future__ import annotations

import argparse
import dataclasses

from apprentice.dialogue.nlu import NLU  # noqa: F401  (loaded once, before the folds)
from apprentice.speech import calibration
from apprentice.speech.crossbench import family_of
from apprentice.speech.dataset import read_jsonl
from apprentice.speech.domain import DATA_DIR, DomainModels
from apprentice.speech.pipeline import WHISPER_RULE, SpeechPipeline
from apprentice.speech.train import WHISPER_DATA, cross_validated_cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("records", nargs="+", help="speech-bench --save files")
    parser.add_argument("--no-strict", action="store_true", help="skip the sweep of SWEEP")
    args = parser.parse_args()
    models = DomainModels.default()
    pipeline = SpeechPipeline(search="whisper", models=models)
    sets = {"training voices (cross-validated)": cross_validated_cases(
        read_jsonl(DATA_DIR / WHISPER_DATA), models)}  # fmt: skip
    for path in args.records:
        records = read_jsonl(path)
        for family in sorted({family_of(r["speaker"]) for r in records}):
            if family not in calibration.DEVELOPMENT_FAMILIES:
                print(f"{path}: {family} left out (not a development family: it tunes nothing)")
                continue
            chosen = [r for r in records if family_of(r["speaker"]) == family]
            sets[f"{family} ({path})"] = calibration.cases_of(chosen, pipeline)
    strict = dataclasses.replace(WHISPER_RULE, min_content_coverage=None)
    if not args.no_strict:
        _choose(sets, calibration.SWEEP, "strict readings (SWEEP)", strict)
    _choose(sets, calibration.loose_sweep(strict), "loose readings (loose_sweep)", strict,
            ceiling=True)  # fmt: skip


def _choose(sets: dict, rules, title: str, strict, ceiling: bool = False) -> None:
    """Sweep ``rules`` on every set, print the frontiers, the rule chosen among ``rules`` and
    the shipped and strict rules' figures."""
    rules = tuple(rules)
    sweeps = {name: calibration.sweep(cases, rules) for name, cases in sets.items()}
    for name, rows in sweeps.items():
        calibration.print_sweep(rows, f"{title}, {name}")
    shown = {"shipped": WHISPER_RULE, "strict": strict}
    others = {name: dict(zip(shown, calibration.sweep(sets[name], tuple(shown.values())),
                             strict=True)) for name in sets}  # fmt: skip
    top = [others[name]["strict"][3] for name in sets] if ceiling else None
    best = calibration.choose(list(sweeps.values()), ceiling=top)
    print(f"\n{title}: chosen (cost of a wrong command {calibration.WRONG_COMMAND_COST:g}"
          f"{', no set above the strict rule' if ceiling else ''}): {rules[best]}")  # fmt: skip
    for name, rows in sweeps.items():
        line = f"  {name}: chosen {_cell(rows[best])}"
        line += "".join(f"   {k} {_cell(row)}" for k, row in others[name].items())
        print(line + "  (intent+slot / refused / confident wrong %)")


def _cell(row: tuple) -> str:
    return f"{row[1]:.1f} / {row[2]:.1f} / {row[3]:.2f}"


if __name__ == "__main__":
    main()
