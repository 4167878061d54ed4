"""A stopped execution resumed from its phase: the rest of the path, no glue laid twice."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.messages import TaskParameters
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.execution import first_sample
from apprentice.robot.figurines import figurine
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator
from apprentice.skills import RecordedDemonstrationController

PARAMS = TaskParameters(
    figurine="figurine_one", part="head", speed_mm_s=60.0, glue_type="continuous"
)


@pytest.fixture(scope="module")
def model():
    op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
    t = [0.02 * k for k in range(int(op.duration / 0.02) + 1)]
    return LAPController(SimulatedIiwa()).learn(
        Demonstration(t=t, position=op.intended(t)), phi=0.05
    )


def test_the_phase_of_a_sample_and_back():
    for n in (2, 7, 205):
        for k in range(n - 1):
            assert first_sample(k / (n - 1), n) == k
    with pytest.raises(ValueError, match="start_phase"):
        first_sample(1.0, 10)


def test_the_sample_at_a_phase_does_not_depend_on_the_speed(model):
    controller = LAPController(SimulatedIiwa())
    slow, _ = controller.plan(model, 30.0)
    fast, _ = controller.plan(model, 60.0)
    for s in (0.25, 0.5, 0.75):  # the same point of the path, whatever the speed
        a, b = slow[first_sample(s, len(slow))], fast[first_sample(s, len(fast))]
        assert np.linalg.norm(a - b) < 2.0


@pytest.mark.slow
def test_resuming_lays_the_rest_of_the_bead_only(model):
    controller = LAPController(SimulatedIiwa())
    whole = controller.produce(model, PARAMS)
    cycles = [0]
    publish = controller._publish

    def stop_half_way(state, executing, heartbeat=None):
        cycles[0] += executing
        if cycles[0] == 150:
            controller.stop("test")
        publish(state, executing, heartbeat)

    controller.loop.on_state = stop_half_way
    first = controller.produce(model, PARAMS)
    controller.loop.on_state = publish
    assert not first.completed and 0.2 < first.phase_end < 0.9
    rest = controller.produce(model, PARAMS, start_phase=first.phase_end)
    assert rest.completed and rest.phase_start == pytest.approx(first.phase_end)
    # the resumed plan is the whole plan from where the first one stopped
    k = first.first_sample + len(first.executed)
    assert np.allclose(rest.planned, whole.planned[k:])
    # together they lay the glue of one execution, not more
    laid = first.glue_used_ml + rest.glue_used_ml
    assert laid == pytest.approx(whole.glue_used_ml, rel=0.05)


def test_a_playback_resumes_where_it_stopped(model):
    playback = RecordedDemonstrationController()
    whole = playback.produce(model, PARAMS)
    rest = playback.produce(model, PARAMS, start_phase=0.5)
    summary = rest.summary()
    assert rest.completed and summary["phase_start"] == pytest.approx(0.5, abs=0.01)
    assert summary["samples"] + first_sample(0.5, whole.played) == whole.played
