"""The watchdog: health checks of the robot that stop execution and tell the dialogue manager.

The watchdog watches :class:`~apprentice.messages.RobotState` on :data:`topics.ROBOT_STATE` and
checks every state as it is published (an *inline* subscription: the check runs inside the
robot's ``publish`` call, in the robot's control thread, so a fault is acted on within the same
50 Hz control cycle -- when the watchdog runs in the robot's process, as ``apprentice serve
--units robot,watchdog`` places it; from another process it checks each state on arrival):

* **heartbeat** -- the controller's heartbeat lags the state's stamp by more than
  ``heartbeat_timeout_s`` (both on the robot's clock), or, checked on a timer, no state at all
  has arrived for ``heartbeat_timeout_s`` (on the watchdog's clock);
* **joint_limit** / **velocity_limit** -- a joint outside its range, or faster than its limit;
* **glue_supply** -- the cartridge below ``min_glue_ml``;
* **safety_break** -- the safety circuit is open;
* **malformed_state** -- a state with the wrong number of joints;
* **invalid_state** -- a state with a value that is not a finite number (NaN or infinite joint
  positions, velocities, tool position, glue level, stamp or heartbeat): NaN compares false with
  every limit, so it is a fault of its own, checked before any limit.

The heartbeat is the control loop's own (:attr:`apprentice.robot.loop.ControlLoop.last_cycle`):
whatever re-publishes the last state while the loop stalls sends the old heartbeat with a new
stamp, so the lag grows and the check fires.

On a failed check it publishes an urgent :class:`~apprentice.messages.Alarm` on
:data:`topics.ALARM` and calls :data:`services.ROBOT_STOP`. Each kind of fault is *latched*: it
is reported once, and re-armed when a state passes that check again, so a fault that persists
does not flood the bus at 50 Hz.

The same checks are available without the bus: :meth:`Watchdog.check` is a pure function of a
state, for a controller that wants to call it itself.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from apprentice.bus import Bus, Unit
from apprentice.messages import Alarm, Prompt, RobotState, StopRequest, services, topics

__all__ = [
    "IIWA14_JOINT_LIMITS",
    "IIWA14_VELOCITY_LIMITS",
    "RobotLink",
    "Watchdog",
    "WatchdogConfig",
]

#: KUKA LBR iiwa 14 R820 joint ranges, rad (data sheet: +-170, 120, 170, 120, 170, 120, 175 deg)
IIWA14_JOINT_LIMITS: tuple[tuple[float, float], ...] = tuple(
    (-math.radians(d), math.radians(d)) for d in (170, 120, 170, 120, 170, 120, 175)
)
#: KUKA LBR iiwa 14 R820 maximum joint speeds, rad/s (data sheet: 85, 85, 100, 75, 130, 135, 135
#: deg/s)
IIWA14_VELOCITY_LIMITS: tuple[float, ...] = tuple(
    math.radians(d) for d in (85, 85, 100, 75, 130, 135, 135)
)


@dataclass(frozen=True)
class WatchdogConfig:
    """Thresholds of the watchdog's checks.

    Attributes
    ----------
    heartbeat_timeout_s : float
        Longest admissible heartbeat lag and gap between states, s (default 0.1 s: five cycles
        at 50 Hz).
    joint_limits : tuple of (float, float), shape (n_joints, 2)
        Lower and upper joint limits, rad.
    joint_margin_rad : float
        Alarm this far inside the joint limits already, rad.
    velocity_limits : tuple of float, shape (n_joints,)
        Maximum absolute joint velocities, rad/s.
    min_glue_ml : float
        Glue level below which the process stops, ml (the ontology's ``ap:minimumLevelMl``).
    period_s : float
        How often the timer checks that states still arrive, s.
    """

    heartbeat_timeout_s: float = 0.1
    joint_limits: tuple[tuple[float, float], ...] = IIWA14_JOINT_LIMITS
    joint_margin_rad: float = 0.0
    velocity_limits: tuple[float, ...] = IIWA14_VELOCITY_LIMITS
    min_glue_ml: float = 0.5
    period_s: float = 0.02

    def __post_init__(self) -> None:
        if not self.heartbeat_timeout_s > 0:
            raise ValueError(f"heartbeat_timeout_s must be > 0, got {self.heartbeat_timeout_s}")
        if not self.period_s > 0:
            raise ValueError(f"period_s must be > 0, got {self.period_s}")
        if len(self.joint_limits) != len(self.velocity_limits):
            raise ValueError(
                f"joint_limits has {len(self.joint_limits)} joints but velocity_limits has "
                f"{len(self.velocity_limits)}"
            )
        for i, (lo, hi) in enumerate(self.joint_limits):
            if not lo < hi:
                raise ValueError(f"joint_limits[{i}] = ({lo}, {hi}): lower must be below upper")


class Watchdog(Unit):
    """Bus unit checking robot health; raises alarms and stops the robot on a fault.

    Parameters
    ----------
    bus : Bus
    config : WatchdogConfig, optional
    clock : callable, optional
        The watchdog's own clock for the "no state arrives" check (``time.monotonic``).
    name : str
        Unit name, also the ``source`` of its alarms.

    Attributes
    ----------
    alarms : list of Alarm
        Every alarm raised since the start, oldest first.
    stop_requests : int
        How many stops were requested.
    late_checks : int
        How many times the timer's liveness check ran late (the event loop was busy): a state
        stream that stopped meanwhile is noticed that much later, never missed.
    max_check_delay_s : float
        The longest delay of a liveness check, s.
    """

    def __init__(
        self,
        bus: Bus,
        config: WatchdogConfig | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        name: str = "watchdog",
    ) -> None:
        super().__init__(bus, name=name)
        self.config = config or WatchdogConfig()
        self.clock = clock
        self.alarms: list[Alarm] = []
        self.stop_requests = 0
        self.late_checks = 0
        self.max_check_delay_s = 0.0
        self._latched: set[str] = set()
        self._last_received: float | None = None
        # on_state runs in the robot's thread, check_liveness on the loop
        self._lock = threading.Lock()

    async def on_start(self) -> None:
        self._latched.clear()
        self._last_received = None
        self.subscribe(topics.ROBOT_STATE, self.on_state, inline=True)
        self.every(self.config.period_s, self.check_liveness, name="liveness")

    def on_late(self, name: str, late_s: float, skipped: int) -> None:
        """Account for a late liveness check: counted, and logged at WARNING only when the delay
        is longer than the heartbeat timeout (a stopped state stream would then be noticed more
        than one timeout late); shorter delays are logged at DEBUG. Either way a spell of late
        checks is one line and a summary (:meth:`Unit.report_late`), not a line per check."""
        self.late_checks += 1
        self.max_check_delay_s = max(self.max_check_delay_s, late_s)
        level = logging.WARNING if late_s > self.config.heartbeat_timeout_s else logging.DEBUG
        timeout = self.config.heartbeat_timeout_s
        note = f" (the event loop was busy; heartbeat timeout {timeout:.3f} s)"
        self.report_late(name, late_s, skipped, level, note)

    # -- checks

    def check(self, state: RobotState) -> list[Alarm]:
        """Every fault visible in one state (pure: no latching, no publishing).

        Returns
        -------
        list of Alarm
            One alarm per failed check (at most one per kind), empty if the state is healthy.
        """
        cfg = self.config
        found: list[Alarm] = []
        n = len(cfg.joint_limits)
        if len(state.joint_positions) != n or len(state.joint_velocities) != n:
            return [
                self._alarm(
                    "malformed_state",
                    f"The robot state has {len(state.joint_positions)} joint positions and "
                    f"{len(state.joint_velocities)} velocities; {n} were expected.",
                    expected=n,
                )
            ]
        numbers = {
            "stamp": (state.stamp,),
            "heartbeat": (state.heartbeat,),
            "joint positions": state.joint_positions,
            "joint velocities": state.joint_velocities,
            "tool position": state.tool_position,
            "glue level": (state.glue_level_ml,),
        }
        for name, values in numbers.items():
            if not all(math.isfinite(v) for v in values):
                return [
                    self._alarm(
                        "invalid_state",
                        f"The robot state's {name} is not a finite number ({list(values)}).",
                    )
                ]
        if state.safety_break:
            found.append(self._alarm("safety_break", "The safety circuit is open."))
        lag = state.stamp - state.heartbeat
        if lag > cfg.heartbeat_timeout_s:
            found.append(
                self._alarm(
                    "heartbeat",
                    f"The robot controller's heartbeat is {lag:.3f} s old "
                    f"(limit {cfg.heartbeat_timeout_s:.3f} s).",
                    lag_s=lag,
                    limit_s=cfg.heartbeat_timeout_s,
                )
            )
        for i, (q, (lo, hi)) in enumerate(
            zip(state.joint_positions, cfg.joint_limits, strict=True)
        ):
            lo, hi = lo + cfg.joint_margin_rad, hi - cfg.joint_margin_rad
            if not lo <= q <= hi:
                found.append(
                    self._alarm(
                        "joint_limit",
                        f"Joint {i + 1} is at {math.degrees(q):.1f} degrees, outside "
                        f"[{math.degrees(lo):.1f}, {math.degrees(hi):.1f}].",
                        joint=i,
                        value=q,
                        lower=lo,
                        upper=hi,
                    )
                )
                break
        for i, (v, vmax) in enumerate(
            zip(state.joint_velocities, cfg.velocity_limits, strict=True)
        ):
            if abs(v) > vmax:
                found.append(
                    self._alarm(
                        "velocity_limit",
                        f"Joint {i + 1} moves at {math.degrees(abs(v)):.1f} degrees per second, "
                        f"above its limit of {math.degrees(vmax):.1f}.",
                        joint=i,
                        value=v,
                        limit=vmax,
                    )
                )
                break
        if state.glue_level_ml < cfg.min_glue_ml:
            found.append(
                self._alarm(
                    "glue_supply",
                    f"Only {state.glue_level_ml:.2f} ml of glue left in the cartridge "
                    f"(minimum {cfg.min_glue_ml:.2f} ml).",
                    level_ml=state.glue_level_ml,
                    minimum_ml=cfg.min_glue_ml,
                )
            )
        return found

    def on_state(self, state: RobotState) -> list[Alarm]:
        """Check one state and act on new faults (alarm + stop). Returns the new alarms.

        Called inline for every state on :data:`topics.ROBOT_STATE`; a controller not on the bus
        may call it directly each cycle.
        """
        alarms = self.check(state)
        kinds = {a.kind for a in alarms}
        with self._lock:
            self._last_received = self.clock()
            # a fault that has cleared is re-armed (the liveness latch is cleared by any state)
            self._latched &= kinds
            new = [a for a in alarms if a.kind not in self._latched]
            self._latched |= {a.kind for a in new}
        return self._raise(new)

    def check_liveness(self) -> Alarm | None:
        """The timer check: alarm if no state has arrived for ``heartbeat_timeout_s``.

        Nothing is checked before the first state arrives.
        """
        with self._lock:
            if self._last_received is None or "heartbeat" in self._latched:
                return None
            gap = self.clock() - self._last_received
            if gap <= self.config.heartbeat_timeout_s:
                return None
            self._latched.add("heartbeat")
        alarm = self._alarm(
            "heartbeat",
            f"No robot state for {gap:.3f} s (limit {self.config.heartbeat_timeout_s:.3f} s).",
            gap_s=gap,
            limit_s=self.config.heartbeat_timeout_s,
        )
        self._raise([alarm])
        return alarm

    # -- acting

    def _raise(self, alarms: list[Alarm]) -> list[Alarm]:
        if not alarms:
            return alarms
        for alarm in alarms:
            self.alarms.append(alarm)
            self.log.warning("%s: %s", alarm.kind, alarm.message)
            self.bus.publish(topics.ALARM, alarm)
        reason = "; ".join(a.message for a in alarms)
        self.stop_requests += 1
        future = self.bus.call_nowait(
            services.ROBOT_STOP, StopRequest(reason=reason, source=self.name)
        )
        if future.done():
            self._stop_done(future)
        else:
            future.add_done_callback(self._stop_done)
        return alarms

    def _stop_done(self, future) -> None:
        if future.cancelled():
            self.log.error("the stop request was cancelled")
            return
        exc = future.exception()
        if exc is not None:
            self.log.error("the stop request on %s failed: %s", services.ROBOT_STOP, exc)
        elif not future.result().stopped:
            self.log.error("the robot did not confirm the stop: %s", future.result().message)

    def _alarm(self, kind: str, message: str, **details: float) -> Alarm:
        return Alarm(source=self.name, kind=kind, message=message, urgent=True, details=details)


class RobotLink(Unit):
    """Watches, from another process, that the robot's process is alive (its 50 Hz state stream).

    The :class:`Watchdog` runs beside the robot and dies with it; this unit runs where the
    dialogue is. When no state has arrived for ``timeout_s`` it publishes an urgent
    :class:`~apprentice.messages.Alarm` of kind ``"robot_lost"`` (the dialogue stops what it was
    doing and tells the operator); when states come again -- a restarted robot process has
    rejoined -- it tells the operator on :data:`topics.PROMPT`.

    Parameters
    ----------
    bus : Bus
    timeout_s : float
        Longest silence of the robot taken as normal, s.
    period_s : float
        How often the silence is checked, s.
    clock : callable, optional
    name : str

    Attributes
    ----------
    connected : bool
        Whether states arrive.
    losses : int
        How many times the robot was lost.
    """

    def __init__(
        self,
        bus: Bus,
        timeout_s: float = 0.3,
        period_s: float = 0.05,
        *,
        clock: Callable[[], float] = time.monotonic,
        name: str = "robot link",
    ) -> None:
        super().__init__(bus, name=name)
        if not (timeout_s > 0 and period_s > 0):
            raise ValueError(f"timeout_s and period_s must be > 0, got {timeout_s}, {period_s}")
        self.timeout_s = float(timeout_s)
        self.period_s = float(period_s)
        self.clock = clock
        self.connected = False
        self.losses = 0
        self._last: float | None = None
        self._lock = threading.Lock()

    async def on_start(self) -> None:
        self.subscribe(topics.ROBOT_STATE, self._on_state, inline=True)
        self.every(self.period_s, self.check, name="robot-link")

    def _on_state(self, _state: RobotState) -> None:
        with self._lock:
            self._last = self.clock()
            back = not self.connected and self.losses > 0
            self.connected = True
        if back:
            self.log.info("the robot's process is back")
            self.bus.publish(
                topics.PROMPT, Prompt(text="The robot is connected again; it is at rest.")
            )

    def check(self) -> Alarm | None:
        """Alarm once if the robot has been silent for more than ``timeout_s``."""
        with self._lock:
            if not self.connected or self._last is None:
                return None
            silence = self.clock() - self._last
            if silence <= self.timeout_s:
                return None
            self.connected = False
            self.losses += 1
        alarm = Alarm(
            source=self.name,
            kind="robot_lost",
            message=f"The robot's process has not been heard for {silence:.2f} s.",
            details={"silence_s": silence, "timeout_s": self.timeout_s},
        )
        self.log.warning("%s", alarm.message)
        self.bus.publish(topics.ALARM, alarm)
        return alarm
