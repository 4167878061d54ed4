"""Choosing Whisper's agreement rule on the development data, and what it gives there.

Three development sets, none of them held apart: the espeak-ng *training* voices
(``data/speech/whisper_nbest.jsonl``, read by a corrector trained on the other voices, 4 folds
by voice), and the espeak-ng test voices and Flite voices of a ``speech-bench --save`` file
(Flite is the development family since Piper is held apart; docs/speech.md, "session 8").
Every setting of :data:`apprentice.speech.calibration.SWEEP` is scored on each; printed are each
set's frontier, the setting :func:`~apprentice.speech.calibration.choose` picks (most intent+slot
accuracy minus five times the confident wrong commands, summed over the sets) and the figures
of the shipped :data:`~apprentice.speech.pipeline.WHISPER_RULE`.

    .venv/bin/apprentice speech-bench --every 1 --seed 2 --recognisers whisper --save s2.jsonl
    .venv/bin/python benchmarks/bench_agreement.py s2.jsonl      # about a minute
"""

from __future__ import annotations

import argparse

from apprentice.dialogue.nlu import NLU  # noqa: F401  (loaded once, before the folds)
from apprentice.speech import calibration
from apprentice.speech.crossbench import family_of
from apprentice.speech.dataset import read_jsonl
from apprentice.speech.domain import DATA_DIR, DomainModels
from apprentice.speech.pipeline import WHISPER_RULE, SpeechPipeline
from apprentice.speech.train import WHISPER_DATA, cross_validated_cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("records", help="a speech-bench --save file of development families")
    args = parser.parse_args()
    models = DomainModels.default()
    records = read_jsonl(args.records)
    pipeline = SpeechPipeline(search="whisper", models=models)
    sets = {"training voices (cross-validated)": cross_validated_cases(
        read_jsonl(DATA_DIR / WHISPER_DATA), models)}  # fmt: skip
    for family in sorted({family_of(r["speaker"]) for r in records}):
        if family not in calibration.DEVELOPMENT_FAMILIES:
            print(f"{family}: left out (not a development family: it tunes nothing)")
            continue
        chosen = [r for r in records if family_of(r["speaker"]) == family]
        sets[f"{family} ({args.records})"] = calibration.cases_of(chosen, pipeline)
    sweeps = {name: calibration.sweep(cases) for name, cases in sets.items()}
    for name, rows in sweeps.items():
        calibration.print_sweep(rows, name)
    best = calibration.choose(list(sweeps.values()))
    rule = calibration.SWEEP[best]
    print(f"\nchosen (cost of a wrong command {calibration.WRONG_COMMAND_COST:g}): {rule}")
    shipped = calibration.SWEEP.index(WHISPER_RULE) if WHISPER_RULE in calibration.SWEEP else None
    for name, rows in sweeps.items():
        line = f"  {name}: chosen {rows[best][1]:.1f} / {rows[best][2]:.1f} / {rows[best][3]:.2f}"
        if shipped is not None:
            r = rows[shipped]
            line += f"   shipped {r[1]:.1f} / {r[2]:.1f} / {r[3]:.2f}"
        print(line + "  (intent+slot / refused / confident wrong %)")


if __name__ == "__main__":
    main()
