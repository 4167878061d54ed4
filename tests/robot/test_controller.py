"""The LAP controller: Learn and Produce within the stated tolerance; faults stop the arm."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.bus import Bus
from apprentice.messages import RobotState, StopRequest, TaskParameters, services, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.execution import TRACKING_TOLERANCE_MM
from apprentice.robot.figurines import Figurine, describe, figurine
from apprentice.robot.kinematics import REST_POSTURE
from apprentice.robot.safety import SafetyLimits
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator


def _head_demo(seed: int = 0) -> Demonstration:
    """The bear's head traced with a minimum-jerk profile and a little noise, sampled at 50 Hz."""
    op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
    t = np.arange(0.0, op.duration + 1e-9, 0.02)
    noise = np.random.default_rng(seed).normal(0.0, 0.05, (len(t), 3))
    return Demonstration(t=t, position=op.intended(t) + noise, label="figurine_one/head")


@pytest.fixture(scope="module")
def sim() -> SimulatedIiwa:
    return SimulatedIiwa()


@pytest.fixture(scope="module")
def model(sim):
    return LAPController(sim).learn(_head_demo(), phi=0.05)


def _params(**kw) -> TaskParameters:
    base = {"figurine": "figurine_one", "part": "outline", "speed_mm_s": 60.0}
    base["glue_type"] = "continuous"
    base.update(kw)
    return TaskParameters(**base)


def test_learn_meets_phi(model):
    assert model.decay == "linear"
    assert model.mse_ < 0.05
    assert model.n_dims_ == 3


@pytest.mark.parametrize("speed", [30.0, 90.0])
def test_produce_follows_the_plan(sim, model, speed):
    sim.reset(REST_POSTURE)
    controller = LAPController(sim)
    result = controller.produce(model, _params(speed_mm_s=speed))
    assert result.completed and result.fault is None
    assert len(result.executed) == len(result.planned)
    assert result.tracking_error_mm.max() < TRACKING_TOLERANCE_MM
    np.testing.assert_allclose(np.diff(result.t), 0.02, atol=1e-9)
    # temporal scaling: mean speed as requested
    length = np.linalg.norm(np.diff(result.planned, axis=0), axis=1).sum()
    assert length / result.sim_seconds == pytest.approx(speed, rel=0.02)
    # a continuous bead along the executed path, glue used
    assert result.glue.length_mm == pytest.approx(length, rel=0.02)
    assert controller.glue_level_ml < 50.0
    assert controller.status().state == "idle"


def test_point_glue_on_a_part_only(sim, model):
    sim.reset(REST_POSTURE)
    params = _params(glue_type="point", point_spacing_mm=8.0, part="head")
    result = LAPController(sim).produce(model, params)
    dots = result.glue.dots
    assert len(dots) > 20
    spacing = np.linalg.norm(np.diff(dots, axis=0), axis=1)
    assert np.median(spacing) == pytest.approx(8.0, abs=0.3)
    assert result.valve_open.mean() > 0.8  # the model is the head, so nearly all of it is glued
    body = _params(part="body")
    assert LAPController(sim).produce(model, body).valve_open.mean() < 0.2


def test_a_part_of_a_workpiece_the_arm_has_no_outline_of_is_refused_before_moving(sim, model):
    sim.reset(REST_POSTURE)
    before = sim.read_state().q.copy()
    with pytest.raises(ValueError, match="cannot glue the head of cat"):
        LAPController(sim).produce(model, _params(figurine="cat", part="head"))
    np.testing.assert_array_equal(sim.read_state().q, before)


def test_a_workpiece_stored_as_data_is_glued_along_its_own_part(sim, model):
    sim.reset(REST_POSTURE)
    owl = Figurine.from_description("owl", describe(figurine("figurine_one")))
    lookup = {"owl": owl}.__getitem__  # as the session's knowledge-base look-up: KeyError if none
    result = LAPController(sim, outline=lookup).produce(model, _params(figurine="owl", part="head"))
    assert result.completed and result.valve_open.mean() > 0.8  # the model is the bear's head


def test_produce_rejects_bad_parameters(sim, model):
    controller = LAPController(sim)
    with pytest.raises(ValueError, match="point_spacing_mm"):
        controller.produce(model, _params(glue_type="point"))
    with pytest.raises(ValueError, match="over 90%"):
        controller.produce(model, _params(speed_mm_s=400.0))


def _stops_in_the_fault_cycle(sim, result):
    """The fault ended the loop in the cycle it was seen, and the arm then stays put."""
    assert not result.completed
    assert sim.time == pytest.approx(result.fault.stamp)  # no cycle ran after the fault
    sim.external_wrench = None
    held = sim.read_state().tool_position
    for _ in range(5):
        state = sim.wait_cycle()
    assert np.linalg.norm(state.tool_position - held) < 0.1


def test_safety_break_stops_within_one_cycle(sim, model):
    sim.reset(REST_POSTURE)
    count, injected = [0], []

    def publish(state: RobotState) -> None:
        count[0] += 1
        if count[0] == 60:
            sim.safety_break = True
            injected.append(sim.time)

    result = LAPController(sim, publish=publish).produce(model, _params())
    assert result.fault.kind == "safety_break"
    assert result.fault.stamp == pytest.approx(injected[0] + 0.02)
    _stops_in_the_fault_cycle(sim, result)


def test_speed_fault_from_a_push_stops_the_arm(sim, model):
    sim.reset(REST_POSTURE)
    count = [0]

    def publish(state: RobotState) -> None:
        count[0] += 1
        if count[0] == 60:  # something knocks the glue head sideways
            sim.external_wrench = lambda *_: (np.array([0.0, 900.0, 0.0]), np.zeros(3))

    controller = LAPController(sim, publish=publish)
    result = controller.produce(model, _params())
    assert result.fault.kind == "velocity_limit"
    assert controller.status().state == "fault"
    _stops_in_the_fault_cycle(sim, result)


def test_joint_limit_fault(sim, model):
    sim.reset(REST_POSTURE)
    limits = SafetyLimits.for_robot(sim)
    planned, _ = LAPController(sim).plan(model, 60.0)
    joints, _ = sim.kinematics.solve_path(planned, REST_POSTURE)
    limits.joint_upper = limits.joint_upper.copy()
    limits.joint_upper[0] = float(np.mean([joints[:, 0].min(), joints[:, 0].max()]))
    result = LAPController(sim, limits=limits).produce(model, _params())
    assert result.fault.kind == "joint_limit"
    assert result.fault.details["joint"] == 1
    assert result.joints[-1, 0] > limits.joint_upper[0] >= result.joints[:-1, 0].max()
    _stops_in_the_fault_cycle(sim, result)


def test_watchdog_stop_over_the_bus(sim, model):
    """A watchdog subscribed inline to robot/state calls robot/stop; the arm stops at once."""
    sim.reset(REST_POSTURE)
    bus = Bus()
    controller = LAPController(sim, publish=lambda s: bus.publish(topics.ROBOT_STATE, s))
    bus.advertise(services.ROBOT_STOP, controller.handle_stop)
    seen, answers = [], []

    def watchdog(state: RobotState) -> None:
        seen.append(state)
        if len(seen) == 40:
            request = StopRequest(reason="test fault", source="watchdog")
            answers.append(bus.call_nowait(services.ROBOT_STOP, request).result())

    bus.subscribe(topics.ROBOT_STATE, watchdog, inline=True)
    result = controller.produce(model, _params())
    assert answers[0].stopped
    assert result.fault.kind == "stop_request"
    assert len(seen) == 40  # not one more cycle ran
    assert controller.status().state == "stopped"
    assert seen[0].executing and len(seen[0].joint_positions) == 7


def test_teaching_counts_only_its_recording_cycles_as_the_loops():
    """What the teaching computes after its cycles (the recording's kinematics, its deviation
    from the path) is not a control cycle: the loop is not 'running' then, so the state stream
    reads the arm afresh. It was, and under load the re-sent heartbeat fell 0.5 s behind and
    the watchdog stopped the chat's arm after a successful demonstration."""
    import logging

    controller = LAPController(SimulatedIiwa())
    seen: list[bool] = []

    class Taught(logging.Handler):  # the teaching logs its recording once it is computed
        def emit(self, record: logging.LogRecord) -> None:
            if record.getMessage().startswith("taught "):
                seen.append(controller.loop.running)

    handler, teaching = Taught(), logging.getLogger("apprentice.robot.teaching")
    teaching.addHandler(handler)
    level = teaching.level
    teaching.setLevel(logging.INFO)
    cycling: list[bool] = []
    controller.publish = lambda state: cycling.append(controller.loop.running)
    try:
        op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
        demo = controller.teach(op, "figurine_one/head")
    finally:
        teaching.removeHandler(handler)
        teaching.setLevel(level)
    assert demo.n_samples > 10
    assert seen == [False]  # computed outside the loop's cycles
    assert any(cycling)  # ... which did run, and published
