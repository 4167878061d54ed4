"""Teaching by hand from the station: a hand force on the compliant simulated arm at 50 Hz, and
what the arm did -- not the pointer's path -- is the demonstration."""

from __future__ import annotations

import asyncio
import threading

import numpy as np
import pytest

from apprentice.bus import Bus
from apprentice.robot.controller import LAPController
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.station.hand import HandGuiding
from apprentice.station.messages import HAND, HandTarget


def _guide(teaching=lambda: True, drag=True):
    """Drag the glue head 40 mm along x in 1.5 s (pointer targets at 60 Hz), then record."""
    controller = LAPController(SimulatedIiwa(time_scale=1.0))
    start = controller.robot.read_state().tool_position

    async def main():
        async with Bus() as bus:
            hand = HandGuiding(bus, controller, teaching=teaching)
            async with hand:
                targets = []
                if drag:
                    for s in np.linspace(0.0, 1.0, 90):
                        target = (start[0] + 40 * s, start[1])
                        targets.append(target)
                        bus.publish(HAND, HandTarget(x_mm=target[0], y_mm=target[1]))
                        await asyncio.sleep(1 / 60)
                    await asyncio.sleep(0.5)
                    bus.publish(HAND, HandTarget(x_mm=0, y_mm=0, active=False))
                    await asyncio.sleep(0.1)
                guiding = hand.guiding
                demo = await asyncio.to_thread(hand.record, "figurine_one")
                return demo, np.array(targets), guiding, hand

    return controller, asyncio.run(main())


@pytest.mark.slow
def test_the_recording_is_what_the_arm_did():
    controller, (demo, targets, guiding, hand) = _guide()
    assert guiding
    assert np.allclose(np.diff(demo.t), 0.02)  # one sample per control cycle
    assert 2.0 / 0.02 * 0.7 < demo.n_samples < 2.0 / 0.02 * 1.4  # ~2 s held
    # the recording is the forward kinematics of the measured joints ...
    assert np.allclose(demo.position, controller.kinematics.forward_path(demo.joints), atol=1e-9)
    # ... of an arm that followed the hand to its last target, but not the pointer's path
    assert demo.position[-1, 0] == pytest.approx(targets[-1, 0], abs=3.0)
    assert abs(demo.position[0, 0] - targets[0, 0]) < 3.0
    assert demo.position[:, 2].min() > 0.0  # never through the workpiece
    assert hand.recorded == [demo]
    assert controller.status().state == "idle"


def test_no_drag_is_no_demonstration():
    with pytest.raises(KeyError, match="not guided my glue head"):
        _guide(drag=False)


@pytest.mark.slow
def test_the_arm_is_not_taken_outside_teaching_mode():
    with pytest.raises(KeyError):
        _guide(teaching=lambda: False)


def test_a_stop_ends_the_guiding_and_is_reported():
    controller = LAPController(SimulatedIiwa(time_scale=1.0))

    async def main():
        async with Bus() as bus:
            hand = HandGuiding(bus, controller, teaching=lambda: True)
            async with hand:
                bus.publish(HAND, HandTarget(x_mm=0, y_mm=0))
                await asyncio.sleep(0.3)
                threading.Timer(0.0, controller.stop, args=("test",)).start()
                await asyncio.sleep(0.2)
                return await asyncio.to_thread(_record_error, hand)

    error = asyncio.run(main())
    assert "Stopped" in error
    assert controller.status().state == "stopped"


def _record_error(hand) -> str:
    try:
        hand.record("figurine_one")
    except Exception as exc:
        return str(exc)
    return ""


def test_pointer_targets_off_the_table_are_refused():
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        HandTarget(x_mm=1e4, y_mm=0)


@pytest.mark.slow
def test_leaving_teaching_mode_drops_the_guided_movement():
    controller = LAPController(SimulatedIiwa(time_scale=1.0))
    mode = {"teaching": True}

    async def main():
        async with Bus() as bus:
            hand = HandGuiding(bus, controller, teaching=lambda: mode["teaching"])
            async with hand:
                tip = controller.robot.read_state().tool_position
                for k in range(30):
                    bus.publish(HAND, HandTarget(x_mm=tip[0] + k, y_mm=tip[1]))
                    await asyncio.sleep(0.02)
                mode["teaching"] = False  # the operator cancelled teaching
                await asyncio.sleep(0.3)
                guiding = hand.guiding
                mode["teaching"] = True  # and starts again, without guiding this time
                return guiding, await asyncio.to_thread(_record_error, hand)

    guiding, error = asyncio.run(main())
    assert not guiding
    assert "not guided my glue head" in error
    assert controller.robot.mode == "position"
