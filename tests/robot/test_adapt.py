"""Adapt: a new head is located on the learned path and inserted, re-learning only around it."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.evaluation import combined_demonstration, insertion_vs_batch
from apprentice.robot.figurines import figurine
from apprentice.robot.locate import locate
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator, distance_to_polyline

PHI = 0.05


def _record(
    path: np.ndarray, strokes=(), seed=0, label=""
) -> tuple[Demonstration, VirtualOperator]:
    op = VirtualOperator(path, strokes=strokes, mean_speed=45.0, seed=seed)
    t = np.arange(0.0, op.duration + 1e-9, 0.02)
    noisy = op.intended(t) + op.tremor(t)
    return Demonstration(t=t, position=noisy, label=label), op


@pytest.fixture(scope="module")
def taught():
    one = figurine("figurine_one")
    strokes = tuple(seg.s_stop for seg in one.segments[:-1])
    demo, op = _record(one.path_3d(), strokes, seed=1, label="figurine_one")
    head, _ = _record(figurine("figurine_two").path_3d("head"), seed=2, label="figurine_two/head")
    controller = LAPController(SimulatedIiwa(), phi=PHI)
    model = controller.learn(demo, phi=PHI)
    adapted = controller.adapt(model, head)
    neck_times = op._t_bounds[1:3]
    return demo, head, model, adapted, neck_times


def test_locate_finds_the_necks(taught):
    _, head, model, _, neck_times = taught
    t_start, t_end, gap = locate(model, head)
    np.testing.assert_allclose([t_start, t_end], neck_times, atol=0.5)  # the hand is slow there
    path, t = model.rollout(), model.default_times()
    neck = figurine("figurine_one").path_3d("head")[[0, -1]]
    reached = path[np.searchsorted(t, [t_start, t_end])]
    assert np.linalg.norm(reached - neck, axis=1).max() < 1.0
    assert gap < 1.0
    far = Demonstration(t=head.t, position=head.position + [0.0, 0.0, 40.0], label="off")
    with pytest.raises(ValueError, match="does not start and end on the learned path"):
        locate(model, far)


def test_adapt_relearns_only_around_the_junctions(taught):
    _, head, model, adapted, _ = taught
    t_start, t_end, _ = locate(model, head)
    dt = model.dt_
    x_a = 1 - round(t_start / dt) * dt / model.duration_
    x_b = 1 - round(t_end / dt) * dt / model.duration_
    kept = int((model.centers_ >= x_a).sum() + (model.centers_ <= x_b).sum())
    n_new = adapted.n_kernels_ - kept
    relearned = np.asarray(adapted.relearned_kernels_)
    old_relearned = len(relearned) - n_new
    assert n_new > 0
    assert 0 < old_relearned <= 8  # a constant few at the two junctions
    assert old_relearned < 0.1 * kept
    # and the untouched stretches reproduce as before
    before, after = model.rollout(), adapted.rollout()
    k_a, k_b = round(t_start / dt), round(t_end / dt)
    assert np.abs(before[:k_a] - after[:k_a]).max() < 0.2
    tail = len(before) - k_b - 1
    assert np.abs(before[k_b + 1 :] - after[-tail:]).max() < 0.2


def test_adapted_model_draws_the_new_head(taught):
    *_, adapted, _ = taught
    path = adapted.rollout()
    rabbit = figurine("figurine_two").path_3d()
    assert distance_to_polyline(path[::5], rabbit).max() < 2.0
    ear_tip = figurine("figurine_two").points[:, 1].max()
    assert path[:, 1].max() == pytest.approx(ear_tip, abs=1.5)  # the long ears are there


def test_insertion_is_as_good_as_batch(taught):
    demo, head, model, _, _ = taught
    comparison = insertion_vs_batch(model, demo, head, phi=PHI)
    assert comparison.mse_batch < PHI
    assert comparison.mse_inserted < 1.5 * PHI
    assert comparison.reference.n_samples == comparison.inserted.n_samples_


def test_combined_demonstration_checks_the_step(taught):
    demo, head, *_ = taught
    slow = Demonstration(t=head.t * 2, position=head.position)
    with pytest.raises(ValueError, match="sampling steps differ"):
        combined_demonstration(demo, 1.0, 2.0, slow)
