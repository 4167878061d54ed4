"""``apprentice nlu "TEXT"``: print the NLU frame of an utterance as JSON."""

from __future__ import annotations

import argparse
import json
import sys

from apprentice.app.languages import add_language_arguments, operator_nlu

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice nlu``."""
    parser.description = (
        "Understand one operator utterance and print its frame as JSON: "
        '{"intent": ..., "slots": {...}}. With no TEXT, read one utterance per line from stdin.'
    )
    parser.add_argument("text", nargs="*", help="the utterance (quote it, or give several words)")
    parser.add_argument(
        "--explain",
        action="store_true",
        help="also print the normalised tokens, the delexicalised text, the rule "
        "or classifier that decided, and the confidence",
    )
    add_language_arguments(parser)
    parser.add_argument(
        "--rules-only", action="store_true", help="do not fall back on the statistical classifier"
    )


def _frame_json(nlu, text: str, explain: bool) -> str:
    if not explain:
        return json.dumps(nlu.parse(text).to_dict(), ensure_ascii=False, allow_nan=False)
    a = nlu.analyse(text)
    out = a.frame.to_dict() | {
        "source": a.frame.source,
        "rule": a.frame.rule,
        "confidence": round(a.frame.confidence, 3),
        "tokens": a.tokens,
        "delexicalised": " ".join(a.delexicalised),
        "candidates": [[m.rule.name, m.covered] for m in a.matches[:5]],
    }
    if a.translation is not None:
        out["translation"] = a.translation
    return json.dumps(out, ensure_ascii=False, allow_nan=False)


def run(args: argparse.Namespace) -> int:
    """Parse the utterance(s) and print one JSON object per line."""
    from apprentice.translation import TranslationError

    try:
        nlu = operator_nlu(args, use_classifier=not args.rules_only)
    except (ValueError, TranslationError) as exc:
        print(f"apprentice nlu: {exc}", file=sys.stderr)
        return 2
    if args.text:
        print(_frame_json(nlu, " ".join(args.text), args.explain))
        return 0
    for line in sys.stdin:
        if line.strip():
            print(_frame_json(nlu, line.strip(), args.explain), flush=True)
    return 0
