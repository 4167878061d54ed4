"""The kinaesthetic demonstration source the skill server records from."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.robot.controller import LAPController, RobotFault
from apprentice.robot.figurines import figurine
from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.skills import DemonstrationSource


@pytest.fixture(scope="module")
def sim():
    return SimulatedIiwa()


def test_records_a_head_through_the_controller(sim):
    states = []
    controller = LAPController(sim, publish=states.append)
    source = KinaestheticDemonstrations(controller, heads_from={"figurine_one": "figurine_two"})
    assert isinstance(source, DemonstrationSource)
    demo = source.record("figurine_one/head")
    assert demo.label == "figurine_one/head"
    assert demo.sample_rate == pytest.approx(50.0)
    rabbit_head = figurine("figurine_two").path_3d("head")
    assert demo.path_length == pytest.approx(
        figurine("figurine_two").segment("head").length, rel=0.05
    )
    np.testing.assert_allclose(demo.position[0], rabbit_head[0], atol=2.0)
    assert len(states) >= demo.n_samples  # every cycle published
    assert not any(s.executing for s in states)
    assert controller.status().state == "idle"
    assert source.recorded == [demo]


def test_outline_operator_pauses_at_the_necks():
    source = KinaestheticDemonstrations(LAPController(SimulatedIiwa()))
    op = source.operator_for("figurine_two")
    heads = figurine("figurine_two").segment("head")
    assert list(op._bounds[1:-1]) == pytest.approx([heads.s_start, heads.s_stop])


@pytest.mark.parametrize("label", ["figurine_three", "figurine_one/tail", "figurine_one/body"])
def test_unknown_labels(label):
    source = KinaestheticDemonstrations(LAPController(SimulatedIiwa()))
    with pytest.raises(KeyError, match="cannot demonstrate"):
        source.record(label)


def test_a_stop_ends_the_session(sim):
    sim.reset(sim.read_state().q)
    count = [0]

    def publish(state):
        count[0] += 1
        if count[0] == 30:
            controller.stop("operator let go")

    controller = LAPController(sim, publish=publish)
    with pytest.raises(RobotFault, match="operator let go"):
        KinaestheticDemonstrations(controller).record("figurine_one/head")
    assert controller.status().state == "stopped"
    assert sim.mode == "position" and sim.external_wrench is None
