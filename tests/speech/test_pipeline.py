import pytest

from apprentice.speech.pipeline import SpeechPipeline


@pytest.fixture(scope="module")
def pipeline():
    return SpeechPipeline(search="grammar")


def test_a_bare_stop_among_the_best_hypotheses_wins(pipeline):
    for nbest in (["slower", "go", "stop"], ["faster", "stop now"], ["glue the head", "stop"]):
        _, final, _ = pipeline.post_process(nbest)
        assert pipeline._part("nlu").parse(final).intent == "stop", nbest


def test_stop_inside_another_order_is_not_a_stop(pipeline):
    _, final, _ = pipeline.post_process(["start teaching", "stop teaching mode", "stop the glue"])
    assert pipeline._part("nlu").parse(final).intent != "stop"


def test_the_safety_rule_can_be_switched_off():
    plain = SpeechPipeline(search="grammar", safe_stop=False)
    _, final, _ = plain.post_process(["faster", "stop now"])
    assert plain._part("nlu").parse(final).intent != "stop"  # the corrector alone says "faster"
