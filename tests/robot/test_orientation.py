"""The glue head's orientation taught by hand, learned as a pose DMP+ and reproduced by the IK."""

from __future__ import annotations

import numpy as np
import pytest

import dmpplus
from apprentice.messages import TaskParameters
from apprentice.robot import pointing
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import figurine
from apprentice.robot.kinematics import REST_POSTURE
from apprentice.robot.learning import VERTICAL_TOLERANCE_RAD
from apprentice.robot.locate import locate
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.task_model import nozzle_axes, tool_path
from apprentice.robot.teaching import VirtualOperator
from dmpplus import quaternion

#: How far the executed nozzle axis may be from the demonstrated one at the same phase, degrees.
AXIS_TOLERANCE_DEG = 1.0
#: A tilt of 20 degrees about the workpiece's x axis, reached by the end of the path.
TILT = (np.radians(20.0), 0.0)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles between unit vectors, degrees, shape (n,)."""
    return np.degrees(np.arccos(np.clip((a * b).sum(axis=-1), -1.0, 1.0)))


def _params() -> TaskParameters:
    return TaskParameters(
        figurine="figurine_one", part="outline", speed_mm_s=60.0, glue_type="continuous"
    )


@pytest.fixture(scope="module")
def sim() -> SimulatedIiwa:
    return SimulatedIiwa()


def _teach(sim: SimulatedIiwa, tilt: tuple[float, float]) -> Demonstration:
    sim.reset(REST_POSTURE)
    operator = VirtualOperator(
        figurine("figurine_one").path_3d("head"), mean_speed=60.0, tilt_rad=tilt
    )
    return LAPController(sim).teach(operator, "figurine_one/head")


@pytest.fixture(scope="module")
def tilted(sim):
    demo = _teach(sim, TILT)
    controller = LAPController(sim)
    model = controller.learn(demo)
    sim.reset(REST_POSTURE)
    return demo, model, controller.produce(model, _params())


def test_the_recording_holds_the_tools_orientation(sim):
    demo = _teach(sim, (0.0, 0.0))
    axes = pointing.axis_of(pointing.pointing(demo.orientation))
    _, frame = sim.kinematics.forward(demo.joints[-1])  # base frame
    np.testing.assert_allclose(sim.kinematics.workpiece_rotation @ axes[-1], frame, atol=1e-9)
    # held vertical by the hand: learned as a path, executed vertical as before
    assert _angle_deg(axes, pointing.DOWN).max() < np.degrees(VERTICAL_TOLERANCE_RAD)
    assert isinstance(LAPController(sim).learn(demo), dmpplus.DMPPlus)


def test_a_tilted_demonstration_is_learned_as_a_pose(tilted):
    demo, model, _ = tilted
    assert isinstance(model, dmpplus.CartesianDMPPlus)
    demonstrated = pointing.axis_of(pointing.pointing(demo.orientation))
    # the hand tilted the nozzle by 20 degrees (within its compliance), and the model has it
    assert _angle_deg(demonstrated[-1], pointing.DOWN) == pytest.approx(20.0, abs=1.0)
    assert _angle_deg(nozzle_axes(model), demonstrated).max() < 0.2
    assert dmpplus.mse(demo.position, tool_path(model)) < 0.05  # phi, mm^2


def test_a_tilted_demonstration_is_executed_tilted(sim, tilted):
    demo, _, result = tilted
    assert result.completed
    executed = pointing.axis_of(
        pointing.pointing(sim.kinematics.forward_orientation(result.joints))
    )
    # the demonstration's axis at the same phase (the execution is time-scaled by tau)
    t = np.arange(len(executed)) * sim.control_period / result.tau
    demonstrated = pointing.axis_of(pointing.pointing(demo.orientation))
    at_phase = np.column_stack([np.interp(t, demo.t, a) for a in demonstrated.T])
    at_phase /= np.linalg.norm(at_phase, axis=1, keepdims=True)
    assert _angle_deg(executed, at_phase).max() < AXIS_TOLERANCE_DEG
    assert _angle_deg(executed[-1], pointing.DOWN) == pytest.approx(20.0, abs=1.0)


def _synthetic(path: np.ndarray, tilt: tuple[float, float], label: str) -> Demonstration:
    """A demonstration at 50 Hz whose nozzle tilts progressively to ``tilt`` (no simulation)."""
    op = VirtualOperator(path, mean_speed=45.0, tilt_rad=tilt)
    t = np.arange(0.0, op.duration + 1e-9, 0.02)
    axes = op.intended_axis(t)
    # the nozzle frame whose third axis is ``axes``: the swing times a half turn about x
    # (which takes the frame's third axis straight down), turned about the nozzle by a wobble
    twist = quaternion.exp(np.c_[0 * t, 0 * t, 0.3 * np.sin(t)])
    frame = quaternion.multiply(quaternion.multiply(pointing.swing(axes), [0, 1.0, 0, 0]), twist)
    return Demonstration(t=t, position=op.intended(t), label=label, orientation=frame)


def test_pointing_is_the_nozzle_axis_without_the_turn_about_it():
    rng = np.random.default_rng(0)
    frames = quaternion.exp(rng.normal(size=(50, 3)))
    s = pointing.pointing(frames)
    np.testing.assert_allclose(pointing.axis_of(s), pointing.rotate(frames, [0, 0, 1]), atol=1e-12)
    # no turn about the vertical: the rotation axis of s lies in the horizontal plane
    np.testing.assert_allclose(s[:, 3], 0.0, atol=1e-12)
    np.testing.assert_allclose(pointing.tilt(pointing.swing(np.tile(pointing.DOWN, (2, 1)))), 0)


def test_re_teaching_the_head_of_a_pose_model_inserts_its_tilt_too():
    one, two = figurine("figurine_one"), figurine("figurine_two")
    demo = _synthetic(one.path_3d(), (np.radians(15.0), 0.0), "figurine_one")
    controller = LAPController(SimulatedIiwa())
    model = controller.learn(demo)
    assert isinstance(model, dmpplus.CartesianDMPPlus)
    # the new head starts and ends pointing as the model does at the necks, and tilts by a
    # further 20 degrees about y in between
    path = _synthetic(two.path_3d("head"), (0.0, 0.0), "figurine_two/head")
    t_start, t_end, _ = locate(model, path)
    a, b = model.rollout(t=[0.0, t_start, t_end])[1:, 3:]  # a rollout starts at t[0]
    u = (path.t / path.t[-1])[:, None]
    between = quaternion.multiply(
        quaternion.exp(u * quaternion.log(quaternion.multiply(b, quaternion.conjugate(a)))), a
    )
    bump = quaternion.exp(0.5 * np.c_[0 * u, np.radians(20.0) * np.sin(np.pi * u), 0 * u])
    wanted = quaternion.multiply(bump, between)
    head = Demonstration(
        t=path.t,
        position=path.position,
        label=path.label,
        orientation=quaternion.multiply(wanted, [0.0, 1.0, 0.0, 0.0]),
    )
    adapted = controller.adapt(model, head)
    assert isinstance(adapted, dmpplus.CartesianDMPPlus)
    assert len(adapted.relearned_kernels_) < adapted.n_kernels_ - model.n_kernels_ // 2
    # where the head was inserted, the adapted model points the nozzle as the new head did
    times = np.r_[0.0, t_start + head.t]
    reproduced = nozzle_axes(adapted, t=times)[1:]
    assert _angle_deg(reproduced, pointing.axis_of(wanted)).max() < 1.0
    # the path too, but for the blends onto the old path at the necks (locate found them
    # within a sample, a millimetre or so)
    np.testing.assert_allclose(tool_path(adapted, t=times)[1:], head.position, atol=2.0)
