"""Where the recogniser's pipeline loses utterances: each miss put in one box.

``apprentice speech-bench --records FILE --misses`` prints, for Whisper, how many utterances
the pipeline got right and, for the others, why not:

* *nothing heard*; *the NLU misreads the sentence itself* (typed, the reference gives another
  frame than its label: no recogniser can help);
* *refused* or *acted wrong*, each split by what the n-best list held: the 1-best as Whisper
  wrote it already gave the right frame, a lower hypothesis did, or none did (then also: the
  1-best has a word the domain does not know, or digits).

The boxes do not overlap, so they add up to the whole; the two tags of "none did" are counted
apart (a record may have both or neither).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence

#: The boxes, in the order they are printed.
BOXES = (
    "right",
    "nothing heard",
    "the NLU misreads the sentence itself",
    "refused, the 1-best as heard was right",
    "refused, a lower hypothesis as heard was right",
    "refused, no hypothesis right",
    "acted wrong, the 1-best as heard was right",
    "acted wrong, a lower hypothesis as heard was right",
    "acted wrong, no hypothesis right",
)
#: Tags of the "no hypothesis right" boxes.
TAGS = ("  of which the 1-best has a word the domain does not know",
        "  of which the 1-best has digits")  # fmt: skip


def box_of(record: dict, pipeline, nlu, search: str = "whisper") -> tuple[str, list[str]]:
    """The box of one record and its tags (see the module docstring). *Right* is the
    benchmark's judgement (:func:`apprentice.speech.crossbench.judge`): a refused sentence
    that is no command (its label ``"unknown"``) is right."""
    from apprentice.speech.agreement import frame_key
    from apprentice.speech.crossbench import judge, said_frame
    from apprentice.speech.pipeline import _frame_key

    texts = [t for t, _ in record["searches"][search]["nbest"]]
    scores = [s for _, s in record["searches"][search]["nbest"]]
    said = said_frame(record, nlu)
    gold = frame_key(said["intent"], said["slots"])  # calibration.gold_key, parsed once

    def key(text: str) -> tuple:
        frame = nlu.parse(text)
        return _frame_key(frame) if frame.source == "rules" else ("unknown", ())

    if not texts:
        return "nothing heard", []
    judgement = judge(texts, scores, said, pipeline, nlu)
    if judgement.frame_ok:
        return "right", []
    if key(record["reference"]) != gold:
        return "the NLU misreads the sentence itself", []
    acted = not judgement.refused and judgement.frame["intent"] != "unknown"
    how = "acted wrong" if acted else "refused"
    heard = [key(t) for t in texts]
    if heard[0] == gold:
        return f"{how}, the 1-best as heard was right", []
    if gold in heard:
        return f"{how}, a lower hypothesis as heard was right", []
    tags = [TAGS[0]] if pipeline.unknown_words(texts[0]) else []
    tags += [TAGS[1]] if re.search(r"\d", texts[0]) else []
    return f"{how}, no hypothesis right", tags


def breakdown(records: Sequence[dict], pipeline, nlu, search: str = "whisper") -> Counter:
    """How many records fall in each box, and in each ``(box, tag)``."""
    counts: Counter = Counter()
    for rec in records:
        box, tags = box_of(rec, pipeline, nlu, search)
        counts[box] += 1
        counts.update((box, tag) for tag in tags)
    return counts


def print_breakdown(counts: Counter, n: int, title: str, file=None) -> None:
    """The boxes with their counts and shares of ``n`` records."""
    print(f"\n{title} ({n} utterances)", file=file)
    for box in BOXES:
        print(f"{counts[box]:5d} {100 * counts[box] / max(n, 1):5.1f} %  {box}", file=file)
        if box.endswith("no hypothesis right"):
            for tag in TAGS:
                k = counts[box, tag]
                print(f"{k:5d} {100 * k / max(n, 1):5.1f} %  {tag}", file=file)
