"""A workpiece added as data is understood, offered, taught, executed and re-taught (issue 21)."""

from __future__ import annotations

import asyncio
import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.app.session import Session, SessionConfig
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.vocabulary import Vocabulary
from apprentice.knowledge import KnowledgeBase
from apprentice.knowledge.publisher import workpieces
from apprentice.robot.figurines import Figurine, describe, figurine


def cat_outline(ear_mm: float = 20.0) -> dict:
    """The bear's outline with pointed ears: a cat, described as data."""
    bear = describe(figurine("figurine_one"))
    head = next(s for s in bear["segments"] if s["name"] == "head")
    p = np.asarray(head["points"])
    centre = np.array([0.0, p[:, 1].min() + 45.0])
    phi = np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0])
    bump = sum(
        np.clip(1 - np.abs(phi - e) / 0.25, 0, None) for e in np.pi / 2 + np.array([-0.66, 0.66])
    )
    direction = (p - centre) / np.linalg.norm(p - centre, axis=1, keepdims=True)
    head["points"] = (p + ear_mm * bump[:, None] * direction).tolist()
    bear["description"] = "cat: the bear's body with pointed ears"
    return bear


def add_cat(kb: KnowledgeBase) -> Figurine:
    shape = Figurine.from_description("cat", cat_outline())
    kb.add_figurine(
        "cat",
        shape.part_lengths(),
        material="wood",
        aliases=["kitty", "the cat"],
        geometry=json.dumps(describe(shape)),
    )
    return shape


def test_the_description_round_trips_and_gives_the_path_lengths():
    bear = figurine("figurine_one")
    again = Figurine.from_description("figurine_one", describe(bear))
    assert [s.name for s in again.segments] == [s.name for s in bear.segments]
    for name, length in bear.part_lengths().items():
        assert abs(again.part_lengths()[name] - length) < 0.5  # resampled, same path
    cat = Figurine.from_description("cat", cat_outline())
    assert cat.part_lengths()["head"] > bear.part_lengths()["head"] + 20
    assert abs(cat.part_lengths()["body"] - again.part_lengths()["body"]) < 1e-9


@settings(max_examples=20, deadline=None)
@given(gap=st.floats(1.5, 50), which=st.sampled_from(["body_right", "head"]))
def test_an_outline_that_is_not_closed_is_refused(gap, which):
    description = describe(figurine("figurine_one"))
    seg = next(s for s in description["segments"] if s["name"] == which)
    seg["points"][-1] = [seg["points"][-1][0] + gap, seg["points"][-1][1]]
    try:
        Figurine.from_description("broken", description)
    except ValueError as exc:
        assert "closed" in str(exc) and which in str(exc)
    else:
        raise AssertionError("an open outline was accepted")


def test_the_nlu_understands_a_workpiece_once_its_vocabulary_is_reloaded():
    kb = KnowledgeBase.in_memory()
    add_cat(kb)
    nlu = NLU(use_classifier=False)
    assert nlu.parse("glue the outline of the cat").slots.get("figurine") != "cat"
    vocabulary = Vocabulary.from_workpieces(workpieces(kb).workpieces)
    nlu.reload(vocabulary)
    frame = nlu.parse("glue the outline of the cat")
    assert frame.slots["figurine"] == "cat" and frame.slots["part"] == "outline"
    assert nlu.parse("the kity please").slots["figurine"] == "cat"  # spelling knows it too
    assert nlu.parse("the bear").slots["figurine"] == "figurine_one"  # the others stay
    assert {"cat", "kitty"} <= vocabulary.words and "kitty" in vocabulary.prompt()
    assert "glue the outline of the cat" in " ".join(vocabulary.sentences()) or any(
        "the cat" in s for s in vocabulary.sentences()
    )


SCRIPT = [
    "hello",
    "I want to glue the cat",
    "teach you the cat",
    "stop teaching",
    "yes",
    "the head, continuous, 20 mm/s",
    "yes",
    "reteach the head",
    "stop teaching",
    "yes",
    "yes",
    "that's all",
]


def test_a_new_workpiece_is_taught_executed_and_retaught_in_a_scripted_session(tmp_path):
    async def main():
        config = SessionConfig(store=tmp_path / "kb", models_dir=tmp_path / "models")
        async with Session(config) as s:
            before = await s.say("which figurine can you glue")
            add_cat(s.kb)  # as data, while the session runs
            s.reload_vocabulary()
            await s.settle()
            await s.run_script(SCRIPT)
            return before, "\n".join(t for who, t in s.transcript if who == "robot")

    before, said = asyncio.run(asyncio.wait_for(main(), 120))
    assert "cat" not in " ".join(before)
    lowered = said.lower()
    assert "did not understand" not in lowered and "do not know the cat" not in lowered
    for step in (
        "the cat",  # understood and offered
        "i have learned to glue the cat",
        "i have glued the head of the cat at 20 millimetres per second",
        "show me the head again",
        "i have re-learned the head",
    ):
        assert step in lowered, (step, said)
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        learned = kb.get_learned_task("glue_cat")
        assert learned is not None and learned.parameters.figurine == "cat"
        assert kb.learned_tasks(figurine="kitty")[0].name == "glue_cat"


def test_the_sessions_arm_takes_a_new_workpiece_outline_from_the_knowledge_base(tmp_path):
    from apprentice.app.session import open_knowledge
    from apprentice.app.sim import sim_controller

    # the composition root gives the arm the knowledge base's outlines when it makes it; the
    # session leaves the arm's attributes alone
    with open_knowledge(tmp_path / "kb") as kb:
        controller = sim_controller(0.0, kb)
        outline = controller.outline

        async def scenario():
            config = SessionConfig(models_dir=tmp_path / "m", controller=controller, knowledge=kb)
            async with Session(config) as s:
                shape = add_cat(s.kb)
                return shape, controller.outline("cat")

        shape, seen = asyncio.run(scenario())
        assert controller.outline is outline
    assert dict(seen.parts) == dict(shape.parts)
    np.testing.assert_allclose(seen.points, shape.points, atol=0.1)  # mm: stored, read back


def test_the_session_leaves_the_arms_outlines_as_they_were_made(tmp_path):
    from apprentice.app.sim import sim_controller
    from apprentice.robot.figurines import figurine

    controller = sim_controller(0.0)  # no knowledge base: the shipped figurines' outlines

    async def scenario():
        async with Session(SessionConfig(models_dir=tmp_path / "m", controller=controller)):
            return controller.outline

    assert asyncio.run(scenario()) is figurine
