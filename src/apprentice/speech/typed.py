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

from apprentice.speech.crossbench import judge, read_paraphrases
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

    if str(path).endswith(".jsonl"):
        return [(r["text"], {"intent": r["intent"], "slots": r["slots"]})
                for r in load_labelled(path)]  # fmt: skip
    return read_paraphrases(path)


def typed_outcomes(pairs: Iterable[tuple[str, dict]], pipeline, nlu) -> list[TypedOutcome]:
    """Each ``(sentence, gold frame)`` of ``pairs`` through ``pipeline.decide`` as a
    one-hypothesis Whisper list, judged as the speech benchmark judges a decoding
    (:func:`apprentice.speech.crossbench.judge`)."""
    out = []
    for sentence, gold in pairs:
        hypotheses = merged_hypotheses([(sentence.lower().strip(" .?!"), 0.0)])
        j = judge([h.text for h in hypotheses], [h.score for h in hypotheses], gold, pipeline,
                  nlu)  # fmt: skip
        out.append(TypedOutcome(sentence, gold, j.frame, j.frame_ok, j.refused,
                                j.confident_wrong))  # fmt: skip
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
