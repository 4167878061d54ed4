"""Numbers keep their sign, magnitude and unit, or are refused; a frame is always valid JSON."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.quantities import QUANTITIES, Refusal, admissible

_UNITS = {"mm/s": 1.0, "cm/s": 10.0, "millimetres per second": 1.0}


@pytest.fixture(scope="module")
def nlu() -> NLU:
    return NLU(use_classifier=False)


@pytest.mark.parametrize(
    ("text", "refused"),
    [
        ("glue the outline of the bear at -20 mm/s", {"slot": "speed_mm_s", "value": -20.0}),
        ("glue at minus twenty millimetres per second", {"slot": "speed_mm_s", "value": -20.0}),
        ("glue at 1,000,000 mm/s", {"slot": "speed_mm_s", "value": 1e6}),
        ("glue at 1e-3 mm/s", {"slot": "speed_mm_s", "value": 1e-3}),
        ("glue at 1e308 mm/s", {"slot": "speed_mm_s", "value": 1e308}),
        ("speed " + "9" * 400, {"slot": "speed_mm_s", "value": None}),
        ("one hundred and twenty mm/s", {"slot": "speed_mm_s", "value": 120.0}),
        ("glue at 0 mm/s", {"slot": "speed_mm_s", "value": 0.0}),
        ("points 0.1 mm apart", {"slot": "point_spacing_mm", "value": 0.1}),
    ],
)
def test_absurd_numbers_are_refused_with_what_was_heard(nlu, text, refused):
    frame = nlu.parse(text)
    assert "speed_mm_s" not in frame.slots and "point_spacing_mm" not in frame.slots
    assert [{k: r[k] for k in refused} for r in frame.refused] == [refused]
    json.dumps(frame.to_dict(), allow_nan=False)


def test_the_refusal_says_what_was_heard_and_the_range(nlu):
    (refusal,) = nlu.parse("glue at -20 mm/s").refused
    assert Refusal.from_dict(refusal).sentence() == (
        "I heard minus 20 millimetres per second; a speed must be between 1 and 100 "
        "millimetres per second."
    )
    (huge,) = nlu.parse("speed " + "9" * 400).refused
    assert "far too large" in Refusal.from_dict(huge).sentence()


def test_a_valid_value_after_a_refused_one_wins_and_the_other_way_round(nlu):
    frame = nlu.parse("-20 mm/s, no, 20 mm/s")
    assert frame.slots.get("speed_mm_s") == 20.0 and not frame.refused
    frame = nlu.parse("20 mm/s, no, -20 mm/s")
    assert "speed_mm_s" not in frame.slots and frame.refused[0]["value"] == -20.0


def _written(value: float, style: str) -> str:
    if style == "thousands" and float(value).is_integer():
        return f"{int(value):,}"
    if style == "exponent" and value != 0:
        return f"{value:.3e}"
    return f"{value:.2f}" if not float(value).is_integer() else str(int(value))


@settings(max_examples=300, deadline=None)
@given(
    value=st.one_of(
        st.integers(-(10**9), 10**9).map(float),
        st.floats(-1e4, 1e4, allow_nan=False).map(lambda v: round(v, 2)),
        st.floats(1e-12, 1e300).map(lambda v: float(f"{v:.3e}")),
    ),
    style=st.sampled_from(["plain", "thousands", "exponent"]),
    unit=st.sampled_from(sorted(_UNITS)),
    template=st.sampled_from(["glue at {} {}", "set the speed to {} {}", "{} {} please"]),
)
def test_a_speed_keeps_sign_magnitude_and_unit_or_is_refused(nlu, value, style, unit, template):
    written = _written(value, style)
    said = float(written.replace(",", ""))
    frame = nlu.parse(template.format(written, unit))
    json.dumps(frame.to_dict(), allow_nan=False)
    in_mm_s = said * _UNITS[unit]
    if QUANTITIES["speed_mm_s"].admits(in_mm_s):
        assert frame.slots["speed_mm_s"] == pytest.approx(round(in_mm_s, 2))
        assert not frame.refused
    else:
        assert "speed_mm_s" not in frame.slots
        (refusal,) = frame.refused
        assert refusal["slot"] == "speed_mm_s"
        assert refusal["value"] == (pytest.approx(said) if math.isfinite(said) else None)


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("0123456789-+.,eE /msc ")) | st.characters()))
def test_every_frame_is_json_and_every_number_admissible(nlu, text):
    frame = nlu.parse(text)
    json.dumps(frame.to_dict(), allow_nan=False)
    for slot, value in frame.slots.items():
        assert admissible(slot, value), (text, slot, value)
