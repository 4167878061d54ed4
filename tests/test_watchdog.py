"""The watchdog: each fault injected into RobotState messages on a real bus."""

from __future__ import annotations

import asyncio
import logging
import math
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from apprentice.bus import Bus, Priority
from apprentice.messages import RobotState, StopRequest, StopResponse, services, topics
from apprentice.watchdog import (
    IIWA14_JOINT_LIMITS,
    IIWA14_VELOCITY_LIMITS,
    RobotLink,
    Watchdog,
    WatchdogConfig,
)

URDF = Path(__file__).resolve().parents[1] / "data" / "kuka_iiwa" / "model.urdf"


def healthy(**kw) -> RobotState:
    base = dict(
        stamp=10.0,
        heartbeat=9.99,
        joint_positions=(0.1, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0),
        joint_velocities=(0.1,) * 7,
        glue_level_ml=8.0,
        executing=True,
    )
    base.update(kw)
    return RobotState(**base)


FAULTS = {
    "safety_break": healthy(safety_break=True),
    "heartbeat": healthy(heartbeat=9.5),
    "joint_limit": healthy(joint_positions=(0.1, 2.2, 0.0, -1.2, 0.0, 0.8, 0.0)),
    "velocity_limit": healthy(joint_velocities=(0.1, 0.1, 0.1, 0.1, 0.1, 0.1, -3.0)),
    "glue_supply": healthy(glue_level_ml=0.2),
    "malformed_state": healthy(joint_positions=(0.0,) * 6),
    "invalid_state": healthy(joint_velocities=(0.1, 0.1, math.nan, 0.1, 0.1, 0.1, 0.1)),
}

NOT_FINITE = {
    "nan position": healthy(joint_positions=(0.1, math.nan, 0.0, -1.2, 0.0, 0.8, 0.0)),
    "inf velocity": healthy(joint_velocities=(math.inf,) * 7),
    "nan tool": healthy(tool_position=(0.1, math.nan, 0.2)),
    "nan heartbeat": healthy(heartbeat=math.nan),
    "inf stamp": healthy(stamp=math.inf),
}


@pytest.mark.parametrize("name", sorted(NOT_FINITE))
def test_a_value_that_is_not_a_finite_number_is_a_fault(name):
    (alarm,) = Watchdog(Bus()).check(NOT_FINITE[name])
    assert alarm.kind == "invalid_state" and "not a finite number" in alarm.message


class Harness:
    """A bus with a watchdog, a synchronous robot stop service and an alarm inbox."""

    def __init__(self, bus: Bus, clock=None):
        self.bus = bus
        self.stops: list[StopRequest] = []
        self.now = 0.0
        self.watchdog = Watchdog(bus, WatchdogConfig(), clock=clock or (lambda: self.now))

    async def __aenter__(self):
        self.bus.advertise(services.ROBOT_STOP, self._stop)
        self.alarms = self.bus.subscribe({topics.ALARM: Priority.NORMAL})
        await self.watchdog.start()
        return self

    async def __aexit__(self, *exc):
        await self.watchdog.stop()

    def _stop(self, request: StopRequest) -> StopResponse:
        self.stops.append(request)
        return StopResponse(stopped=True)


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 5))


def test_healthy_state_raises_nothing():
    wd = Watchdog(Bus())
    assert wd.check(healthy()) == []


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_each_fault_alarms_and_stops_within_the_publish_call(kind):
    async def main():
        async with Bus() as bus, Harness(bus) as h:
            bus.publish(topics.ROBOT_STATE, FAULTS[kind])
            # the stop service ran inside publish(): within the same control cycle
            assert len(h.stops) == 1 and h.stops[0].source == "watchdog"
            alarm = (await h.alarms.get()).message
            return alarm, h.stops[0], h.alarms.pending

    alarm, stop, pending = run(main())
    assert alarm.kind == kind and alarm.urgent and alarm.source == "watchdog"
    assert alarm.message in stop.reason
    assert pending == 0


def test_alarm_details_name_the_joint_and_limit():
    wd = Watchdog(Bus())
    (a,) = wd.check(FAULTS["joint_limit"])
    assert a.details["joint"] == 1 and a.details["upper"] == pytest.approx(math.radians(120))
    assert a.message.startswith("Joint 2 is at 126.1 degrees")
    (v,) = wd.check(FAULTS["velocity_limit"])
    assert v.details == {"joint": 6, "value": -3.0, "limit": pytest.approx(math.radians(135))}


def test_several_faults_at_once_one_stop():
    state = healthy(safety_break=True, glue_level_ml=0.0)

    async def main():
        async with Bus() as bus, Harness(bus) as h:
            bus.publish(topics.ROBOT_STATE, state)
            return sorted(d.message.kind for d in [h.alarms.get_nowait() for _ in range(2)]), h

    kinds, h = run(main())
    assert kinds == ["glue_supply", "safety_break"] and len(h.stops) == 1


def test_persistent_fault_is_latched_and_rearmed_when_cleared():
    async def main():
        async with Bus() as bus, Harness(bus) as h:
            for _ in range(50):  # one second of a stuck safety break at 50 Hz
                bus.publish(topics.ROBOT_STATE, FAULTS["safety_break"])
            assert len(h.stops) == 1 and h.alarms.pending == 1
            bus.publish(topics.ROBOT_STATE, healthy())  # cleared
            bus.publish(topics.ROBOT_STATE, FAULTS["safety_break"])  # and again
            return len(h.stops), h.alarms.pending

    assert run(main()) == (2, 2)


def test_no_state_for_too_long_is_a_heartbeat_fault():
    async def main():
        async with Bus() as bus, Harness(bus) as h:
            assert h.watchdog.check_liveness() is None  # nothing before the first state
            bus.publish(topics.ROBOT_STATE, healthy())
            h.now = 0.05
            assert h.watchdog.check_liveness() is None
            h.now = 0.2
            async with asyncio.timeout(10):  # the watchdog's own timer notices
                alarm = (await h.alarms.get()).message
            assert h.watchdog.check_liveness() is None  # latched
            return alarm, len(h.stops)

    alarm, stops = run(main())
    assert alarm.kind == "heartbeat" and alarm.details["gap_s"] == pytest.approx(0.2)
    assert stops == 1


def test_real_clock_detects_a_silent_robot():
    async def main():
        async with Bus() as bus:
            h = Harness(bus)
            h.watchdog = Watchdog(bus, WatchdogConfig(heartbeat_timeout_s=0.05, period_s=0.01))
            async with h:
                bus.publish(topics.ROBOT_STATE, healthy())
                delivery = await asyncio.wait_for(h.alarms.get(), 1.0)
                return delivery.message.kind

    assert run(main()) == "heartbeat"


def test_a_busy_loop_makes_the_liveness_check_late_and_it_says_so(caplog):
    async def main():
        config = WatchdogConfig(heartbeat_timeout_s=0.05, period_s=0.01)
        async with Bus() as bus:
            watchdog = Watchdog(bus, config)
            await watchdog.start()
            await asyncio.sleep(0.02)  # let the timer tick on time first
            on_time = watchdog.late_checks
            time.sleep(0.2)  # the loop is blocked: no check can run (what is being tested)
            await asyncio.sleep(0.02)
            await watchdog.stop()
            return on_time, watchdog.late_checks, watchdog.max_check_delay_s, watchdog.alarms

    with caplog.at_level(logging.DEBUG, logger="apprentice.unit.watchdog"):
        on_time, late, delay, alarms = run(main())
    assert late > on_time and delay >= 0.15 and not alarms  # late, and no alarm without a state
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert any("ran" in r.getMessage() and "late" in r.getMessage() for r in warnings)


def test_missing_stop_service_is_logged_not_fatal(caplog):
    async def main():
        async with Bus() as bus:
            wd = Watchdog(bus)
            async with wd:
                bus.publish(topics.ROBOT_STATE, FAULTS["safety_break"])
                bus.publish(topics.ROBOT_STATE, healthy())
                return wd.alarms

    alarms = run(main())
    assert [a.kind for a in alarms] == ["safety_break"]
    assert "no unit serves 'robot/stop'" in caplog.text


def test_async_stop_service_is_awaited():
    async def main():
        stopped = asyncio.Event()

        async def stop(req):
            stopped.set()
            return StopResponse(stopped=True)

        async with Bus() as bus:
            bus.advertise(services.ROBOT_STOP, stop)
            async with Watchdog(bus):
                bus.publish(topics.ROBOT_STATE, FAULTS["glue_supply"])
                await asyncio.wait_for(stopped.wait(), 1)
                return True

    assert run(main())


def test_config_is_validated():
    with pytest.raises(ValueError, match="heartbeat_timeout_s"):
        WatchdogConfig(heartbeat_timeout_s=0)
    with pytest.raises(ValueError, match="velocity_limits"):
        WatchdogConfig(velocity_limits=(1.0,))
    with pytest.raises(ValueError, match=r"joint_limits\[0\]"):
        WatchdogConfig(joint_limits=((1.0, -1.0),), velocity_limits=(1.0,))


def test_margin_alarms_before_the_hard_limit():
    wd = Watchdog(Bus(), WatchdogConfig(joint_margin_rad=math.radians(10)))
    near = healthy(joint_positions=(0.1, math.radians(115), 0.0, -1.2, 0.0, 0.8, 0.0))
    assert [a.kind for a in wd.check(near)] == ["joint_limit"]
    assert Watchdog(Bus()).check(near) == []


def test_default_joint_limits_match_the_shipped_urdf():
    joints = [j for j in ET.parse(URDF).getroot().iter("joint") if j.get("type") == "revolute"]
    assert len(joints) == len(IIWA14_JOINT_LIMITS) == len(IIWA14_VELOCITY_LIMITS) == 7
    for joint, (lo, hi) in zip(joints, IIWA14_JOINT_LIMITS, strict=True):
        limit = joint.find("limit")
        assert float(limit.get("lower")) == pytest.approx(lo, abs=1e-6)
        assert float(limit.get("upper")) == pytest.approx(hi, abs=1e-6)


def test_the_robot_link_alarms_once_when_states_stop_and_says_when_they_are_back():
    async def main():
        now = [0.0]
        async with Bus() as bus:
            alarms = bus.subscribe(topics.ALARM)
            prompts = bus.subscribe(topics.PROMPT)
            link = RobotLink(bus, timeout_s=0.3, period_s=10.0, clock=lambda: now[0])
            async with link:
                assert link.check() is None  # nothing is expected before the first state
                bus.publish(topics.ROBOT_STATE, healthy())
                now[0] = 0.29
                assert link.check() is None and link.connected
                now[0] = 0.31
                alarm = link.check()
                now[0] = 5.0
                assert link.check() is None  # reported once, not at every check
                bus.publish(topics.ROBOT_STATE, healthy())
                return alarm, (await alarms.get()).message, (await prompts.get()).message, link

    alarm, published, prompt, link = asyncio.run(asyncio.wait_for(main(), 5))
    assert alarm.kind == "robot_lost" and alarm.urgent and published == alarm
    assert alarm.details["silence_s"] == pytest.approx(0.31)
    assert "connected again" in prompt.text and link.connected and link.losses == 1
