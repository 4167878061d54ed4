"""End-pointing: pocketsphinx's endpointer against Silero VAD, on whole operator sentences.

Each trial is one operator sentence of the dialogue said by one held-apart voice (espeak-ng's
test voices, Flite's and Piper's), or one of the robot's sentences (:data:`ROBOT_LINES`, by the same
voices: the microphone hears the robot too), in a quiet room (0.5 s before, 1.5 s after, pink
noise at 15-30 dB SNR), fed frame by frame to each end-pointer as the microphone thread does.
Printed per set and end-pointer: how many sentences came out as one utterance, how many were
cut into several (a cut sentence reaches the recogniser in pieces, and after the robot's turn
each piece is taken as an operator utterance of its own), how many were not heard, and the
end-point delay (the close of the last piece - the true end of the speech, the last sample
within 40 dB of the peak of the clean synthesised speech) as median and 90th percentile, in
audio time.

    .venv/bin/python benchmarks/bench_endpointing.py [--every N]    # ~3 min with --every 3
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _timing import table
from apprentice.speech.domain import operator_sentences
from apprentice.speech.vad import SileroEndpointer, spans
from bench_stop_latency import Speech, speakers

RATE = 16000
#: Sentences of the robot, from a teaching session's transcript (the microphone hears them).
ROBOT_LINES = (
    "Hello, I am ready to help. Shall we glue the bear or the rabbit today?",
    "Which part shall I glue: the body, the head or the outline?",
    "Okay, points 5 millimetres apart.",
    "How fast shall I glue? You can also ask me for a recommendation.",
    "Teaching mode is on: I am compliant now. Guide my glue head along the path, and say "
    "'stop teaching' when you are done.",
    "I have recorded 751 samples over 15.0 seconds. Do you want me to keep this demonstration?",
)


def endpointers() -> dict:
    """Name -> a factory of a fresh end-pointer (pocketsphinx's ``Endpointer`` interface)."""
    from pocketsphinx import Endpointer

    return {
        "pocketsphinx (0.3 s window)": lambda: Endpointer(window=0.3, sample_rate=RATE),
        "silero, 0.2 s hangover": lambda: SileroEndpointer(hangover_s=0.2),
        "silero, 0.5 s hangover": lambda: SileroEndpointer(hangover_s=0.5),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--every", type=int, default=1, metavar="N",
                        help="every N-th operator sentence only (default 1: all)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    speech, makers = Speech(args.seed), endpointers()
    sets = {"operator": operator_sentences()[:: args.every], "robot": list(ROBOT_LINES)}
    rows = []
    for label, sentences in sets.items():
        counts = {name: [0, 0, 0] for name in makers}  # one piece, several, none
        delays: dict[str, list[float]] = {name: [] for name in makers}
        for sentence in sentences:
            for speaker in speakers("test", args.seed):
                samples, true_end = speech.say(sentence, speaker, 0.5, 1.5)
                for name, make in makers.items():
                    cut = spans(make(), samples)
                    counts[name][0 if len(cut) == 1 else 1 if cut else 2] += 1
                    if cut:
                        delays[name].append(cut[-1][1] - true_end)
                    if len(cut) > 1:
                        print(f"{name}: {speaker.label} {sentence!r} cut into {len(cut)}: "
                              + ", ".join(f"{a:.2f}-{b:.2f}" for a, b in cut),
                              flush=True)  # fmt: skip
        for name, (one, several, none) in counts.items():
            d = np.array(delays[name] or [np.nan])
            rows.append((label, name, one, several, none, f"{1000 * np.median(d):.0f}",
                         f"{1000 * np.percentile(d, 90):.0f}"))  # fmt: skip
    print()
    print(table(rows, ("sentences", "end-pointer", "one utterance", "cut", "not heard",
                       "delay median ms", "delay p90 ms")))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
