"""``apprentice listen FILE.wav``: recognise, correct, and print the n-best and frame as JSON."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice listen``."""
    parser.description = (
        "Recognise operator speech in WAV files with pocketsphinx and print, per file, one JSON "
        "object: the n-best list with scores, the corrected sentence, the sentence after snapping "
        "onto the domain, and the NLU frame. Audio at other rates or with several channels is "
        "converted (--strict refuses it); silence gives 'I did not hear anything'."
    )
    parser.add_argument("files", nargs="+", metavar="FILE.wav", help="recordings to recognise")
    parser.add_argument("--search", choices=("grammar", "lm", "both"), default="grammar",
                        help="grammar, domain n-gram model, or both with their n-best lists "
                             "merged (default grammar: see docs/speech.md)")
    parser.add_argument("--no-correct", action="store_true", help="skip the statistical corrector")
    parser.add_argument("--no-snap", action="store_true", help="skip snapping onto the domain")
    parser.add_argument("--strict", action="store_true",
                        help="refuse audio that is not 16 kHz mono instead of converting it")
    parser.add_argument("--speaker", metavar="FILE.mllr",
                        help="the operator's speaker transform (made by 'apprentice enrol')")


def run(args: argparse.Namespace) -> int:
    """Print one JSON line per file; returns 2 if a file could not be read."""
    from apprentice.speech.pipeline import SpeechPipeline

    pipeline = SpeechPipeline(search=args.search, correct=not args.no_correct,
                              snap=not args.no_snap, strict=args.strict,
                              speaker=args.speaker)  # fmt: skip
    status = 0
    for path in args.files:
        try:
            result = pipeline.understand_file(path).to_dict()
        except (FileNotFoundError, ValueError) as exc:
            print(f"apprentice listen: {path}: {exc}", file=sys.stderr)
            status = 2
            continue
        print(json.dumps({"file": path, **result}, ensure_ascii=False), flush=True)
    return status
