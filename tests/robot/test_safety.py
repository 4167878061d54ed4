"""The per-cycle checks: NaN and inf are faults, a stale state is, and a stalled loop is seen."""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from apprentice.bus import Bus
from apprentice.messages import RobotState, TaskParameters, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import figurine
from apprentice.robot.interface import JointState
from apprentice.robot.safety import SafetyLimits
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator
from apprentice.robot.unit import RobotUnit
from apprentice.watchdog import Watchdog


@pytest.fixture(scope="module")
def arm() -> SimulatedIiwa:
    return SimulatedIiwa()


@pytest.fixture(scope="module")
def rest(arm) -> JointState:
    return arm.read_state()


def _later(state: JointState, **changes) -> JointState:
    return replace(state, stamp=state.stamp + 0.02, **changes)


def test_a_resting_arm_passes(arm, rest):
    assert SafetyLimits.for_robot(arm).check(_later(rest), rest) is None


@given(
    field=st.sampled_from(["q", "qd", "tau", "tool_position"]),
    index=st.integers(0, 2),
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_a_value_that_is_not_finite_is_a_fault_in_any_field(arm, rest, field, index, value):
    array = np.array(getattr(rest, field), dtype=float)
    array[index] = value
    fault = SafetyLimits.for_robot(arm).check(_later(rest, **{field: array}), rest)
    assert fault is not None and fault.kind == "invalid_state" and field in fault.message


@pytest.mark.parametrize(
    ("changes", "kind"),
    [
        ({"q": np.array([0, 0, 0, 2.2, 0, 0, 0.0])}, "joint_limit"),
        ({"tau": np.full(7, 1000.0)}, "torque_limit"),
        ({"q": np.zeros(6)}, "invalid_state"),
    ],
)
def test_each_limit(arm, rest, changes, kind):
    assert SafetyLimits.for_robot(arm).check(_later(rest, **changes), rest).kind == kind


def test_a_state_whose_time_does_not_advance_is_stale(arm, rest):
    assert SafetyLimits.for_robot(arm).check(replace(rest), rest).kind == "stale_state"


def test_a_tip_below_the_table_is_out_of_the_workspace(arm, rest):
    tip = rest.tool_position.copy()
    tip[2] = -10.0
    fault = SafetyLimits.for_robot(arm).check(_later(rest, tool_position=tip))
    assert fault.kind == "workspace"


class StallingArm(SimulatedIiwa):
    """The simulated arm whose driver blocks once for ``stall_s`` inside a cycle."""

    def __init__(self, stall_at: int, stall_s: float):
        super().__init__()
        self.stall_at, self.stall_s, self.cycles = stall_at, stall_s, 0

    def wait_cycle(self) -> JointState:
        self.cycles += 1
        if self.cycles == self.stall_at:
            time.sleep(self.stall_s)
        return super().wait_cycle()


def test_a_stalled_loop_is_seen_by_its_heartbeat_and_the_arm_is_stopped():
    async def scenario():
        sim = StallingArm(stall_at=60, stall_s=0.6)
        controller = LAPController(sim)
        op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
        t = [0.02 * k for k in range(int(op.duration / 0.02) + 1)]
        model = controller.learn(Demonstration(t=t, position=op.intended(t)), phi=0.05)
        params = TaskParameters(
            figurine="figurine_one", part="head", speed_mm_s=60.0, glue_type="continuous"
        )
        async with Bus() as bus:
            states: list[RobotState] = []
            bus.subscribe(topics.ROBOT_STATE, states.append, inline=True)
            robot, watchdog = RobotUnit(bus, controller), Watchdog(bus)
            await robot.start()
            await watchdog.start()
            result = await asyncio.to_thread(controller.produce, model, params)
            await watchdog.stop()
            await robot.stop()
        return result, watchdog, states

    result, watchdog, states = asyncio.run(scenario())
    assert [a.kind for a in watchdog.alarms][:1] == ["heartbeat"]
    assert not result.completed and result.fault.kind == "stop_request"
    # during the stall the stream went on with fresh stamps but the loop's old heartbeat
    assert max(s.stamp - s.heartbeat for s in states) > 0.1
