"""Inverse kinematics: accuracy along a path, nozzle pointing down, joint limits respected."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.robot.figurines import figurine
from apprentice.robot.kinematics import REST_POSTURE, Kinematics


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics()


def test_frames_round_trip(kin):
    p = np.array([[10.0, -20.0, 3.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(kin.to_workpiece(kin.to_base(p)), p, atol=1e-12)


def test_path_error_under_a_tenth_of_a_millimetre(kin):
    path = figurine("figurine_two").path_3d()[::4]
    start = kin.solve(path[0], REST_POSTURE)
    joints, errors = kin.solve_path(path, start.q)
    assert errors.max() < 0.1
    # the recorded errors are the real ones: forward kinematics of the returned joints
    reached = kin.forward_path(joints)
    assert np.linalg.norm(reached - path, axis=1).max() < 0.1
    for q in joints[::50]:
        _, axis = kin.forward(q)
        assert axis @ kin.down > np.cos(1e-3)
    assert np.all(joints >= kin.lower) and np.all(joints <= kin.upper)


@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-150, 150),
    y=st.floats(-170, 170),
    z=st.floats(0, 80),
)
def test_any_workpiece_point_is_reached_within_limits(kin, x, y, z):
    result = kin.solve([x, y, z], REST_POSTURE)
    assert result.converged
    assert result.position_error_mm < 0.1
    assert np.all(result.q >= kin.lower) and np.all(result.q <= kin.upper)


def test_limits_hold_when_the_target_is_out_of_reach(kin):
    result = kin.solve([2000.0, 0.0, 0.0], REST_POSTURE, max_iter=100)
    assert not result.converged
    assert np.all(result.q >= kin.lower) and np.all(result.q <= kin.upper)


def test_limits_hold_with_a_tight_joint(kin):
    """Lock the base joint near zero: the target off to the side is reached with the others."""
    tight = Kinematics(kin.model)
    tight.lower, tight.upper = tight.lower.copy(), tight.upper.copy()
    tight.lower[0], tight.upper[0] = -0.05, 0.05
    result = tight.solve([0.0, 100.0, 3.0], REST_POSTURE)
    assert -0.05 <= result.q[0] <= 0.05
    assert result.converged and result.position_error_mm < 0.1
    free = kin.solve([0.0, 100.0, 3.0], REST_POSTURE)
    assert abs(free.q[0]) > 0.1  # without the lock, the base joint would have turned


def test_unreachable_path_names_the_sample(kin):
    with pytest.raises(ValueError, match="IK failed at path sample 1"):
        kin.solve_path(np.array([[0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]]), REST_POSTURE)
    with pytest.raises(ValueError, match="targets_mm must have shape"):
        kin.solve_path(np.zeros((3, 2)), REST_POSTURE)
