"""Conversations with the dialogue manager through every state and transition of its table."""

from __future__ import annotations

import contextlib
from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.dialogue.frame import GuiCommand
from apprentice.dialogue.manager import DialogueManager, TransitionError
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.nlu.corpus import operator_sentences
from apprentice.dialogue.states import STATES, STAY, TRANSITIONS, Transition, lookup
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import Alarm, SkillEvent, TaskParameters
from apprentice.robot.demonstration import Demonstration
from apprentice.skills import (
    RecordedDemonstrationController,
    RecordedDemonstrations,
    SkillServer,
    task_name,
)
from tests.dialogue.halting import StopsPartWay

BEAR_WITH_EARS = {"figurine_one": "figurine_two"}


@pytest.fixture(scope="module")
def nlu() -> NLU:
    return NLU()


@pytest.fixture(scope="module")
def demos() -> RecordedDemonstrations:
    base = RecordedDemonstrations.synthetic(heads_from={"figurine_one": "figurine_two"})
    # a "head" of the rabbit demonstrated 60 mm above the workpiece: it cannot be located
    head = base.record("figurine_two/head")
    astray = Demonstration(t=head.t, position=head.position + [0, 0, 60], label=head.label)
    return RecordedDemonstrations(
        [*(base.record(x) for x in base.labels if x != head.label), astray]
    )


class Deferred:
    """A runner that holds skills until the test releases them (execution 'in progress')."""

    def __init__(self):
        self.calls = deque()

    def __call__(self, skill, function, *args):
        self.calls.append((skill, function, args))

    def release(self, dm: DialogueManager, *other_args) -> list[str]:
        """Run the oldest held skill (with ``other_args`` instead of its own, if given)."""
        skill, function, args = self.calls.popleft()
        outcome = function(*(other_args or args))
        return dm.handle(SkillEvent(skill=skill, event=outcome.event, task=outcome.task))


class Talk:
    """An operator talking to a manager through the real NLU."""

    def __init__(self, dm: DialogueManager, nlu: NLU):
        self.dm, self.nlu = dm, nlu
        self.opening = dm.start()

    def __call__(self, text: str) -> str:
        return " ".join(self.dm.handle(self.nlu.parse(text)))

    @property
    def state(self) -> str:
        return self.dm.state


@contextlib.contextmanager
def managers(models_dir, demos, nlu):
    """A factory of managers over one knowledge base, and the list of those it made."""
    made: list[DialogueManager] = []
    kb = KnowledgeBase.in_memory()

    def factory(runner=None, learned=False, controller=None, source=None):
        controller = controller or RecordedDemonstrationController()
        source = source or demos
        skills = SkillServer(controller, kb, source, models_dir)
        if learned:
            skills.teach(
                task_name("figurine_one"),
                source.record("figurine_one"),
                TaskParameters(figurine="figurine_one"),
            )
        dm = DialogueManager(skills, runner=runner)
        made.append(dm)
        return Talk(dm, nlu)

    try:
        yield factory, made
    finally:
        kb.close()


@pytest.fixture
def make(tmp_path, demos, nlu):
    with managers(tmp_path / "models", demos, nlu) as (factory, _):
        yield factory


def test_teach_then_execute_then_finish(make):
    t = make()
    assert "bear or the rabbit" in " ".join(t.opening)
    assert t.state == "greeting"
    t("hello")
    assert t.state == "greeting"
    t("yes")
    assert t.state == "choose_task"
    assert "head" in t("the bear") and t.state == "fill_part"
    t("glue the head")
    assert t.state == "fill_glue_type"
    t("continuous")
    assert t.state == "fill_speed"
    reply = t("what speed do you recommend?")
    assert "recommend a speed of 20 millimetres per second" in reply and t.state == "fill_speed"
    reply = t("yes")  # the recommendation is taken; the task is not learned yet
    assert t.dm.params.speed_mm_s == 20.0
    assert "not learned" in reply and t.state == "confirm"
    assert "Teaching mode is on" in t("yes") and t.state == "teaching"
    assert "already" in t("start teaching")
    t("stop teaching")
    assert t.state == "confirm_demonstration"
    assert "show me again" in t("no").lower() and t.state == "teaching"
    assert "751 samples" in t("I'm done") and t.state == "confirm_demonstration"
    reply = t("yes")
    assert "learned to glue the bear" in reply and "Shall I glue the head of the bear" in reply
    assert t.state == "confirm"
    reply = t("yes")
    assert "I am gluing the head" in reply and "I have glued the head" in reply
    assert t.state == "repeat_or_finish"
    # "again" is proposed with every value, not done at once; a yes does it
    assert "Shall I glue the head of the bear" in t("again") and t.state == "confirm"
    assert "I have glued" in t("yes") and t.state == "repeat_or_finish"
    assert "Goodbye" in t("that's all") and t.state == "finished"
    assert "session is over" in t("glue the head")
    t("stop")
    assert t.state == "finished"
    t("hello")
    assert t.state == "greeting" and t.dm.params == TaskParameters()


def test_several_slots_correction_and_validation_failure(make):
    t = make(learned=True)
    reply = t("glue the head of the bear at 80 millimetres per second, point mode, dots 5 mm apart")
    # the knowledge base refuses 80 mm/s for point gluing on wood; the manager says why and
    # offers the recommended value
    assert "outside the range for point gluing on wood" in reply
    assert "recommend a speed of 15 millimetres per second" in reply
    assert t.state == "fill_speed" and t.dm.params.speed_mm_s is None
    assert "glue" in t("no").lower() and t.state == "fill_speed"
    assert not t.dm.pending  # the recommendation was declined
    reply = t("use the recommended speed")
    assert t.dm.params.speed_mm_s == 15.0 and t.state == "confirm"
    assert "Shall I glue the head of the bear at 15 millimetres per second" in reply
    reply = t("no, continuous gluing")
    assert t.dm.params.glue_type == "continuous" and t.state == "confirm"
    assert "continuous" in reply and ("instead" in reply or "then" in reply)
    assert "What shall I change" in t("no") and t.state == "confirm"
    t("the body")
    assert t.dm.params.part == "body" and t.state == "confirm"
    t("a bit faster")
    assert t.dm.params.speed_mm_s == pytest.approx(18.8) and t.state == "confirm"


def test_recommendation_without_glue_type_then_accepted(make):
    t = make(learned=True)
    t("the bear")
    t("the outline")
    reply = t("what do you recommend")
    assert "For continuous gluing" in reply and "For point gluing" in reply
    assert t.state == "fill_glue_type"
    t("accept the recommendation")  # not yet possible: which glue type?
    assert t.state == "fill_glue_type"
    t("point")
    assert t.state == "fill_spacing"
    reply = t("what would be a good point spacing")
    assert "glue points 10 millimetres apart" in reply
    t("ok")
    assert t.dm.params.point_spacing_mm == 10.0 and t.state == "fill_speed"
    t("twenty")  # a bare number answers the question asked
    assert t.dm.params.speed_mm_s == 20.0 and t.state == "confirm"
    t("what speed do you recommend?")
    t("ok take your suggestion")
    assert t.dm.params.speed_mm_s == 15.0 and t.state == "confirm"


def test_stop_in_the_middle_of_an_execution_and_restart(make):
    runner = Deferred()
    t = make(runner=runner, learned=True)
    t("the outline of the bear at 20 mm/s, continuous")
    assert t.state == "confirm"
    assert "I am gluing" in t("go")
    assert t.state == "executing" and len(runner.calls) == 1
    assert "next time" in t("make it 25 mm/s")
    assert t.dm.params.speed_mm_s == 25.0 and t.state == "executing"
    assert "gluing right now" in t("teach you a new task") and t.state == "executing"
    assert "recommend" in t("what speed do you recommend") and t.state == "executing"
    assert "I have stopped" in t("stop!") and t.state == "stopped"
    runner.release(t.dm)  # the execution finds the stop and does not move
    assert t.state == "stopped"
    assert t.dm.skills.last_outcome("execute").details["stopped"]
    # it had not moved: nothing to continue, so "restart" proposes the whole task
    assert "Shall I glue the outline of the bear at 25 millimetres" in t("restart")
    assert t.state == "confirm" and len(runner.calls) == 0
    t("yes")
    assert t.state == "executing"
    runner.release(t.dm)
    assert t.state == "repeat_or_finish"
    t("no")
    assert t.state == "finished"


def _halting(factory):
    """A talk over a learned bear whose executions stop a third of the way, and its controller."""
    controller = StopsPartWay(at=0.34)
    return factory(learned=True, controller=controller), controller


@pytest.fixture
def halting(make):
    return _halting(make)


def test_continue_from_where_it_stopped_resumes_and_a_plain_yes_asks_which(halting):
    t, controller = halting
    t("glue the head of the bear at 20 mm/s, continuous")
    reply = t("yes")
    assert "stopped after 34 percent" in reply and t.state == "stopped"
    phase = t.dm.stopped_at[0]
    # unclear: the robot asks which, stating every value
    reply = t("yes")
    assert "continue from where I stopped, or start again" in reply and t.state == "confirm"
    assert "head of the bear" in reply and "20 millimetres" in reply and "continuous" in reply
    assert "say 'continue'" in t("yes") and len(controller.calls) == 1  # still unclear
    controller.armed = False
    reply = t("continue from where you stopped")
    assert t.state == "repeat_or_finish" and len(controller.calls) == 2
    assert controller.calls[-1][1] == pytest.approx(phase)  # resumed, not restarted
    assert t.dm.skills.kb.get_task_parameters(task_name("figurine_one")).speed_mm_s == 20.0


def test_continue_is_proposed_and_start_again_warns_of_the_second_bead(halting):
    t, controller = halting
    t("glue the head of the bear at 20 mm/s, continuous")
    t("go")
    assert t.state == "stopped"
    controller.armed = False
    reply = t("continue from where you stopped")
    assert "the rest of the head of the bear" in reply and "from where I stopped at 34" in reply
    assert t.state == "confirm" and len(controller.calls) == 1
    t("no")
    reply = t("start again from the beginning")
    assert "from the start" in reply and "will get more" in reply and t.state == "confirm"
    t("yes")
    assert controller.calls[-1][1] == 0.0 and t.state == "repeat_or_finish"
    assert "nothing to continue" in t("carry on")


def test_a_second_yes_does_not_glue_again_and_the_whole_rabbit_is_asked(halting):
    t, controller = halting
    controller.armed = False
    t("glue the head of the bear at 20 mm/s, continuous")
    t("yes")
    assert len(controller.calls) == 1 and t.state == "repeat_or_finish"
    assert "Shall I glue" in t("yes") and len(controller.calls) == 1  # asked, not glued
    t("no")
    reply = t("glue the whole bear")
    assert "Shall I glue the outline of the bear" in reply and len(controller.calls) == 1


def test_a_refused_value_keeps_the_last_valid_one(make):
    t = make(learned=True)
    t("glue the head of the bear at 30 mm/s, continuous")
    assert t.state == "confirm"
    reply = t("glue at -20 mm/s")
    assert "I heard minus 20 millimetres per second; a speed must be between 1 and 100" in reply
    assert "stays at 30" in reply and t.dm.params.speed_mm_s == 30.0 and t.state == "confirm"
    reply = t("make it 80 mm/s")  # a plausible number the knowledge base refuses
    assert "outside the range" in reply and "stays at 30" in reply
    assert t.dm.params.speed_mm_s == 30.0 and t.state == "fill_speed"
    reply = t("a bit slower")
    assert t.dm.params.speed_mm_s == 24.0 and "24 millimetres per second" in reply
    assert t.state == "confirm"


def test_how_many_glue_points(make):
    t = make(learned=True)
    t("glue the head of the bear at 15 mm/s in point mode, dots 8 mm apart")
    reply = t("how many glue points will that be?")
    n = t.dm.skills.glue_points(t.dm.params)
    assert n and f"{n} glue points along the head of the bear, 8 millimetres apart" in reply
    assert t.state == "confirm"


def test_the_rabbit_is_the_bear_with_another_head(make):
    # the bear's "head" demonstration shows the rabbit's long ears, the rabbit's its own head
    t = make(learned=True, source=RecordedDemonstrations.synthetic(heads_from=BEAR_WITH_EARS))
    kb = t.dm.skills.kb
    t("the bear")
    reply = t("the rabbit is the bear with another head")
    assert "the rabbit starts as a copy" in reply and t.state == "adapting"
    rabbit = kb.get_learned_task(task_name("figurine_two"))
    assert rabbit.adapted_from == task_name("figurine_one")
    assert t.dm.params.figurine == "figurine_two" and t.dm.params.part == "head"
    t("I'm done")
    reply = t("yes")
    assert "re-learned" in reply or "learned" in reply
    assert kb.get_learned_task(task_name("figurine_two")).adapted_from == task_name("figurine_one")
    assert "already" in t("copy the bear to the rabbit")


def test_watchdog_alarm_and_gui_stop_pre_empt(make):
    runner = Deferred()
    t = make(runner=runner, learned=True)
    t("the head of the bear at 20 mm/s continuous")
    t("yes")
    assert t.state == "executing"
    reply = " ".join(
        t.dm.handle(
            Alarm(
                source="watchdog", kind="glue_supply", message="The glue cartridge is nearly empty."
            )
        )
    )
    assert "nearly empty" in reply and t.state == "stopped"
    runner.release(t.dm)
    assert "What shall I change" in t("no") and t.state == "stopped"
    t("reconfigure")
    assert t.state == "fill_part" and t.dm.params.speed_mm_s is None
    t.dm.handle(GuiCommand(command="stop", urgent=True))
    assert t.state == "stopped"


def test_execution_refused_at_run_time_is_explained(make):
    runner = Deferred()
    t = make(runner=runner, learned=True)
    t("the outline of the bear at 20 mm/s continuous")
    t("yes")
    t.dm.skills.kb.set_glue_level_ml(0.0)  # the cartridge ran dry meanwhile
    reply = " ".join(runner.release(t.dm))
    assert "glue" in reply and t.state == "stopped"


def test_partial_reteaching(make):
    t = make(learned=True)
    t("the head of the bear at 20 mm/s continuous")
    assert t.state == "confirm"
    assert "Show me the head again" in t("reteach the head") and t.state == "adapting"
    t("stop teaching")
    assert t.state == "confirm_demonstration"
    assert t("no") and t.state == "adapting"
    t("finished showing")
    reply = t("yes")
    assert "re-learned the head" in reply and t.state == "confirm"
    t("redo the body")
    assert t.state == "adapting"
    t("cancel")
    assert t.state == "confirm"
    assert "Show me the head again" in t("I will show you the head again")
    assert t.state == "adapting" and t.dm.adapt_part == "head"


def test_reteaching_what_was_never_learned_and_a_failed_adaptation(make):
    t = make()
    reply = t("reteach the head of the rabbit")
    assert "nothing to re-teach" in reply and t.state == "fill_glue_type"
    t("start teaching")
    t("stop teaching")
    t("yes")  # learned the rabbit
    t("glue continuous at 20 mm/s")
    assert t.state == "confirm"
    t("reteach the head")
    t("stop teaching")  # this recording lies 60 mm off the learned path
    reply = t("yes")
    assert "does not start and end on the learned path" in reply and t.state == "adapting"


def test_teaching_asks_for_the_figurine_first_and_can_be_cancelled(make):
    t = make()
    assert "Which figurine will you teach me" in t("I want to teach you a new task")
    assert t.state == "choose_task"
    t("the rabbit")
    assert t.state == "teaching"
    assert "next time" in t("use point glue")
    t("cancel")
    assert t.state in ("fill_part", "fill_spacing", "fill_speed")
    t("start teaching")
    t("change the parameters")
    assert t.state == "fill_part"


def test_loading_a_learned_model(make):
    t = make(learned=True)
    t2 = make()  # a fresh session on the same knowledge base
    assert "loaded what I learned about gluing the bear" in t2("load the model for the bear")
    assert t2.state == "fill_part"
    assert "cannot load" in t2("load the model for the rabbit") and t2.state == "choose_task"
    t2("load the learned task")  # which figurine?
    assert t2.state == "choose_task"
    assert t.state == "greeting"


def test_loading_takes_a_moment(make):
    runner = Deferred()
    t = make(runner=runner, learned=True)
    t("load the model for the bear")
    assert t.state == "loading"
    assert "still loading" in t("glue the head") and t.state == "loading"
    assert "loaded what I learned" in " ".join(runner.release(t.dm))
    assert t.state == "fill_part"


def _teaching_just_ended(make) -> tuple[Talk, Deferred]:
    """The operator has guided the arm around the bear and said 'stop teaching'; the recording
    is held by the runner."""
    runner = Deferred()
    t = make(runner=runner)
    t("teach you the bear")
    t("stop teaching")
    return t, runner


def test_the_demonstration_is_taken_while_the_dialogue_goes_on(make):
    # a kinaesthetic recording runs in a worker thread like the other skills: the manager
    # waits in "recording" and answers meanwhile
    t, runner = _teaching_just_ended(make)
    assert t.state == "recording" and [c[0] for c in runner.calls] == ["record"]
    assert "still taking your demonstration" in t("glue the head") and t.state == "recording"
    assert "taking the demonstration" in t("what are you doing")
    said = " ".join(runner.release(t.dm))
    assert "I have recorded" in said and t.state == "confirm_demonstration"


def test_a_failed_recording_goes_back_to_teaching(make):
    t, runner = _teaching_just_ended(make)
    said = " ".join(runner.release(t.dm, "figurine_nowhere"))  # a label the source lacks
    assert "I could not record a demonstration" in said and "nowhere" in said
    assert t.state == "teaching"


def test_learning_finished_after_a_stop_is_reported(make):
    t, runner = _teaching_just_ended(make)
    assert "Shall I learn it?" in " ".join(runner.release(t.dm))  # the recording
    t("yes")
    assert t.state == "learning"
    assert "still learning" in t("glue the outline at 20 mm/s") and t.state == "learning"
    t("stop")
    assert t.state == "stopped"
    assert "finished learning gluing the bear" in " ".join(runner.release(t.dm))
    assert task_name("figurine_one") in t.dm.skills.learned_tasks()


def test_a_recording_stopped_before_it_was_taken_is_not_kept_and_said_so(make):
    t, runner = _teaching_just_ended(make)
    t("stop")
    assert t.state == "stopped"
    said = " ".join(runner.release(t.dm))  # the recording's outcome arrives after the stop
    assert "is not kept" in said and "start teaching" in said
    assert t.state == "stopped" and t.dm.demo is None


def test_questions_small_talk_and_misunderstanding(make):
    t = make(learned=True)
    t("the bear")
    question = t.dm.question
    assert question in t("pardon?")
    assert "I expect" in t("help")
    assert "gluing the bear" in t("which tasks do you know")
    assert "which part to glue" in t("what are you doing")
    assert "1 learned task." in t("what are you doing")
    assert "10.0 millilitres of glue" in t("how much glue is left?")
    assert t("what are the current settings") == "The task so far: the bear."
    assert t("what is the current speed") == "The task so far: the bear."  # one setting asked
    assert "welcome" in t("thanks").lower() or "glad" in t("thanks").lower()
    reply = t("xyzzy plugh")
    assert "did not" in reply and question in reply
    t("switch to the rabbit")
    assert t.dm.params.figurine == "figurine_two"
    t("next figurine")
    assert t.state == "choose_task" and t.dm.params.figurine is None
    assert "do not know the duck" in t("take the duck")
    t("2")
    assert t.dm.params.figurine == "figurine_two"
    t("no")  # a plain no while a slot is asked: the question again
    assert t.state == "fill_part"
    t("hello")
    assert t.state == "fill_part"
    t("goodbye")
    assert t.state == "finished"


def test_an_action_choosing_a_state_outside_its_row_is_an_error(make, monkeypatch):
    t = make()
    monkeypatch.setattr(DialogueManager, "on_greet", lambda self, _: "executing")
    with pytest.raises(TransitionError, match="greet chose 'executing'"):
        t("hello")


def test_table_is_consistent():
    # "about 13 states" (issue 5), plus one waiting state per skill that takes time
    assert 13 <= len(STATES) <= 17
    for row in TRANSITIONS:
        assert hasattr(DialogueManager, f"on_{row.action}"), row.action
    # every state can be left, and every state but the start is entered by some row
    targets = {t for row in TRANSITIONS for t in row.targets if t != STAY}
    assert set(STATES) <= targets
    assert lookup("executing", "stop").action == "stop"
    assert lookup("teaching", "teach_stop").action == "end_teaching"
    assert lookup("recording", "record_done").targets == ("confirm_demonstration",)
    with pytest.raises(ValueError, match="unknown state"):
        Transition(("nowhere",), ("stop",), "stop", ("stopped",))


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.one_of(st.sampled_from(operator_sentences()), st.text(max_size=40)), max_size=12)
)
def test_fuzz_no_input_crashes_the_manager(fuzz_world, lines):
    dm, nlu = fuzz_world
    dm.reset()
    for line in lines:
        dm.handle(nlu.parse(line))
        assert dm.state in STATES


@pytest.fixture(scope="module")
def fuzz_world(tmp_path_factory, demos, nlu):
    kb = KnowledgeBase.in_memory()
    skills = SkillServer(
        RecordedDemonstrationController(), kb, demos, tmp_path_factory.mktemp("models")
    )
    skills.teach(
        task_name("figurine_one"),
        demos.record("figurine_one"),
        TaskParameters(figurine="figurine_one"),
    )
    yield DialogueManager(skills), nlu
    kb.close()


def _conversations():
    """Every test of this module that only talks to managers (its one argument is ``make``, or
    ``halting``), with the function that makes its argument from a manager factory."""
    makers = {"make": lambda factory: factory, "halting": _halting}
    return [
        (test, makers[args[0]])
        for name, test in globals().items()
        if name.startswith("test_")
        and len(args := test.__code__.co_varnames[: test.__code__.co_argcount]) == 1
        and args[0] in makers
    ]


def test_every_transition_row_was_taken(tmp_path, demos, nlu):
    """The conversations of this module, run again here, take every row of the table."""
    history = []
    conversations = _conversations()
    assert len(conversations) >= 15
    for k, (conversation, argument) in enumerate(conversations):
        with managers(tmp_path / f"models{k}", demos, nlu) as (factory, made):
            conversation(argument(factory))
        history.extend(step for dm in made for step in dm.history)
    missing = []
    for row in TRANSITIONS:
        taken = any(
            action == row.action
            and ("*" in row.source or state in row.source)
            and ("*" in row.triggers or trigger in row.triggers)
            for state, trigger, action, _ in history
        )
        if not taken:
            missing.append((row.source, row.triggers, row.action))
    assert not missing, missing
    visited = {s for s, *_ in history} | {new for *_, new in history}
    assert visited == set(STATES)


def test_greeting_back_repeats_only_the_question(make):
    t = make()
    said = t.dm.handle(t.nlu.parse("hello"))
    assert said[0] == "Hello!"
    assert len(said) == 2 and not said[1].startswith("Hello")
    assert "bear or the rabbit" in said[1]
