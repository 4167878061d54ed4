"""The dialogue system on the bus: scripted sessions, pre-emption, and the chat command."""

from __future__ import annotations

import argparse
import asyncio
import json
import threading

import pytest

from apprentice.app import chat
from apprentice.app.commands import chat as chat_command
from apprentice.app.commands import nlu as nlu_command
from apprentice.app.session import Session, SessionConfig
from apprentice.dialogue.frame import FRAME_TOPIC
from apprentice.dialogue.nlu import parse
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import Alarm, topics
from apprentice.skills import RecordedDemonstrations, SkillServer
from tests.waiting import until

SCRIPT = """\
# configure, validate, teach (recorded demonstration), adapt, execute, stop, resume
hello
I want to glue the bear
the head, point mode, dots 5 mm apart, 80 mm/s
yes
start teaching
stop teaching
yes
yes
reteach the head
stop teaching
yes
yes
stop
continue from where you stopped
yes
that's all
"""


#: what the robot says in the scripted session, in order
STEPS = [
    "outside the range for point gluing on wood",  # validation explained
    "recommend a speed of 15 millimetres per second",
    "Okay, 15 millimetres per second.",  # ... and accepted
    "Teaching mode is on",
    "I have recorded 751 samples",
    "I have learned to glue the bear",
    "I have glued the head of the bear at 15 millimetres per second",
    "Show me the head again",
    "I have re-learned the head",
    "I am gluing the head of the bear",
    "I have stopped",  # the stop in the middle of the execution
    "The robot stopped after",
    "Shall I glue the rest of the head of the bear",  # resumed, after a confirmation
    "from where I stopped at",
    "I have glued the head of the bear",
    "goodbye",
]


def assert_in_order(out: str, steps: list[str]) -> None:
    """Every step is found in ``out`` (case-insensitive), each after the one before."""
    position = 0
    for step in steps:
        found = out.lower().find(step.lower(), position)
        assert found >= 0, f"missing (in order): {step!r}"
        position = found


def _args(tmp_path, **kw) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    chat_command.add_arguments(parser)
    argv = ["--store", str(tmp_path / "kb"), "--models", str(tmp_path / "models")]
    for key, value in kw.items():
        argv += [f"--{key.replace('_', '-')}", str(value)]
    return parser.parse_args(argv)


def test_scripted_session_configures_validates_teaches_adapts_and_executes(tmp_path, capsys):
    script = tmp_path / "session.txt"
    script.write_text(SCRIPT)
    assert chat_command.run(_args(tmp_path, script=script, time_scale=0.05)) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert "did not get" not in out and "did not understand" not in out
    assert lines[0].startswith("robot: ") and "operator: hello" in lines
    assert_in_order(out, STEPS)
    with KnowledgeBase.open(tmp_path / "kb") as kb:  # the learned task survived the session
        learned = kb.get_learned_task("glue_figurine_one")
        assert (
            learned is not None
            and (tmp_path / "models") in __import__("pathlib").Path(learned.model_path).parents
        )


def _run(coro):
    return asyncio.run(coro)


def test_a_stop_pre_empts_what_is_queued(tmp_path):
    async def main():
        config = SessionConfig(models_dir=tmp_path, time_scale=0.05)
        async with Session(config) as s:
            await s.run_script(
                [
                    "the bear, the outline, continuous, 20 mm/s",
                    "start teaching",
                    "stop teaching",
                    "yes",
                ]
            )
            assert s.state == "confirm"
            await s.say("yes", wait_for_robot=False)
            assert s.state == "executing"
            await s.until_moving()
            # several requests and then a stop arrive at once: the stop goes first and the
            # requests queued before it are dropped
            for text in ("make it 25 mm/s", "use point glue", "glue the head", "stop"):
                s.bus.publish(FRAME_TOPIC, parse(text))
            await s.settle()
            assert s.state == "stopped"
            assert s.dialogue.manager.params.speed_mm_s == 20.0
            assert s.dialogue.manager.params.glue_type == "continuous"
            said = [t for who, t in s.transcript if who == "robot"]
            assert any("The robot stopped after" in t for t in said)

    _run(main())


class _HeldHand:
    """A demonstration source whose operator guides the arm until the test lets go."""

    def __init__(self):
        self.inner, self.done = RecordedDemonstrations.synthetic(), threading.Event()

    def record(self, label):
        self.done.wait(30)
        return self.inner.record(label)


def test_the_bus_is_heard_while_a_demonstration_is_taken(tmp_path):
    async def main():
        hand = _HeldHand()
        config = SessionConfig(models_dir=tmp_path, demonstrations=hand)
        async with Session(config) as s:
            await s.run_script(["teach you the bear"])
            await s.say("stop teaching", wait_for_robot=False)
            await until(lambda: s.state == "recording", "the recording to begin")
            assert s.state == "recording"
            # the operator asks something while the arm's recording is still being taken
            answers = len(s.transcript)
            await s.say("what are you doing", wait_for_robot=False)
            await until(lambda: s.transcript[answers:] and s.transcript[-1][0] == "robot")
            said = [t for who, t in s.transcript if who == "robot"]
            assert s.state == "recording" and "taking the demonstration" in said[-1]
            hand.done.set()
            await s.settle()
            assert s.state == "confirm_demonstration"

    _run(main())


def test_a_watchdog_alarm_stops_the_execution(tmp_path):
    async def main():
        async with Session(SessionConfig(models_dir=tmp_path, time_scale=0.05)) as s:
            await s.run_script(
                [
                    "teach you the rabbit",
                    "stop teaching",
                    "yes",
                    "glue the outline continuous at 20 mm/s",
                    "yes",
                ]
            )
            # the script above teaches and glues; wait for the end, then go again
            assert s.state == "repeat_or_finish"
            await s.say("again")
            assert s.state == "confirm"  # proposed, every value stated
            await s.say("yes", wait_for_robot=False)
            s.bus.publish(
                topics.ALARM,
                Alarm(source="watchdog", kind="safety_break", message="The safety break is open."),
            )
            await s.settle()
            assert s.state == "stopped"
            assert any("safety break is open" in t for who, t in s.transcript if who == "robot")

    _run(main())


def test_chat_reads_scripts_and_reports_errors(tmp_path, capsys):
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing\n\n")
    with pytest.raises(ValueError, match="no operator line"):
        chat.read_script(empty)
    assert chat_command.run(_args(tmp_path, script=empty)) == 2
    assert "no operator line" in capsys.readouterr().err
    assert chat_command.run(_args(tmp_path, script=tmp_path / "missing.txt")) == 2


def test_speech_hook_says_what_is_missing(tmp_path, capsys, monkeypatch):
    import importlib

    real = importlib.import_module

    def fake(name, *a, **k):
        if name == "apprentice.speech.chat_io":
            raise ImportError("no module")
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", fake)
    parser = argparse.ArgumentParser()
    chat_command.add_arguments(parser)
    args = parser.parse_args(["--speech", "--memory"])
    assert chat_command.run(args) == 2
    assert "apprentice.speech.chat_io" in capsys.readouterr().err


def test_nlu_cli_prints_the_frame(capsys):
    parser = argparse.ArgumentParser()
    nlu_command.add_arguments(parser)
    assert nlu_command.run(parser.parse_args(["glue the head at 30 mm/s,", "point mode"])) == 0
    assert json.loads(capsys.readouterr().out) == {
        "intent": "execute",
        "slots": {"part": "head", "speed_mm_s": 30.0, "glue_type": "point"},
    }
    assert nlu_command.run(parser.parse_args(["--explain", "no, point gluing"])) == 0
    explained = json.loads(capsys.readouterr().out)
    assert explained["rule"] == "correct_no"
    assert explained["delexicalised"] == "no <glue_type> gluing"


def test_leaving_a_session_mid_execution_stops_the_arm_before_closing_the_store(tmp_path, caplog):
    # the execution's worker thread used to outlive the session and write to the closed store
    async def main():
        config = SessionConfig(store=tmp_path / "kb", models_dir=tmp_path, time_scale=0.05)
        async with Session(config) as s:
            await s.run_script(
                ["the bear, the outline, continuous, 20 mm/s", "start teaching", "stop teaching"]
            )
            await s.say("yes")
            await s.say("yes", wait_for_robot=False)
            await s.until_moving()
            assert isinstance(s.skills, SkillServer)
            controller = s.skills.controller
        # the stop waited for the execution's thread, which the arm's stop ended early
        assert controller.status()["state"] == "stopped"
        assert controller.status()["progress"] < 1.0

    caplog.set_level("WARNING")
    _run(main())
    errors = [r for r in caplog.records if r.levelname in ("ERROR", "CRITICAL")]
    assert not errors, [r.getMessage() for r in errors]
