"""Why the recogniser's decoder settings are what they are, measured on *training* voices only.

Run: ``.venv/bin/python benchmarks/bench_decoder.py`` (about 5 minutes; ``--every 4`` halves it).

A development set: the operator sentences spoken by the training voices
(:data:`apprentice.speech.voices.TRAIN_VOICES`) with speeds, pitches and noise drawn anew
(``--seed``, not the training data's draw), every ``--every``-th utterance. The test voices are
never used, so the settings can be chosen here without looking at the benchmark's test set.
Each configuration decodes the same audio; printed per configuration:

* grammar search: 1-best sentence accuracy, n-best oracle (the sentence anywhere in the 10-best
  list) and decoding CPU time;
* n-gram search (every third utterance): 1-best WER and CPU time.

Configurations: pocketsphinx's defaults as pocketsphinx orders the n-best list; the defaults
with the grammar's sentences first; and :data:`apprentice.speech.asr.DECODER_SETTINGS` with the
grammar's sentences first (what the recogniser uses).
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from apprentice.speech.align import word_error_rate
from apprentice.speech.asr import DECODER_SETTINGS, Recogniser
from apprentice.speech.domain import DomainModels, operator_sentences
from apprentice.speech.tts import Synthesiser
from apprentice.speech.voices import TRAIN_VOICES, draw_speakers, render

CONFIGS = {
    "pocketsphinx defaults": ({}, False),
    "defaults, grammar sentences first": ({}, True),
    "DECODER_SETTINGS, grammar first": (DECODER_SETTINGS, True),
}


def development_set(every: int, seed: int) -> list[tuple[str, np.ndarray]]:
    """(reference, 16 kHz audio) of every ``every``-th operator sentence by each training voice."""
    synth = Synthesiser()
    rng = np.random.default_rng(seed)
    pairs = [(s, sp) for sp in draw_speakers(TRAIN_VOICES, 1, seed) for s in operator_sentences()]
    return [
        (s, render(s, sp, synth, rng)) for s, sp in tqdm(pairs[::every], desc="speak", unit="utt")
    ]


def measure(recogniser: Recogniser, clips: list[tuple[str, np.ndarray]]) -> dict[str, float]:
    """Grammar 1-best accuracy, oracle and CPU time; n-gram WER and CPU time (every third clip)."""
    first = oracle = 0
    cpu = {"grammar": 0.0, "lm": 0.0}
    lm_pairs = []
    for k, (ref, x) in enumerate(tqdm(clips, desc="decode", unit="utt", leave=False)):
        result = recogniser.recognise(x, 16000, "grammar")
        texts = [h.text for h in result.nbest]
        first += bool(texts) and texts[0] == ref
        oracle += ref in texts
        cpu["grammar"] += result.decode_cpu_s
        if k % 3 == 0:
            result = recogniser.recognise(x, 16000, "lm")
            lm_pairs.append((result.text.split(), ref.split()))
            cpu["lm"] += result.decode_cpu_s
    n = len(clips)
    return {
        "first": first / n,
        "oracle": oracle / n,
        "grammar_cpu_s": cpu["grammar"],
        "lm_wer": word_error_rate(lm_pairs),
        "lm_cpu_s": cpu["lm"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--every", type=int, default=2, help="use every N-th utterance")
    parser.add_argument("--seed", type=int, default=5, help="draw of speeds, pitches and noise")
    args = parser.parse_args()
    models = DomainModels.default()
    clips = development_set(args.every, args.seed)
    print(f"\n{len(clips)} utterances by {len(TRAIN_VOICES)} training voices (seed {args.seed})")
    print(
        f"{'configuration':36s} {'1-best %':>8s} {'oracle %':>8s} {'CPU s':>7s}"
        f"   {'lm WER %':>8s} {'CPU s':>6s}"
    )
    for name, (settings, grammar_first) in CONFIGS.items():
        recogniser = Recogniser(
            models, decoder_settings=dict(settings), grammar_first=grammar_first
        )
        m = measure(recogniser, clips)
        print(
            f"{name:36s} {100 * m['first']:8.1f} {100 * m['oracle']:8.1f} "
            f"{m['grammar_cpu_s']:7.1f}   {100 * m['lm_wer']:8.2f} {m['lm_cpu_s']:6.1f}"
        )


if __name__ == "__main__":
    main()
