"""Accuracy of the NLU on a labelled set: intent accuracy and slot precision, recall and F1."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from apprentice.dialogue.nlu.parser import NLU

__all__ = ["Score", "evaluate", "load_labelled", "novel"]


@dataclass
class Score:
    """Evaluation figures.

    Attributes
    ----------
    n : int
        Number of utterances.
    intent_accuracy : float
        Fraction with the gold intent.
    slot_precision, slot_recall, slot_f1 : float
        Over (slot, value) pairs, micro-averaged; numbers compare to 0.01.
    errors : list of dict
        The utterances with a wrong intent or slots (text, gold, predicted).
    """

    n: int
    intent_accuracy: float
    slot_precision: float
    slot_recall: float
    slot_f1: float
    errors: list[dict] = field(default_factory=list)


def load_labelled(path: str | Path) -> list[dict]:
    """Read a JSON-lines file of ``{"text", "intent", "slots"}`` objects.

    Raises
    ------
    ValueError
        Naming the line of a malformed record.
    """
    rows = []
    for k, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}:{k}: not JSON ({exc.msg})") from exc
        if not (
            isinstance(row, dict)
            and isinstance(row.get("text"), str)
            and isinstance(row.get("intent"), str)
            and isinstance(row.get("slots"), dict)
        ):
            raise ValueError(f"{path}:{k}: need text (str), intent (str) and slots (object)")
        rows.append(row)
    return rows


def _pairs(slots: dict) -> set[tuple[str, object]]:
    return {(k, round(v, 2) if isinstance(v, float | int) else v) for k, v in slots.items()}


def evaluate(nlu: NLU, rows: Iterable[dict]) -> Score:
    """Score ``nlu`` on labelled rows (see :func:`load_labelled`)."""
    rows = list(rows)
    correct = tp = n_pred = n_gold = 0
    errors = []
    for row in rows:
        frame = nlu.parse(row["text"])
        gold, pred = _pairs(row["slots"]), _pairs(frame.slots)
        correct += frame.intent == row["intent"]
        tp += len(gold & pred)
        n_pred += len(pred)
        n_gold += len(gold)
        if frame.intent != row["intent"] or gold != pred:
            errors.append(
                {
                    "text": row["text"],
                    "gold": [row["intent"], row["slots"]],
                    "predicted": [frame.intent, frame.slots],
                }
            )
    precision = tp / n_pred if n_pred else 1.0
    recall = tp / n_gold if n_gold else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    accuracy = correct / len(rows) if rows else math.nan
    return Score(len(rows), accuracy, precision, recall, f1, errors)


def _key(text: str) -> str:
    return " ".join(re.sub(r"[^a-z0-9/. ]", " ", text.lower()).split())


def novel(rows: Iterable[dict], n_generated: int = 20000) -> list[dict]:
    """The rows whose text the grammar does not generate verbatim (case and punctuation aside)
    among ``n_generated`` random expansions: the part of a test set that measures
    generalisation rather than coverage of the grammar's own sentences."""
    from apprentice.dialogue.nlu.corpus import generate_utterances

    generated = {_key(t) for t, _ in generate_utterances(n_generated, seed=0)}
    return [r for r in rows if _key(r["text"]) not in generated]
