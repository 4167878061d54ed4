"""No motion without a confirmation: random conversations drive the real manager and NLU.

Hypothesis draws sequences of operator utterances (commands, values, absurd numbers, yes and no,
stops, "again", "continue", copies of tasks, teaching) and plays them to a
:class:`~apprentice.dialogue.manager.DialogueManager` over a real
:class:`~apprentice.skills.SkillServer` with the playback controller, whose every other execution
is stopped half-way (as by the operator) so that resuming is reached too. After every utterance
the invariant is checked: a motion started only if the manager was in ``confirm``, the utterance
answered the question asked, that question stated the figurine, the part, the glue type and the
speed (and, for a resumed execution, where it resumes) of the motion, and one question started
at most one motion.
"""

from __future__ import annotations

import functools
import random
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from apprentice.dialogue.confirmation import AFFIRMATIONS
from apprentice.dialogue.manager import DialogueManager
from apprentice.dialogue.nlg import figurine_name
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.states import State
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import TaskParameters
from apprentice.skills import (
    RecordedDemonstrationController,
    RecordedDemonstrations,
    SkillServer,
    task_name,
)
from tests.dialogue.halting import StopsPartWay

UTTERANCES = (
    "the bear",
    "the rabbit",
    "the head",
    "the outline",
    "the body",
    "continuous",
    "point gluing",
    "dots 8 mm apart",
    "20 mm/s",
    "15 mm/s",
    "-20 mm/s",
    "80 mm/s",
    "1e308 mm/s",
    "glue at 1,000,000 mm/s",
    "a bit slower",
    "faster",
    "yes",
    "yes",
    "no",
    "go",
    "glue it",
    "glue the whole rabbit",
    "glue the head of the bear at 25 mm/s continuously",
    "again",
    "continue from where you stopped",
    "start again from the beginning",
    "stop",
    "what do you recommend",
    "use the recommended speed",
    "how many glue points will that be?",
    "the rabbit is the bear with another head",
    "copy the bear to the rabbit",
    "reconfigure",
    "reteach the head",
    "start teaching",
    "I'm done",
    "that's all",
    "hello",
)
_GLUE_WORDS = {"continuous": "continuous bead", "point": "glue points"}


@functools.cache
def _nlu() -> NLU:
    return NLU()


@pytest.fixture(scope="module")
def bear(tmp_path_factory) -> tuple[RecordedDemonstrations, Path]:
    """The synthetic demonstrations and the bear's learned model file (taught once, in a
    directory of the module's that pytest removes)."""
    demos = RecordedDemonstrations.synthetic(heads_from={"figurine_one": "figurine_two"})
    with KnowledgeBase.in_memory() as kb:
        models = tmp_path_factory.mktemp("confirmation-models")
        skills = SkillServer(RecordedDemonstrationController(), kb, demos, models)
        skills.teach(task_name("figurine_one"), demos.record("figurine_one"))
        return demos, Path(kb.get_learned_task(task_name("figurine_one")).model_path)


def _stated(question: str, params: TaskParameters, start_phase: float) -> bool:
    speed = f"{params.speed_mm_s:g} millimetres per second"
    part = f"the {params.part}"
    stated = (
        figurine_name(params.figurine) in question
        and part in question
        and _GLUE_WORDS[params.glue_type] in question
        and speed in question
    )
    if start_phase > 0:
        stated = stated and "from where I stopped" in question
    return stated


def converse(bear, utterances) -> list[tuple[TaskParameters, float]]:
    """Play ``utterances`` to a fresh manager over the taught ``bear`` (the fixture), checking
    the invariant; returns the motions."""
    demos, model = bear
    with tempfile.TemporaryDirectory() as models, KnowledgeBase.in_memory() as kb:
        kb.add_learned_task(
            task_name("figurine_one"), model, TaskParameters(figurine="figurine_one")
        )
        controller = StopsPartWay(at=0.4, every_other=True)
        dm = DialogueManager(SkillServer(controller, kb, demos, Path(models)))
        dm.start()
        nlu = _nlu()
        for text in utterances:
            state, question, before = dm.state, dm.question, len(controller.calls)
            frame = nlu.parse(text)
            dm.handle(frame)
            started = controller.calls[before:]
            assert len(started) <= 1, (text, started)
            if not started:
                continue
            params, start_phase = started[0]
            assert state == State.CONFIRM, (text, state)
            assert frame.intent in AFFIRMATIONS | {"resume", "restart"}, (text, frame.intent)
            assert _stated(question, params, start_phase), (question, params, start_phase)
            # the knowledge base keeps the values used, as the robot stated them
            stored = kb.get_task_parameters(task_name(params.figurine))
            assert stored.speed_mm_s == params.speed_mm_s
            assert stored.glue_type == params.glue_type
        return controller.calls


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.lists(st.sampled_from(UTTERANCES), min_size=1, max_size=30))
def test_no_motion_without_a_confirmation_that_states_every_value(bear, utterances):
    converse(bear, utterances)


def test_random_conversations_reach_motions_and_resumes(bear):
    """The invariant is not checked in vain: conversations biased towards yes move the arm,
    and some resume a stopped execution."""
    rng = random.Random(0)
    pool = [
        *(u for u in UTTERANCES if u != "that's all"),
        *["yes"] * 6,
        *["continue from where you stopped"] * 3,
        "glue the head of the bear at 25 mm/s continuously",
    ]
    motions = [m for _ in range(30) for m in converse(bear, rng.choices(pool, k=30))]
    assert len(motions) >= 10
    assert any(start_phase > 0 for _, start_phase in motions)
