"""The simulated iiwa: joint control at 50 Hz over 2 ms physics, compliant mode."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.robot.interface import RobotInterface
from apprentice.robot.kinematics import REST_POSTURE
from apprentice.robot.simulation import SimulatedIiwa


@pytest.fixture(scope="module")
def sim() -> SimulatedIiwa:
    return SimulatedIiwa()


def test_implements_the_robot_interface(sim):
    assert isinstance(sim, RobotInterface)
    assert sim.control_period == pytest.approx(0.02)
    assert sim.n_substeps == 10


def test_position_mode_reaches_a_joint_target(sim):
    sim.reset(REST_POSTURE)
    goal = REST_POSTURE + np.array([0.3, -0.2, 0.2, 0.3, -0.3, 0.2, 0.5])
    state = sim.move_to(goal, speed=0.8)
    np.testing.assert_allclose(state.q, goal, atol=1e-3)
    assert np.abs(state.qd).max() < 0.05
    assert state.stamp == pytest.approx(sim.time)


def test_cartesian_command_moves_the_tip(sim):
    sim.reset(REST_POSTURE)
    start = sim.read_state().tool_position
    target = start + np.array([10.0, -5.0, 2.0])
    for _ in range(40):
        sim.command_cartesian(target)
        state = sim.wait_cycle()
    np.testing.assert_allclose(state.tool_position, target, atol=0.05)
    with pytest.raises(ValueError, match="out of reach"):
        sim.command_cartesian([3000.0, 0.0, 0.0])


def test_compliant_mode_floats_and_yields_to_a_push(sim):
    sim.reset(REST_POSTURE)
    sim.set_mode("compliant")
    start = sim.read_state().tool_position
    for _ in range(50):  # 1 s without a hand: gravity compensation keeps it in place
        state = sim.wait_cycle()
    assert np.linalg.norm(state.tool_position - start) < 0.01
    sim.external_wrench = lambda *_: (np.array([0.0, 5.0, 0.0]), np.zeros(3))
    for _ in range(25):
        state = sim.wait_cycle()
    sim.external_wrench = None
    assert state.tool_position[1] - start[1] > 5.0  # pushed along +y by several mm
    sim.hold()
    held = sim.wait_cycle().tool_position
    for _ in range(10):
        state = sim.wait_cycle()
    assert np.linalg.norm(state.tool_position - held) < 0.1


def test_bad_arguments(sim):
    with pytest.raises(ValueError, match="mode must be"):
        sim.set_mode("limp")
    with pytest.raises(ValueError, match="7 finite joint angles"):
        sim.command_joints(np.zeros(6))
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        sim.reset(np.zeros(3))


def test_paced_cycles_take_real_time():
    import time

    paced = SimulatedIiwa(time_scale=1.0)
    start = time.perf_counter()
    for _ in range(10):
        paced.wait_cycle()
    assert time.perf_counter() - start == pytest.approx(0.2, abs=0.06)
    with pytest.raises(ValueError, match="time_scale"):
        SimulatedIiwa(time_scale=-1.0)
