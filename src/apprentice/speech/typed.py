"""The typed ceiling: what Whisper's decision makes of sentences heard word for word.

Each labelled sentence goes through :meth:`~apprentice.speech.pipeline.SpeechPipeline.decide`
as a one-hypothesis n-best list in Whisper's spoken form
(:func:`~apprentice.speech.whisper.merged_hypotheses`): no recogniser, no noise. What the
pipeline then acts on, refuses or misreads is the NLU's and the decision's part of the speech
benchmark's figures (:mod:`apprentice.speech.crossbench`), and so a ceiling on them for any
voice: a sentence read wrong or refused typed is lost however well it is heard. Scored per
file by ``benchmarks/bench_typed_ceiling.py``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apprentice.speech.agreement import frame_key
from apprentice.speech.whisper import merged_hypotheses

__all__ = ["TypedOutcome", "read_labelled", "summary", "typed_outcomes"]


@dataclass(frozen=True)
class TypedOutcome:
    """What the decision did with one sentence heard word for word."""

    sentence: str
    gold: dict
    frame: dict
    right: bool
    refused: bool
    confident_wrong: bool


def read_labelled(path: str | Path) -> list[tuple[str, dict]]:
    """``(sentence, frame)`` pairs of a paraphrase file (``.tsv``: sentence, intent, slots as
    JSON) or of a labelled JSON-lines file (``.jsonl``: ``{"text", "intent", "slots"}``).

    Raises
    ------
    ValueError
        Naming the file and line of a malformed record.
    """
    from apprentice.dialogue.nlu.evaluation import load_labelled
    from apprentice.speech.crossbench import read_paraphrases

    if str(path).endswith(".jsonl"):
        return [(r["text"], {"intent": r["intent"], "slots": r["slots"]})
                for r in load_labelled(path)]  # fmt: skip
    return read_paraphrases(path)


def typed_outcomes(pairs: Iterable[tuple[str, dict]], pipeline, nlu) -> list[TypedOutcome]:
    """Each ``(sentence, gold frame)`` of ``pairs`` through ``pipeline.decide`` as a
    one-hypothesis Whisper list; the frame acted on is ``nlu``'s reading of the decision's text
    (``{"intent": "unknown", "slots": {}}`` when refused or empty)."""
    out = []
    for sentence, gold in pairs:
        hypotheses = merged_hypotheses([(sentence.lower().strip(" .?!"), 0.0)])
        _, final, _, _, refused = pipeline.decide([h.text for h in hypotheses],
                                                  [h.score for h in hypotheses])  # fmt: skip
        frame: dict[str, Any] = (
            nlu.parse(final).to_dict() if final else {"intent": "unknown", "slots": {}}
        )
        right = frame_key(frame["intent"], frame["slots"]) == frame_key(
            gold["intent"], gold["slots"]
        )
        acted = bool(final) and frame["intent"] != "unknown"
        out.append(TypedOutcome(sentence, gold, frame, right, refused, acted and not right))
    return out


def summary(outcomes: Sequence[TypedOutcome]) -> dict[str, float]:
    """Fractions right (intent and slots), refused and confident wrong, and ``n``."""
    n = len(outcomes)
    if not n:
        return {"n": 0}
    return {
        "n": n,
        "right": sum(o.right for o in outcomes) / n,
        "refused": sum(o.refused for o in outcomes) / n,
        "confident_wrong": sum(o.confident_wrong for o in outcomes) / n,
    }
