"""The boxes of ``speech-bench --misses`` (speech/misses.py), on Flite decodings of the
development draws (seeds 1 and 2; Whisper's n-best lists and scores as recorded)."""

import pytest

from apprentice.dialogue.nlu import NLU
from apprentice.speech.crossbench import recognisers_of
from apprentice.speech.misses import BOXES, TAGS, box_of, breakdown
from apprentice.speech.pipeline import SpeechPipeline


def record(reference, nbest, frame=None):
    rec = {"reference": reference, "speaker": "flite:slt/x0.91/clean", "kind": "operator",
           "duration_s": 1.5, "searches": {"whisper": {"nbest": nbest, "decode_s": 0.5,
                                                       "cpu_s": 0.2}}}  # fmt: skip
    if frame is not None:
        rec["frame"] = frame
    return rec


RECORDS = {
    "right": record(
        "teach the outline again",
        [
            ["teach the outline again", -0.677],
            ["reach the outline again", -3.545],
            ["touch the outline again", -3.767],
        ],
    ),
    "refused, the 1-best as heard was right": record(  # the rule spans 3 of its 10 words
        "okay so what i want you to do is glue the head",
        [["okay so what i want you to do is glue the head", -0.468]],
    ),
    "refused, a lower hypothesis as heard was right": record(
        "yes", [["us", -1.963], ["uos", -5.335], ["u s", -5.726], ["yes", -5.39]]
    ),
    "the NLU misreads the sentence itself": record(
        "carry on", [["carry on", -0.69]], {"intent": "restart", "slots": {}}
    ),
    "acted wrong, no hypothesis right": record(
        "slower",
        [
            ["thank you so much", -3.134],
            ["thank you very much", -7.397],
            ["thank you", -6.564],
            ["so", -7.579],
        ],
    ),
    "nothing heard": record("hello", []),
}
#: A sentence that is no command, refused: right, as the benchmark scores it.
OUT_OF_DOMAIN = record("my back hurts a bit", [["my back hurts a bit", -0.4]],
                       {"intent": "unknown", "slots": {}})  # fmt: skip


@pytest.fixture(scope="module")
def whisper():
    return SpeechPipeline(search="whisper")


@pytest.mark.parametrize("box", list(RECORDS))
def test_each_miss_lands_in_its_box(whisper, box):
    assert box_of(RECORDS[box], whisper, whisper._part("nlu"))[0] == box


def test_a_refused_sentence_that_is_no_command_is_right(whisper):
    assert box_of(OUT_OF_DOMAIN, whisper, whisper._part("nlu"))[0] == "right"


def test_the_boxes_add_up_to_every_record(whisper):
    counts = breakdown(list(RECORDS.values()), whisper, NLU())
    assert sum(counts[b] for b in BOXES) == len(RECORDS)
    assert all(counts[b] == 1 for b in RECORDS)
    assert sum(counts[b, t] for b in BOXES for t in TAGS) == 0  # known words, no digits


def test_a_benchmark_scores_the_recognisers_its_records_hold():
    both = record("hello", [["hello", -0.3]])
    both["searches"]["grammar"] = {"nbest": [["hello", -0.3]], "decode_s": 0.1, "cpu_s": 0.1}
    assert recognisers_of([both]) == ("grammar", "whisper")
    assert recognisers_of([both, record("yes", [["yes", -0.2]])]) == ("whisper",)
    assert recognisers_of([]) == ()
