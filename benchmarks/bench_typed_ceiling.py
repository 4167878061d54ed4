"""The typed ceiling of Whisper's decision on labelled sentence files (``apprentice.speech.typed``).

Each sentence as a one-hypothesis Whisper n-best list through the pipeline's decision: right
(intent and slots) / refused / confident wrong, %, per file. Seconds, no audio.

    .venv/bin/python benchmarks/bench_typed_ceiling.py data/speech/dev3_paraphrases.tsv \\
        data/speech/dev_paraphrases.tsv tests/dialogue/heldout.jsonl

``--misses`` also prints every sentence not read right: use it on development sets only. A
validation set (``data/speech/dev2_paraphrases.tsv``) is scored by its totals, and the blind
set (``data/speech/paraphrases.tsv``) not at all outside the speech benchmark.
"""

from __future__ import annotations

import argparse
import sys

from apprentice.dialogue.nlu.parser import default_nlu
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.typed import read_labelled, summary, typed_outcomes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", metavar="FILE", help=".tsv paraphrase or .jsonl files")
    parser.add_argument(
        "--misses",
        action="store_true",
        help="print each sentence not read right (development sets only)",
    )
    args = parser.parse_args()
    pipeline, nlu = SpeechPipeline(search="whisper"), default_nlu()
    print(f"{'file':48s} {'n':>4s} {'right':>6s} {'refus':>6s} {'cwrong':>6s}")
    for path in args.files:
        try:
            outcomes = typed_outcomes(read_labelled(path), pipeline, nlu)
        except OSError as exc:
            print(f"bench_typed_ceiling: {path}: {exc.strerror}", file=sys.stderr)
            return 2
        except ValueError as exc:  # names the file and line
            print(f"bench_typed_ceiling: {exc}", file=sys.stderr)
            return 2
        s = summary(outcomes)
        print(
            f"{path:48s} {s['n']:4d} {100 * s.get('right', 0):6.1f} "
            f"{100 * s.get('refused', 0):6.1f} {100 * s.get('confident_wrong', 0):6.1f}"
        )
        for o in outcomes if args.misses else ():
            if not o.right:
                tag = "WRONG" if o.confident_wrong else "refused" if o.refused else "missed"
                print(f"  {tag:8s} {o.sentence!r}: gold {o.gold}, read {o.frame}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
