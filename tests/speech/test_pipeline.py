import pytest

from apprentice.speech.pipeline import SpeechPipeline


@pytest.fixture(scope="module")
def pipeline():
    return SpeechPipeline(search="grammar")


def test_a_bare_stop_among_the_best_hypotheses_wins(pipeline):
    lists = (["slower", "go", "stop"], ["faster", "stop the robot"], ["glue the head", "stop"])
    for nbest in lists:
        _, final, _ = pipeline.post_process(nbest)
        assert pipeline._part("nlu").parse(final).intent == "stop", nbest


def test_a_path_that_stops_inside_the_grammar_is_not_a_stop_order(pipeline):
    # "stop the" is where the grammar search's lattice left "stop the learning" unfinished
    _, final, _ = pipeline.post_process(["start gluing", "stop the learning", "stop the"])
    assert pipeline._part("nlu").parse(final).intent != "stop"
    lm = SpeechPipeline(search="lm")
    _, final, _ = lm.post_process(["start gluing", "stop the learning", "stop the"])
    assert lm._part("nlu").parse(final).intent == "stop"  # a complete hypothesis there


def test_stop_inside_another_order_is_not_a_stop(pipeline):
    _, final, _ = pipeline.post_process(["start teaching", "stop teaching mode", "stop the glue"])
    assert pipeline._part("nlu").parse(final).intent != "stop"


def test_the_safety_rule_can_be_switched_off():
    plain = SpeechPipeline(search="grammar", safe_stop=False)
    _, final, _ = plain.post_process(["faster", "stop the robot"])
    assert plain._part("nlu").parse(final).intent != "stop"  # the corrector alone says "faster"


def test_an_enrolled_operator_gets_the_corrector_trained_on_enrolled_voices(tmp_path):
    speaker = tmp_path / "anna.mllr"
    assert SpeechPipeline()._corrector_name() == "grammar"
    assert SpeechPipeline(speaker=speaker)._corrector_name() == "grammar+mllr"
    assert SpeechPipeline(search="lm", speaker=speaker)._corrector_name() == "lm"
    assert SpeechPipeline(corrector="both")._corrector_name() == "both"
    assert SpeechPipeline(corrector="grammar+mllr")._part("corrector").table_
