"""The arithmetic of Whisper's agreement rule (speech/agreement.py) and its calibration."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.speech.agreement import (
    AgreementRule,
    Case,
    Parse,
    Reading,
    agree,
    confirms,
    figures,
)
from apprentice.speech.calibration import choose, frontier

HEAD = ("execute", (("part", "head"),))
BODY = ("execute", (("part", "body"),))
ANY = AgreementRule(min_agreement=0.0, min_word_logprob=-99.0, min_coverage=0.0)


def parse(key, coverage=1.0, rules=True, known=True, text="t"):
    return Parse(text, key, rules, known, coverage)


def reading(p, key=HEAD, logprob=-0.5, corrected=None, change=0.0, **kw):
    return Reading(p, logprob, parse(key, **kw), corrected, change)


def test_the_frame_most_of_the_mass_agrees_on_wins_with_that_mass():
    readings = [reading(0.45, HEAD), reading(0.35, BODY), reading(0.2, BODY)]
    verdict = agree(readings, AgreementRule(min_agreement=0.5))
    assert verdict.parse.key == BODY and verdict.agreement == pytest.approx(0.55) and verdict.act
    assert not agree(readings, AgreementRule(min_agreement=0.6)).act  # split: ask


def test_a_slot_the_hypotheses_disagree_on_makes_the_rule_ask():
    split = [reading(0.4, HEAD), reading(0.35, BODY), reading(0.25, ("execute", ()))]
    verdict = agree(split, AgreementRule(min_agreement=0.5))
    assert verdict.parse.key == HEAD and not verdict.act


def test_incomplete_readings_support_nothing():
    rule = AgreementRule(min_coverage=0.6)
    slot_only = reading(0.9, BODY, coverage=0.0)  # "let the learn model for the bear"
    classifier = reading(0.05, BODY, rules=False)
    outside = reading(0.05, BODY, known=False)
    assert agree([slot_only, classifier, outside], rule).parse is None
    verdict = agree([slot_only, reading(0.1, HEAD)], rule)
    assert verdict.parse.key == HEAD and verdict.agreement == pytest.approx(0.1)


def test_a_correction_counts_with_its_weight_and_only_when_it_sounds_like_the_hypothesis():
    fixed = parse(HEAD)
    broken = reading(0.8, BODY, coverage=0.0, corrected=fixed, change=0.1)
    rule = AgreementRule(min_coverage=0.5, corrected_weight=0.5, max_change=0.3)
    assert agree([broken], rule).agreement == pytest.approx(0.4)
    far = reading(0.8, BODY, coverage=0.0, corrected=fixed, change=0.4)
    assert agree([far], rule).parse is None
    heard_right = reading(0.8, HEAD, corrected=parse(BODY))  # complete as heard: kept as heard
    assert agree([heard_right], rule).parse.key == HEAD


def test_a_second_opinion_confirms_only_the_frame_the_first_list_found_best():
    rule = AgreementRule(min_agreement=0.7)
    unsure = agree([reading(0.6, HEAD), reading(0.4, BODY)], rule)  # HEAD, short of 0.7
    sure_head = agree([reading(0.9, HEAD), reading(0.1, BODY)], rule)
    sure_body = agree([reading(0.9, BODY), reading(0.1, HEAD)], rule)
    assert confirms(unsure, sure_head)
    assert not confirms(unsure, sure_body)  # another command: no confirmation
    assert not confirms(unsure, unsure)  # a second doubt is no confirmation
    assert not confirms(sure_head, sure_head)  # nothing to settle
    nothing = agree([reading(1.0, HEAD, coverage=0.0)], AgreementRule(min_coverage=0.6))
    assert not confirms(nothing, sure_head)  # the first list found no frame to confirm


def test_the_word_logprob_is_the_best_among_the_supporting_hypotheses():
    readings = [reading(0.6, HEAD, logprob=-2.0), reading(0.4, HEAD, logprob=-0.8)]
    verdict = agree(readings, AgreementRule(min_agreement=0.5, min_word_logprob=-1.0))
    assert verdict.word_logprob == -0.8 and verdict.act
    noise = [reading(0.99, HEAD, logprob=-5.5)]  # white noise heard confidently as a word
    assert not agree(noise, AgreementRule(min_word_logprob=-1.0)).act


keys = st.sampled_from([HEAD, BODY, ("stop", ()), ("greet", ())])
lists = st.lists(
    st.tuples(st.floats(0.01, 1.0), keys, st.floats(0, 1), st.booleans(), st.booleans()),
    min_size=1,
    max_size=6,
)


def _readings(raw):
    total = sum(p for p, *_ in raw)
    return [Reading(p / total, -0.5, parse(k, coverage=c, rules=r), None, 0.0, False)
            if not corrected else
            Reading(p / total, -0.5, parse(k, coverage=0.0), parse(k, coverage=c), 0.1)
            for p, k, c, r, corrected in raw]  # fmt: skip


@given(lists, st.floats(0, 1), st.floats(0, 1))
def test_agreement_is_the_largest_supported_mass_and_at_most_one(raw, coverage, weight):
    readings = _readings(raw)
    rule = AgreementRule(0.0, -99.0, coverage, weight, 1.0)
    verdict = agree(readings, rule)
    mass = {}
    heard = frozenset(r.heard.key for r in readings if rule.complete(r.heard))
    for r in readings:
        p, w = rule.support(r, heard)
        if p is not None:
            mass[p.key] = mass.get(p.key, 0.0) + r.posterior * w
    assert verdict.agreement == pytest.approx(max(mass.values(), default=0.0))
    assert 0.0 <= verdict.agreement <= 1.0 + 1e-9
    assert sum(mass.values()) <= 1.0 + 1e-9
    # the order of the list does not change what is agreed on
    assert agree(readings[::-1], rule).agreement == pytest.approx(verdict.agreement)


@given(lists)
def test_with_everything_complete_and_full_weight_the_masses_sum_to_one(raw):
    readings = [Reading(r.posterior, -0.5, parse(r.heard.key)) for r in _readings(raw)]
    verdict = agree(readings, ANY)
    assert verdict.act and 1 / 4 - 1e-9 <= verdict.agreement <= 1.0 + 1e-9
    keys_seen = {r.heard.key for r in readings}
    total = sum(agree([r for r in readings if r.heard.key == k], ANY).agreement for k in keys_seen)
    assert total == pytest.approx(1.0)


@given(lists, st.floats(0, 1), st.floats(0, 1))
def test_a_stricter_threshold_never_acts_more_often(raw, low, high):
    readings = _readings(raw)
    low, high = sorted((low, high))
    loose = agree(readings, AgreementRule(low, -99.0, 0.3))
    strict = agree(readings, AgreementRule(high, -99.0, 0.3))
    assert strict.act <= loose.act


def test_figures_count_refusals_as_wrong_and_take_stop_orders_at_once():
    rule = AgreementRule(min_agreement=0.7)
    cases = [
        Case((reading(0.9, HEAD),), HEAD),  # right
        Case((reading(0.6, HEAD), reading(0.4, BODY)), HEAD),  # refused
        Case((reading(0.9, BODY),), HEAD),  # confident wrong
        Case((), HEAD),  # nothing heard: refused
        Case((reading(0.2, BODY),), ("stop", ()), True, ("stop", ())),  # a stop order
    ]
    right, refused, wrong = figures(cases, rule)
    assert (right, refused, wrong) == pytest.approx((40.0, 40.0, 20.0))


def test_the_frontier_keeps_the_rows_no_other_beats_on_both_counts():
    rows = [("a", 50.0, 40.0, 5.0), ("b", 45.0, 50.0, 2.0), ("c", 40.0, 55.0, 3.0),
            ("d", 60.0, 30.0, 9.0)]  # fmt: skip
    assert [r[0] for r in frontier(rows)] == ["b", "a", "d"]


def test_the_choice_weighs_a_wrong_command_as_five_refusals():
    # (rule, intent+slot %, refused %, confident wrong %) of two rules on two sets
    cautious = [("a", 50.0, 48.0, 2.0), ("b", 56.0, 40.0, 4.0)]
    other = [("a", 40.0, 59.0, 1.0), ("b", 44.0, 54.0, 2.0)]
    assert choose([cautious, other]) == 0  # 50 - 10 + 40 - 5 = 75 against 56 - 20 + 44 - 10
    assert choose([cautious, other], cost=1.0) == 1
    with pytest.raises(ValueError, match="same rules"):
        choose([cautious, other[:1]])
