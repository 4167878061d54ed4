"""Kinaesthetic teaching: recorded at 50 Hz from the robot's own joints, close to the intent."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.robot.figurines import figurine
from apprentice.robot.profiles import minimum_jerk
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator, distance_to_polyline, teach

#: Stated tolerance: recorded tip within this distance of the intended path (mm).
PATH_TOLERANCE_MM = 2.0


@pytest.fixture(scope="module")
def session():
    sim = SimulatedIiwa()
    path = figurine("figurine_one").path_3d("head")
    operator = VirtualOperator(path, mean_speed=50.0, seed=3)
    return sim, operator, teach(sim, operator, label="figurine_one/head")


def test_records_at_50_hz(session):
    _, operator, result = session
    demo = result.demonstration
    np.testing.assert_allclose(np.diff(demo.t), 0.02, atol=1e-9)
    assert demo.sample_rate == pytest.approx(50.0)
    assert demo.duration == pytest.approx(operator.duration + 0.6, abs=0.021)
    assert demo.label == "figurine_one/head"


def test_recording_is_the_robots_measurement(session):
    sim, _, result = session
    demo = result.demonstration
    np.testing.assert_allclose(sim.kinematics.forward_path(demo.joints), demo.position, atol=1e-9)
    # not the intended path: dynamics and tremor leave their trace
    assert np.abs(demo.position - result.intended).max() > 0.05


def test_recorded_path_is_close_to_the_intended_one(session):
    _, operator, result = session
    assert result.path_deviation_mm.max() < PATH_TOLERANCE_MM
    demo = result.demonstration
    np.testing.assert_allclose(demo.position[0], operator.path_mm[0], atol=PATH_TOLERANCE_MM)
    np.testing.assert_allclose(demo.position[-1], operator.path_mm[-1], atol=PATH_TOLERANCE_MM)


def test_minimum_jerk_profile_and_strokes():
    tau = np.linspace(0, 1, 101)
    s = minimum_jerk(tau)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    path = np.column_stack([np.linspace(0, 100, 201), np.zeros(201), np.zeros(201)])
    op = VirtualOperator(path, strokes=(40.0,), mean_speed=20.0)
    assert op.duration == pytest.approx(5.0)
    # the hand comes to a halt at the stroke boundary (t = 2 s)
    speed = np.linalg.norm(np.diff(op.intended(np.array([1.99, 2.01])), axis=0)) / 0.02
    assert speed < 0.1
    with pytest.raises(ValueError, match="mean_speed"):
        VirtualOperator(path, mean_speed=0.0)


def test_distance_to_polyline():
    line = np.array([[0.0, 0, 0], [10, 0, 0]])
    d = distance_to_polyline(np.array([[5.0, 3, 0], [-4, 0, 3], [12, 0, 0]]), line)
    np.testing.assert_allclose(d, [3, 5, 2])
