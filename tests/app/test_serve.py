"""The system in several processes over Zenoh: robot, knowledge, skills, dialogue, chat (slow:
real processes)."""

from __future__ import annotations

import asyncio
import time

import pytest

from tests.app.processes import Process
from tests.app.test_session import SCRIPT, STEPS, assert_in_order
from tests.knowledge.netutil import free_port

pytestmark = pytest.mark.slow


def _robot(endpoint: str) -> Process:
    return Process(
        ["serve", "--units", "robot,watchdog", "--listen", endpoint, "--time-scale", "0.1"]
    )


def _session(endpoint: str, tmp_path) -> Process:
    return Process(
        [
            "serve",
            "--units",
            "knowledge,skills,dialogue",
            "--connect",
            endpoint,
            "--store",
            str(tmp_path / "kb"),
            "--models",
            str(tmp_path / "models"),
        ]
    )


def test_the_scripted_gluing_session_completes_across_three_processes(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    script = tmp_path / "session.txt"
    script.write_text(SCRIPT)
    robot, session = _robot(endpoint), _session(endpoint, tmp_path)
    try:
        robot.wait_for("ready")
        session.wait_for("ready")
        chat = Process(["chat", "--connect", endpoint, "--script", str(script)])
        assert chat.stop_after(300) == 0, chat.output
        out = chat.output
        assert "did not get" not in out and "did not understand" not in out
        assert "operator: hello" in out
        assert_in_order(out, STEPS)
        assert "Alarm" not in out
        executions = [line for line in robot.lines if "produced" in line]
        assert len(executions) == 3  # the robot's process glued: twice whole, once stopped
        typed = Process(["chat", "--connect", endpoint], stdin="hello\nwhich tasks do you know?\n")
        assert typed.stop_after(60) == 0, typed.output
        assert "robot: I know" in typed.output and "bear" in typed.output
        # while the session runs, its store is locked; apprentice kb reads it through the unit
        locked = Process(["kb", "--store", str(tmp_path / "kb"), "learned"])
        assert locked.stop_after(60) == 2 and "--connect" in locked.output
        through = Process(["kb", "--connect", endpoint, "learned"])
        assert through.stop_after(60) == 0, through.output
        assert "glue_figurine_one" in through.output
        # a write over the bus is signed with the user's token; another user's is refused
        edit = Process(["kb", "--connect", endpoint, "set", "glue_new", "--speed", "21"])
        assert edit.stop_after(60) == 0 and "speed_mm_s=21.0" in edit.output, edit.output
        other = {"APPRENTICE_HOME": str(tmp_path / "another-user")}
        refused = Process(["kb", "--connect", endpoint, "update", "CLEAR ALL"], env=other)
        assert refused.stop_after(60) == 2 and "signature does not match" in refused.output
        after = Process(["kb", "--connect", endpoint, "learned"])
        assert after.stop_after(60) == 0 and "glue_figurine_one" in after.output
    finally:
        session.stop()
        robot.stop()


def test_the_scripted_gluing_session_completes_with_each_unit_in_a_process_of_its_own(tmp_path):
    """knowledge, robot+watchdog, skills and dialogue in four processes, chat in a fifth: the
    knowledge queries and signed writes, the skill calls and the robot's action cross the bus."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    script = tmp_path / "session.txt"
    script.write_text(SCRIPT)
    env = {"APPRENTICE_HOME": str(tmp_path / "home")}
    knowledge = Process(
        ["serve", "--units", "knowledge", "--listen", endpoint, "--store", str(tmp_path / "kb")],
        env=env,
    )
    started = [knowledge]
    try:
        knowledge.wait_for("ready")
        started.append(
            Process(
                ["serve", "--units", "robot,watchdog", "--connect", endpoint,
                 "--time-scale", "0.1"],
                env=env,
            )
        )  # fmt: skip
        skills = Process(
            ["serve", "--units", "skills", "--connect", endpoint,
             "--models", str(tmp_path / "models")],
            env=env,
        )  # fmt: skip
        started.append(skills)
        skills.wait_for("ready")
        dialogue = Process(["serve", "--units", "dialogue", "--connect", endpoint], env=env)
        started.append(dialogue)
        dialogue.wait_for("ready")
        chat = Process(["chat", "--connect", endpoint, "--script", str(script)], env=env)
        assert chat.stop_after(300) == 0, chat.output
        out = chat.output
        assert "did not get" not in out and "did not understand" not in out, out
        assert_in_order(out, STEPS)
        assert "Alarm" not in out
        executions = [line for line in started[1].lines if "produced" in line]
        assert len(executions) == 3  # the robot's process glued: twice whole, once stopped
        # the skill server's process wrote what it learned into the knowledge unit's store
        learned = Process(["kb", "--connect", endpoint, "learned"], env=env)
        assert learned.stop_after(60) == 0 and "glue_figurine_one" in learned.output
        assert any("applied an authenticated update" in line for line in knowledge.lines)
        assert not any("refused an update" in line for line in knowledge.lines)
    finally:
        for process in reversed(started):
            process.stop()


def test_a_killed_robot_process_is_noticed_told_and_rejoins(tmp_path):
    """kill -9 of the robot: the dialogue's process notices within 0.5 s and tells the operator;
    what was learned stays; a new robot process on the same endpoint is used without restarting
    the others."""
    from apprentice.app.serve import SAY_SERVICE, SayRequest
    from apprentice.bus import Bus
    from apprentice.messages import topics
    from apprentice.zenoh_transport import ZenohTransport

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    robot, session = _robot(endpoint), _session(endpoint, tmp_path)
    heard: list[tuple[float, str, str]] = []  # (monotonic time, kind, text)

    async def scenario():
        async with Bus(ZenohTransport(connect=[endpoint], service_timeout_s=300)) as bus:
            bus.subscribe(
                topics.ALARM,
                lambda a: heard.append((time.monotonic(), a.kind, a.message)),
                inline=True,
            )
            bus.subscribe(
                topics.PROMPT,
                lambda p: heard.append((time.monotonic(), "prompt", p.text)),
                inline=True,
            )
            await bus.transport.wait_for_service(SAY_SERVICE, timeout=60)

            async def say(text: str) -> str:
                reply = await bus.call(SAY_SERVICE, SayRequest(text=text))
                return " ".join(reply.replies)

            for line in ("hello", "I want to glue the bear",
                         "the head, point mode, dots 5 mm apart, 15 mm/s", "start teaching",
                         "stop teaching", "yes"):  # fmt: skip
                await say(line)
            assert "I have learned to glue the bear" in " ".join(t for *_, t in heard)
            killed = time.monotonic()
            await asyncio.to_thread(robot.kill)
            async with asyncio.timeout(10):
                while not any(kind == "robot_lost" for _, kind, _ in heard):
                    await asyncio.sleep(0.01)
            noticed = next(t for t, kind, _ in heard if kind == "robot_lost") - killed
            async with asyncio.timeout(10):  # the dialogue's prompt comes after the alarm
                while not any(kind == "prompt" and "Alarm" in text for _, kind, text in heard):
                    await asyncio.sleep(0.01)
            told = next(t for t, kind, text in heard if kind == "prompt" and "Alarm" in text)
            known = await say("which tasks do you know?")
            restarted = _robot(endpoint)
            await asyncio.to_thread(restarted.wait_for, "ready")
            async with asyncio.timeout(30):
                while not any("connected again" in text for *_, text in heard):
                    await asyncio.sleep(0.05)
            glued = await say("glue the head of the bear")
            if "yes" in glued.lower() or "?" in glued:
                glued += " " + await say("yes")
            return noticed, told - killed, known, glued, restarted

    restarted = None
    try:
        robot.wait_for("ready")
        session.wait_for("ready")
        noticed, told, known, glued, restarted = asyncio.run(scenario())
        print(f"robot loss noticed after {noticed:.3f} s, operator told after {told:.3f} s")
        assert noticed < 0.5, f"the robot's loss was noticed after {noticed:.3f} s"
        assert told < 1.0
        assert "bear" in known.lower()  # nothing learned was lost
        assert "I have glued the head of the bear" in glued, glued
        assert any("produced" in line for line in restarted.lines)  # by the new robot process
        assert session.proc.poll() is None  # the dialogue's process never restarted
    finally:
        session.stop()
        robot.stop()
        if restarted is not None:
            restarted.stop()


def test_teaching_by_hand_on_the_robot_process_arm_survives_the_dialogue_process(tmp_path):
    """--demonstrations arm: start/stop teaching over the bus records what the simulated arm
    measured while the hand guided it, in the robot's process, which learns the model and keeps
    it; kill -9 of the dialogue's process loses nothing learned."""
    from apprentice.app.serve import SAY_SERVICE, SayRequest
    from apprentice.bus import Bus
    from apprentice.robot.demonstration import Demonstration
    from apprentice.zenoh_transport import ZenohTransport

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = {"APPRENTICE_HOME": str(tmp_path / "home")}
    arm = str(tmp_path / "arm")
    robot = Process(["serve", "--units", "robot,watchdog", "--listen", endpoint,
                     "--time-scale", "0.1", "--models", arm], env=env)  # fmt: skip
    session = Process(["serve", "--units", "knowledge,skills,dialogue", "--connect", endpoint,
                       "--store", str(tmp_path / "kb"), "--models", str(tmp_path / "models"),
                       "--demonstrations", "arm"], env=env)  # fmt: skip

    async def teach() -> str:
        async with Bus(ZenohTransport(connect=[endpoint], service_timeout_s=300)) as bus:
            await bus.transport.wait_for_service(SAY_SERVICE, timeout=60)
            said = []
            for line in ("hello", "I want to glue the bear",
                         "the head, point mode, dots 5 mm apart, 15 mm/s", "start teaching",
                         "stop teaching", "yes"):  # fmt: skip
                said.extend((await bus.call(SAY_SERVICE, SayRequest(text=line))).replies)
            return " ".join(said)

    try:
        robot.wait_for("ready")
        session.wait_for("ready")
        said = asyncio.run(teach())
        assert "I have learned to glue the bear" in said, said
        robot.wait_for("taught 'figurine_one' by hand")
        robot.wait_for("learned 'figurine_one'")
        session.kill()
    finally:
        session.stop()
        robot.stop()
    demos = list((tmp_path / "arm" / "robot").glob("figurine_one.*.demo.csv"))
    models = list((tmp_path / "arm" / "robot").glob("figurine_one.*.json"))
    assert len(demos) == 1 and len(models) == 1
    demo = Demonstration.load_csv(demos[0])
    assert demo.joints is not None and demo.n_samples > 100  # the arm's own measurement, 50 Hz
    assert abs(demo.sample_rate - 50.0) < 1.0
    import dmpplus

    model = dmpplus.load(models[0])
    assert dmpplus.mse(demo.position, model.rollout()) < 0.05  # learned there, within phi
    after = Process(["kb", "--store", str(tmp_path / "kb"), "learned"], env=env)
    assert after.stop_after(60) == 0 and "glue_figurine_one" in after.output, after.output
