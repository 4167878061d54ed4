"""SHACL validation of task parameters (real pyshacl on the real shapes), and recommendations."""

from __future__ import annotations

import pyshacl
import pytest
import rdflib
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.knowledge.recommend import profile, recommend
from apprentice.knowledge.validation import Validator, shapes_path
from apprentice.messages import TaskParameters

GOOD = TaskParameters(figurine="figurine_one", part="head", speed_mm_s=20, glue_type="continuous")


@pytest.fixture(scope="module")
def validator(shared_kb):
    return Validator(shared_kb)


def codes(report):
    return [v.code for v in report.violations]


def test_shapes_graph_is_valid_shacl():
    shapes = rdflib.Graph().parse(shapes_path(), format="turtle")
    meta = rdflib.Graph().parse(
        pyshacl.__file__.replace("__init__.py", "assets/shacl-shacl.ttl"), format="turtle"
    )
    conforms, _, text = pyshacl.validate(shapes, shacl_graph=meta)
    assert conforms, text


def test_good_task_passes(validator):
    report = validator.validate(GOOD)
    assert report.ok and report.violations == ()
    assert validator.validate(GOOD.model_copy(update={"figurine": "the bear"})).ok


def test_speed_out_of_range_for_glue_type_and_material(validator):
    report = validator.validate(GOOD.model_copy(update={"speed_mm_s": 45}))
    (v,) = report.violations
    assert v.code == "speed_out_of_range" and v.path == "speed_mm_s"
    assert v.params == {
        "speed_mm_s": 45,
        "glue_type": "continuous",
        "min_mm_s": 10,
        "max_mm_s": 40,
        "material": "wood",
        "parameter": "speed_mm_s",
    }
    assert v.text == (
        "45 millimetres per second is outside the range for continuous gluing on "
        "wood: between 10 and 40 millimetres per second."
    )
    # 45 mm/s is fine for continuous gluing on the plastic figurine two (up to 50)
    assert validator.validate(GOOD.model_copy(update={"figurine": "figurine_two"})).ok
    assert validator.validate(
        GOOD.model_copy(update={"figurine": "figurine_two", "speed_mm_s": 45})
    ).ok


def test_point_mode_needs_spacing_in_range(validator):
    point = GOOD.model_copy(update={"glue_type": "point", "speed_mm_s": 15})
    assert codes(validator.validate(point)) == ["missing_parameter"]
    assert validator.validate(point.model_copy(update={"point_spacing_mm": 10})).ok
    report = validator.validate(point.model_copy(update={"point_spacing_mm": 2}))
    (v,) = report.violations
    assert v.code == "spacing_out_of_range" and v.params["min_mm"] == 4.0
    assert "between 4 and 20 millimetres" in v.text


def test_unknown_figurine_and_part(validator):
    report = validator.validate(GOOD.model_copy(update={"figurine": "duck"}))
    assert codes(report) == ["unknown_figurine"]
    assert report.violations[0].params["known_figurines"] == ["figurine one", "figurine two"]
    report = validator.validate(GOOD.model_copy(update={"part": "tail"}))
    (v,) = report.violations
    assert v.code == "unknown_part" and v.params["known_parts"] == ["body", "head", "outline"]
    assert v.text == (
        "The figurine one has no part called tail; its parts are body, head and outline."
    )
    weird = validator.validate(GOOD.model_copy(update={"part": "left ear }"}))
    assert codes(weird) == ["unknown_part"]


def test_missing_parameters_only_when_complete(validator):
    partial = TaskParameters(glue_type="point", speed_mm_s=80)
    assert sorted(codes(validator.validate(partial))) == [
        "missing_parameter",
        "missing_parameter",
        "missing_parameter",
        "speed_out_of_range",
    ]
    early = validator.validate(partial, complete=False)
    assert codes(early) == ["speed_out_of_range"]
    assert early.violations[0].params["max_mm_s"] == 40.0  # generic point profile


def test_robot_must_own_the_tool_and_capability(kb):
    validator = Validator(kb)
    kb.update("DELETE DATA { ap:iiwa14 ap:hasTool ap:glue_head }")
    (v,) = validator.validate(GOOD).violations
    assert v.code == "tool_not_owned"
    assert v.text == "The KUKA LBR iiwa 14 R820 does not have the glue head mounted."
    kb.update(
        "INSERT DATA { ap:iiwa14 ap:hasTool ap:glue_head } ;"
        "DELETE DATA { ap:iiwa14 ap:hasCapability ap:Gluing }"
    )
    assert codes(validator.validate(GOOD)) == ["missing_capability"]


def test_enough_glue_for_the_path(kb):
    validator = Validator(kb)
    # continuous: head of figurine one is 250 mm at 0.0035 ml/mm = 0.875 ml
    kb.set_glue_level_ml(0.8)
    (v,) = validator.validate(GOOD).violations
    assert v.code == "not_enough_glue"
    assert v.params == {"part": "head", "needed_ml": 0.88, "level_ml": 0.8}
    kb.set_glue_level_ml(0.9)
    assert validator.validate(GOOD).ok
    # point: floor(250 / 5) + 1 = 51 points at 0.01 ml = 0.51 ml; 10 mm spacing needs 0.26 ml
    kb.set_glue_level_ml(0.3)
    point = GOOD.model_copy(update={"glue_type": "point", "speed_mm_s": 15, "point_spacing_mm": 5})
    (v,) = validator.validate(point).violations
    assert v.code == "not_enough_glue" and v.params["needed_ml"] == 0.51
    assert validator.validate(point.model_copy(update={"point_spacing_mm": 10})).ok


@settings(max_examples=25, deadline=None)
@given(
    speed=st.floats(min_value=0.1, max_value=200),
    glue=st.sampled_from(["continuous", "point"]),
    figurine=st.sampled_from(["figurine_one", "figurine_two", None]),
)
def test_property_speed_verdict_matches_the_recommended_range(
    validator, shared_kb, speed, glue, figurine
):
    p = TaskParameters(figurine=figurine, speed_mm_s=speed, glue_type=glue)
    report = validator.validate(p, complete=False)
    rec = recommend(shared_kb, glue, figurine=figurine)[0]
    inside = rec.minimum <= speed <= rec.maximum
    assert ("speed_out_of_range" not in codes(report)) == inside


def test_recommendations(shared_kb):
    speed, spacing = recommend(shared_kb, "point")
    assert (speed.parameter, speed.value, speed.unit, speed.material) == (
        "speed_mm_s",
        20.0,
        "mm/s",
        None,
    )
    assert (spacing.parameter, spacing.value, spacing.minimum, spacing.maximum) == (
        "point_spacing_mm",
        8.0,
        3.0,
        20.0,
    )
    (cont,) = recommend(shared_kb, "continuous", figurine="the bear")
    assert (cont.value, cont.material, cont.minimum, cont.maximum) == (20.0, "wood", 10.0, 40.0)
    assert recommend(shared_kb, "continuous", material="plastic")[0].value == 30.0
    # an unknown material falls back to the generic profile
    assert recommend(shared_kb, "continuous", material="glass")[0].value == 25.0
    with pytest.raises(ValueError, match="glue_type"):
        profile(shared_kb, "spray")


def test_recommended_values_always_validate(validator, shared_kb):
    for figurine in ("figurine_one", "figurine_two"):
        for glue in ("continuous", "point"):
            values = {r.parameter: r.value for r in recommend(shared_kb, glue, figurine=figurine)}
            p = TaskParameters(figurine=figurine, part="outline", glue_type=glue, **values)
            assert validator.validate(p).ok, (figurine, glue)


def test_concurrent_validations_agree(validator):
    from concurrent.futures import ThreadPoolExecutor

    cases = [GOOD.model_copy(update={"speed_mm_s": s}) for s in (5, 20, 45, 20, 39, 41) * 3]
    with ThreadPoolExecutor(4) as pool:
        verdicts = list(pool.map(lambda p: validator.validate(p).ok, cases))
    assert verdicts == [10 <= p.speed_mm_s <= 40 for p in cases]


@settings(max_examples=60, deadline=None)
@given(
    figurine=st.one_of(st.none(), st.text(max_size=30)),
    part=st.one_of(st.none(), st.text(max_size=30)),
    speed=st.one_of(st.none(), st.floats(min_value=1e-6, max_value=1e6)),
    spacing=st.one_of(st.none(), st.floats(min_value=1e-6, max_value=1e6)),
    glue=st.one_of(st.none(), st.sampled_from(["continuous", "point"])),
)
def test_property_any_text_validates_without_crashing(
    validator, figurine, part, speed, spacing, glue
):
    p = TaskParameters(
        figurine=figurine, part=part, speed_mm_s=speed, point_spacing_mm=spacing, glue_type=glue
    )
    report = validator.validate(p)
    assert report.ok == (not report.violations)
    assert all(v.text and v.code for v in report.violations)
