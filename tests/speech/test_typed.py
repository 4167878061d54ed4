"""The typed ceiling (``apprentice.speech.typed``): sentences heard word for word, decided."""

from __future__ import annotations

import json

import pytest

from apprentice.dialogue.nlu.parser import default_nlu
from apprentice.speech.pipeline import SpeechPipeline
from apprentice.speech.typed import read_labelled, summary, typed_outcomes


@pytest.fixture(scope="module")
def decided():
    pairs = [
        ("Glue the head.", {"intent": "execute", "slots": {"part": "head"}}),
        ("what a lovely day it is outside", {"intent": "unknown", "slots": {}}),
        ("stop the robot", {"intent": "greet", "slots": {}}),  # labelled wrong on purpose
    ]
    return typed_outcomes(pairs, SpeechPipeline(search="whisper"), default_nlu())


def test_a_command_heard_word_for_word_is_acted_on(decided):
    head = decided[0]
    assert head.right and not head.refused and not head.confident_wrong, head
    assert head.frame["slots"]["part"] == "head"


def test_a_line_that_is_no_command_is_not_acted_on(decided):
    assert not decided[1].confident_wrong, decided[1]


def test_acting_on_another_frame_than_the_label_is_a_confident_wrong_command(decided):
    assert decided[2].frame["intent"] == "stop"
    assert decided[2].confident_wrong and not decided[2].right


def test_the_summary_counts_each_outcome_once(decided):
    s = summary(decided)
    assert s["n"] == 3
    assert s["confident_wrong"] == pytest.approx(1 / 3)
    assert s["right"] == pytest.approx(sum(o.right for o in decided) / 3)
    assert summary([]) == {"n": 0}


def test_both_file_formats_are_read_and_a_bad_line_is_named(tmp_path):
    tsv = tmp_path / "set.tsv"
    tsv.write_text('# a comment\nglue the head\texecute\t{"part": "head"}\n')
    jsonl = tmp_path / "set.jsonl"
    jsonl.write_text(json.dumps({"text": "glue the head", "intent": "execute",
                                 "slots": {"part": "head"}}) + "\n")  # fmt: skip
    assert read_labelled(tsv) == read_labelled(jsonl)
    tsv.write_text("glue the head\texecute\n")
    with pytest.raises(ValueError, match=r"set.tsv:1: expected 3 tab-separated columns"):
        read_labelled(tsv)
