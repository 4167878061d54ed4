"""Fault injection during a real-time 50 Hz execution on the MuJoCo arm: is every fault stopped?

Run: ``.venv/bin/python benchmarks/bench_faults.py [--runs 3]``. The cell is the one the dialogue
drives: an :class:`~apprentice.robot.controller.LAPController` on a
:class:`~apprentice.robot.simulation.SimulatedIiwa` paced in real time (``time_scale=1``), put on
a bus by :class:`~apprentice.robot.unit.RobotUnit` with the system's
:class:`~apprentice.watchdog.Watchdog` listening, and ``produce`` running in a worker thread as
the skill server runs it. The execution glues the bear's head at 60 mm/s; 0.8 s into the gluing
one fault is injected (the arm's *measurement* is corrupted, or the loop stalls, or the state
stream falls silent, or the safety circuit opens, or the glue runs low) and stays until the end.

For each fault and run it records, on the wall clock: when the fault was injected, when it was
first detected (the per-cycle :class:`~apprentice.robot.safety.SafetyLimits` of the control loop,
or a watchdog alarm), when the arm was held, and how many joint targets were sent to the arm
after the detection. A fault counts as *stopped within one cycle* when at most one target went
out after its detection; it is *missed* when it was not detected, or the arm was not held, by
the end of the execution. Three clean runs first check that nothing is detected without a fault.

A stall shows how the heartbeat works: the loop is frozen inside its exchange with the arm, the
unit's state stream keeps publishing with the loop's old heartbeat, the watchdog's lag check
fires after ``heartbeat_timeout_s`` (0.1 s) and requests the stop, and the loop holds the arm at
its first check after it wakes, without sending another target (a frozen position-controlled
arm keeps its last target; its "detection to hold" time is the rest of the stall).
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import math
import statistics
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from apprentice.bus import Bus
from apprentice.messages import Alarm, TaskParameters, topics
from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import figurine
from apprentice.robot.interface import JointState
from apprentice.robot.kinematics import REST_POSTURE
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.teaching import VirtualOperator
from apprentice.robot.unit import RobotUnit
from apprentice.watchdog import Watchdog

INJECT_AFTER_S = 0.8
PARAMS = TaskParameters(figurine="figurine_one", part="head", speed_mm_s=60.0, glue_type="point",
                        point_spacing_mm=8.0)  # fmt: skip


def _set(field_name: str, index: int | None, value: float) -> Callable[[JointState], JointState]:
    def corrupt(state: JointState) -> JointState:
        array = np.array(getattr(state, field_name), dtype=float)
        if index is None:
            array[:] = value
        else:
            array[index] = value
        return replace(state, **{field_name: array})

    return corrupt


def _shift_tool(offset_mm: tuple[float, float, float]) -> Callable[[JointState], JointState]:
    return lambda s: replace(s, tool_position=s.tool_position + np.asarray(offset_mm))


@dataclass(frozen=True)
class FaultCase:
    """One fault: what it corrupts (``measure``), or what it does (``act``), once injected."""

    name: str
    measure: Callable[[JointState], JointState] | None = None
    stall_s: float = 0.0
    silent: bool = False
    act: str | None = None


FAULTS: tuple[FaultCase, ...] = (
    FaultCase("joint limit (joint 4 past its range)", _set("q", 3, 2.2)),
    FaultCase("joint speed (joint 1 at 3 rad/s)", _set("qd", 0, 3.0)),
    FaultCase("tool speed (a 40 mm jump in a cycle)", _shift_tool((40.0, 0.0, 0.0))),
    FaultCase("workspace (tip 30 mm into the table)", lambda s: replace(
        s, tool_position=np.array([*s.tool_position[:2], -30.0]))),
    FaultCase("safety circuit opens", act="safety_break"),
    FaultCase("NaN joint position", _set("q", 2, math.nan)),
    FaultCase("NaN joint velocity", _set("qd", 4, math.nan)),
    FaultCase("inf joint position", _set("q", 1, math.inf)),
    FaultCase("-inf joint velocities", _set("qd", None, -math.inf)),
    FaultCase("NaN tool position", _set("tool_position", 2, math.nan)),
    FaultCase("torque (joint 2 at 1000 N m)", _set("tau", 1, 1000.0)),
    FaultCase("malformed state (6 joints)", lambda s: replace(s, q=s.q[:6])),
    FaultCase("stale state (robot time frozen)", act="freeze"),
    FaultCase("stalled loop, 1 s", stall_s=1.0),
    FaultCase("heartbeat lag (loop late 0.25 s)", stall_s=0.25),
    FaultCase("no state at all (stream and loop silent 0.5 s)", stall_s=0.5, silent=True),
    FaultCase("glue supply runs low", act="glue"),
)  # fmt: skip


@dataclass
class Trace:
    """Wall-clock times (``time.monotonic``) of what happened in one run."""

    injected: float | None = None
    commands: list[float] = field(default_factory=list)
    holds: list[float] = field(default_factory=list)
    alarms: list[tuple[float, str]] = field(default_factory=list)


class FaultyArm(SimulatedIiwa):
    """The simulated arm with one fault injected from a given cycle on (a test harness)."""

    def __init__(self) -> None:
        super().__init__(time_scale=1.0)
        self.case: FaultCase | None = None
        self.inject_at: int | None = None
        self.controller: LAPController | None = None
        self.trace = Trace()
        self._cycle = 0
        self._frozen: JointState | None = None

    def arm(self, case: FaultCase | None, inject_at: int | None, trace: Trace) -> None:
        self.reset(REST_POSTURE)
        self.case, self.inject_at, self.trace = case, inject_at, trace
        self._cycle, self._frozen = 0, None

    def command_joints(self, q):
        self.trace.commands.append(time.monotonic())
        super().command_joints(q)

    def hold(self) -> None:
        self.trace.holds.append(time.monotonic())
        super().hold()

    def wait_cycle(self) -> JointState:
        state = super().wait_cycle()
        self._cycle += 1
        case = self.case
        if case is None or self.inject_at is None or self._cycle < self.inject_at:
            return state
        first = self._cycle == self.inject_at
        if first:
            self.trace.injected = time.monotonic()
            if case.act == "safety_break":
                self.safety_break = True
                state = replace(state, safety_break=True)
            elif case.act == "glue":
                self.controller.glue_level_ml = 0.2
            if case.stall_s:
                publish = self.controller.publish
                if case.silent:
                    self.controller.publish = None
                time.sleep(case.stall_s)
                self.controller.publish = publish
        if case.act == "freeze":
            self._frozen = self._frozen or state
            return self._frozen
        return case.measure(state) if case.measure is not None else state


def _head_model(controller: LAPController):
    op = VirtualOperator(figurine("figurine_one").path_3d("head"), mean_speed=60.0)
    t = [0.02 * k for k in range(int(op.duration / 0.02) + 1)]
    return controller.learn(Demonstration(t=t, position=op.intended(t)), phi=0.05)


class NotInjected(RuntimeError):
    """The run ended (a false alarm?) before the fault was injected."""


@dataclass
class Outcome:
    detected_by: str
    kind: str
    detect_ms: float | None
    commands_after: int | None
    hold_ms: float | None
    missed: bool


def _outcome(trace: Trace, result) -> Outcome:
    after = [t for t, _ in trace.alarms if trace.injected is None or t >= trace.injected]
    candidates = []
    if after:
        candidates.append((min(after), "watchdog", next(k for t, k in trace.alarms if t in after)))
    if result.fault is not None and result.fault.kind != "stop_request" and trace.holds:
        candidates.append((trace.holds[0], "control loop", result.fault.kind))
    if trace.injected is None:
        raise NotInjected(", ".join(k for _, k in trace.alarms) or "the run ended before")
    if not candidates:
        return Outcome("-", "-", None, None, None, True)
    detected, by, kind = min(candidates)
    held = [t for t in trace.holds if t >= detected - 1e-3]
    if not held:
        return Outcome(by, kind, None, None, None, True)
    return Outcome(
        by,
        kind,
        1000 * (detected - trace.injected),
        sum(detected < t < held[0] for t in trace.commands),
        1000 * (held[0] - detected),
        False,
    )


async def _run_case(
    arm: FaultyArm, controller: LAPController, model, watchdog, case, inject_at
) -> tuple[Outcome, Trace]:
    trace = Trace()
    arm.arm(case, inject_at, trace)
    controller.glue_level_ml = 50.0
    await asyncio.sleep(0.1)  # the watchdog re-arms on a healthy state
    watchdog.alarms.clear()
    result = await asyncio.to_thread(controller.produce, model, PARAMS)
    await asyncio.sleep(0.15)
    return (_outcome(trace, result) if case is not None else None), trace


async def bench(runs: int) -> None:
    arm = FaultyArm()
    controller = LAPController(arm)
    arm.controller = controller
    model = _head_model(controller)
    async with Bus() as bus:
        robot, watchdog = RobotUnit(bus, controller), Watchdog(bus)
        await robot.start()
        await watchdog.start()
        alarms: list[Alarm] = []
        lock = threading.Lock()

        def on_alarm(alarm: Alarm) -> None:
            with lock:
                alarms.append(alarm)
                arm.trace.alarms.append((time.monotonic(), alarm.kind))

        bus.subscribe(topics.ALARM, on_alarm, inline=True)
        # clean runs: how many cycles the approach takes, and no alarm without a fault
        clean = [await _run_case(arm, controller, model, watchdog, None, None)
                 for _ in range(runs)]  # fmt: skip
        false_alarms = [k for _, t in clean for _, k in t.alarms]
        n_cycles = len(clean[0][1].commands)
        planned = len(controller.plan(model, PARAMS.speed_mm_s)[0])
        inject_at = n_cycles - planned + round(INJECT_AFTER_S / arm.control_period)
        print(f"clean runs: {runs}, {n_cycles} cycles each ({planned} gluing), "
              f"alarms without a fault: {len(false_alarms)} {false_alarms}")  # fmt: skip
        rows, missed, late = [], 0, 0
        for case in FAULTS:
            outcomes = []
            while len(outcomes) < runs:
                try:
                    outcome, _ = await _run_case(arm, controller, model, watchdog, case, inject_at)
                except NotInjected as exc:  # a false alarm ended the run first: run it again
                    false_alarms.append(str(exc))
                    continue
                outcomes.append(outcome)
            n_missed = sum(o.missed for o in outcomes)
            ok = [o for o in outcomes if not o.missed]
            worst = max((o.commands_after for o in ok), default=None)
            missed += n_missed
            late += sum(o.commands_after > 1 for o in ok)
            rows.append((
                case.name,
                ", ".join(sorted({f"{o.detected_by}: {o.kind}" for o in ok})) or "-",
                _median(o.detect_ms for o in ok),
                "-" if worst is None else str(worst),
                _median(o.hold_ms for o in ok),
                f"{n_missed}/{runs}",
            ))  # fmt: skip
        await watchdog.stop()
        await robot.stop()
    header = ("fault", "detected by", "inject->detect ms", "targets after", "detect->hold ms",
              "missed")  # fmt: skip
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    for row in [header, tuple("-" * w for w in widths), *rows]:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)))
    print(f"\n{len(FAULTS)} faults x {runs} runs: {missed} missed, {late} stopped later than one "
          f"cycle after detection; {len(false_alarms)} false alarms (in the clean runs, or ending "
          f"a run before its injection, which is then run again): {false_alarms}")  # fmt: skip


def _median(values) -> str:
    values = [v for v in values if v is not None]
    return f"{statistics.median(values):.1f}" if values else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of each fault")
    logging.basicConfig(level=logging.ERROR)  # the faults' warnings are the table's rows
    asyncio.run(bench(parser.parse_args().runs))


if __name__ == "__main__":
    main()
