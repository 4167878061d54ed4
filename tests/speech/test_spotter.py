"""The stop-order spotter: its coverage rule, and the real keyphrase search on spoken orders."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.speech.audio import to_mono_16k
from apprentice.speech.spotter import STOP_PHRASES, STOP_WORDS, StopSpotter, _outermost, covered

RATE = 16000


def test_a_stretch_is_covered_only_when_no_speech_lies_outside_the_keyphrases():
    assert covered([(0.5, 0.8)], 0.45, 0.85, 0.1)  # "stop" alone
    assert covered([(0.5, 0.8), (0.85, 1.2)], 0.5, 1.2, 0.1)  # "emergency" + "stop"
    assert not covered([(0.5, 0.8)], 0.5, 1.4, 0.25)  # "stop" + "teaching"
    assert not covered([(1.0, 1.3)], 0.5, 1.3, 0.25)  # "start teaching" before a "stop"
    assert not covered([(0.5, 0.8), (1.5, 1.8)], 0.5, 1.8, 0.25)  # speech between the two
    assert not covered([], 0.5, 0.8, 0.25)


def test_no_speech_may_come_before_the_first_keyphrase():
    """The VAD starts a stretch late: a stop order's keyphrase begins before it; a word before
    the keyphrase ("that is" before a "halt" found in "all") leaves speech uncovered."""
    assert covered([(0.4, 0.7)], 0.45, 0.72, 0.25, lead=0.0)  # "halt"
    assert not covered([(0.59, 1.0)], 0.38, 1.02, 0.25, lead=0.0)  # "that is all"
    assert covered([(0.59, 1.0)], 0.38, 1.02, 0.25)  # as before: the lead is the tolerance
    assert not covered([(0.55, 0.8), (1.0, 1.5)], 0.35, 1.37, 0.25, lead=0.0)  # "yes please.."
    # a keyphrase that ended before the stretch began covers none of it ("freeze" in the
    # room's noise before a short "no", which lay within the tolerance of the end)
    assert not covered([(-0.04, 0.6)], 0.61, 0.86, 0.25)


@given(st.lists(st.tuples(st.floats(0, 10), st.floats(0.05, 2)), min_size=1, max_size=6),
       st.floats(0, 0.3))  # fmt: skip
def test_coverage_is_the_union_of_the_intervals(pieces, tolerance):
    """Independent computation: covered iff sampling [start, end] finds no point further than
    the tolerance from every interval, up to the sampling step."""
    intervals = [(a, a + d) for a, d in pieces]
    start, end = min(a for a, _ in intervals), max(b for _, b in intervals)
    grid = np.linspace(start, end, 2001)
    distance = np.min([np.maximum(np.maximum(a - grid, grid - b), 0) for a, b in intervals], 0)
    step = (end - start) / 2000
    if distance.max() > 2 * tolerance + step:
        assert not covered(intervals, start, end, tolerance)
    if distance.max() == 0:
        assert covered(intervals, start, end, tolerance)


def test_the_keyphrases_inside_a_longer_one_are_dropped():
    found = [("stop", 0.5, 0.7), ("stop the robot", 0.5, 1.3), ("halt", 1.0, 1.3)]
    assert _outermost(found) == ("stop the robot",)
    assert _outermost([("emergency", 0.4, 0.9), ("stop", 0.9, 1.2)]) == ("emergency", "stop")
    # "stop" found again at the end of "stop the robot", running on a little past it
    assert _outermost([*found, ("stop", 1.2, 1.36)]) == ("stop the robot",)
    assert _outermost([("stop", 0.5, 0.8), ("stop", 0.9, 1.2)]) == ("stop", "stop")


def test_every_keyphrase_is_a_stop_order_of_the_nlu():
    from apprentice.dialogue.nlu import NLU

    nlu = NLU()
    assert all(nlu.parse(p).intent == "stop" for p in (*STOP_WORDS, *STOP_PHRASES))


def _spotted(spotter: StopSpotter, synth, text: str) -> list[tuple[str, float]]:
    """(order, seconds after the end of the speech) for each stop the spotter heard in ``text``
    said in a quiet room."""
    x, rate = synth.synthesise(text)
    x = to_mono_16k(x, rate)
    rng = np.random.default_rng(0)
    room = (rng.standard_normal(RATE + x.size + RATE) * 1e-3).astype(np.float32)
    room[RATE : RATE + x.size] += x
    end = spotter.now + (RATE + np.nonzero(np.abs(x) > 0.01 * np.abs(x).max())[0][-1]) / RATE
    out = []
    for k in range(0, room.size - StopSpotter.frame + 1, StopSpotter.frame):
        found = spotter.process(room[k : k + StopSpotter.frame])
        if found is not None:
            out.append((found.text, spotter.now - end))
    return out


def test_a_spoken_stop_is_spotted_within_a_third_of_a_second(synth):
    spotter = StopSpotter()
    for order in ("stop the robot", "halt"):
        ((text, after),) = _spotted(spotter, synth, order)
        assert text == order
        assert 0.0 < after < 0.4  # the hangover (0.2 s) and pocketsphinx's late report


def test_commands_that_hold_a_stop_word_are_not_stop_orders(synth):
    spotter = StopSpotter()  # one spotter: it runs all the time
    for sentence in ("stop teaching", "start teaching mode", "glue the head", "yes"):
        assert _spotted(spotter, synth, sentence) == [], sentence


def test_a_spotter_frame_has_the_vad_s_size():
    with pytest.raises(ValueError, match=r"shape \(512,\)"):
        StopSpotter().process(np.zeros(480, np.int16))
    with pytest.raises(ValueError, match="no value for"):
        StopSpotter(thresholds={"stop": 1e-20})
