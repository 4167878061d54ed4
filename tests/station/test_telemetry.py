"""The re-learned stretch the workpiece view marks after a re-teach."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

import dmpplus
from apprentice.bus import Bus
from apprentice.messages import RobotState, TaskParameters
from apprentice.robot.kinematics import Kinematics
from apprentice.robot.model import build_model
from apprentice.robot.teaching import distance_to_polyline
from apprentice.skills import RecordedDemonstrationController, RecordedDemonstrations
from apprentice.station.telemetry import Telemetry, path_points


def test_the_marked_stretch_is_where_the_new_path_left_the_old_one():
    demos = RecordedDemonstrations.synthetic(heads_from={"figurine_one": "figurine_two"})
    bear = demos.record("figurine_one")
    partial = demos.record("figurine_one/head")  # the rabbit's longer ears
    controller = RecordedDemonstrationController()
    old = controller.learn(bear, phi=0.05)
    new = controller.adapt(old, partial)
    previous, path = old.rollout(), new.rollout()
    a, b = Telemetry._relearned_span(previous, new, partial)
    assert 0 < a < b <= len(path)
    # outside the stretch the new path runs along the old one ...
    outside = np.concatenate([path[: max(a - 5, 0)], path[b + 5 :]])
    assert distance_to_polyline(outside, previous).max() < 1.0
    # ... inside it, it is the new head, far from the old one in places
    assert distance_to_polyline(path[a:b], previous).max() > 5.0
    assert np.linalg.norm(path[a] - partial.position[0]) < 10.0
    assert np.linalg.norm(path[b - 1] - partial.position[-1]) < 10.0
    assert isinstance(new, dmpplus.DMPPlus)


def test_paths_are_thinned_and_keep_their_ends():
    path = np.column_stack([np.linspace(0, 100, 1001), np.zeros(1001), np.zeros(1001)])
    points = path_points(path, limit=100)
    assert len(points) <= 102
    assert points[0] == (0.0, 0.0) and points[-1] == (100.0, 0.0)


def _state(kin, tip_mm, k: int, executing: bool, valve: bool, level: float) -> RobotState:
    return RobotState(
        stamp=0.02 * k,
        heartbeat=0.02 * k,
        joint_positions=(0.0,) * 7,
        joint_velocities=(0.0,) * 7,
        tool_position=tuple(float(v) for v in kin.to_base(tip_mm)),
        glue_level_ml=level,
        executing=executing,
        valve_open=valve,
    )


def test_the_live_bead_is_where_the_valve_was_open_and_its_glue_is_counted_once():
    kin = Kinematics(build_model())
    telemetry = Telemetry(
        Bus(), kin, params=lambda: TaskParameters(glue_type="continuous"), partials=list
    )
    # at gluing height all along, the valve open only on x in [20, 60] mm
    xs = np.arange(0.0, 81.0, 1.0)
    for k, x in enumerate(xs):
        valve = 20.0 <= x <= 60.0
        telemetry._on_state(_state(kin, [x, 0.0, 5.0], k, True, valve, 100.0))
    glue = telemetry.glue()
    assert glue is not None and len(glue.beads) == 1
    bead = glue.beads[0]
    assert bead[0][0] == pytest.approx(20.0, abs=1e-6)
    assert bead[-1][0] == pytest.approx(60.0, abs=1e-6)
    live = telemetry.glue_used_ml()
    assert live == pytest.approx(glue.volume_ml) and live > 0
    # the execution ends and the cartridge shows what it laid: counted once, not twice
    k = len(xs)
    telemetry._on_state(_state(kin, [80.0, 0.0, 5.0], k, False, False, 100.0 - live))
    assert telemetry.glue_used_ml() == pytest.approx(live)
    assert telemetry.glue() is glue  # the last bead stays on the workpiece
    # the next execution starts a fresh bead
    telemetry._on_state(_state(kin, [0.0, 0.0, 5.0], k + 1, True, True, 100.0 - live))
    telemetry._on_state(_state(kin, [5.0, 0.0, 5.0], k + 2, True, True, 100.0 - live))
    fresh = telemetry.glue()
    assert fresh is not None and fresh.beads[0][-1][0] == pytest.approx(5.0, abs=1e-6)


def test_the_telemetry_says_whether_the_tool_lays_glue():
    # the page draws the tool's path as glue only where the valve is open: the approach to the
    # path's start was drawn as glue before
    kin = Kinematics(build_model())

    async def main():
        async with Bus() as bus:
            telemetry = Telemetry(bus, kin, params=TaskParameters, partials=list)
            said = []
            for k, (x, valve) in enumerate([(-40.0, False), (0.0, True), (30.0, True)]):
                telemetry._on_state(_state(kin, [x, 0.0, 5.0], k, True, valve, 100.0))
                message = telemetry.publish_once()
                assert message is not None
                said.append(message.valve_open)
            return said

    assert asyncio.run(main()) == [False, True, True]
