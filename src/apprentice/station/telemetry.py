"""What the live graphs and the camera show: the tool, its speed, the glue, the learned paths.

:class:`Telemetry` reads the robot's state stream (``robot/state``, 50 Hz) and the skill
server's events -- from this process or, with ``apprentice station --connect``, from another
one over the bus -- and publishes

* ``station/telemetry`` at ``rate_hz``: the nozzle tip on the workpiece, its speed beside the
  task's set speed, the glue used so far, the controller's state;
* ``station/paths`` whenever a task is learned, re-taught or loaded: the learned path, and after
  a re-teach the path before it with the re-learned stretch marked.

It keeps the glue laid by the current (or last) execution for the camera (:meth:`glue`): the
bead along the measured tip path where the state says the glue valve was open -- where glue was
really laid, not where the nozzle merely passed at gluing height.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable

import numpy as np

import dmpplus
from apprentice.bus import Bus, Unit
from apprentice.messages import RobotState, SkillEvent, TaskParameters, topics
from apprentice.robot.glue import GlueDeposit, deposit
from apprentice.robot.kinematics import Kinematics
from apprentice.robot.locate import locate_on_path
from apprentice.robot.task_model import TaskModel, tool_path
from apprentice.station.messages import PATHS, TELEMETRY, Paths
from apprentice.station.messages import Telemetry as TelemetryMessage

__all__ = ["Telemetry", "path_points"]

#: Most points of a path sent to the page.
MAX_PATH_POINTS = 400
#: The controller's state a skill event leaves it in, when no controller is at hand.
_MODE_AFTER = {"started": "executing", "progress": "executing", "done": "idle",
               "failed": "fault", "stopped": "stopped"}  # fmt: skip


def path_points(path_mm: np.ndarray, limit: int = MAX_PATH_POINTS) -> list[tuple[float, float]]:
    """A path's (x, y) in mm, thinned to at most ``limit`` points, rounded to 0.01 mm."""
    stride = max(1, int(np.ceil(len(path_mm) / limit)))
    xy = np.vstack([path_mm[::stride, :2], path_mm[-1:, :2]]) if len(path_mm) else path_mm
    return [(round(float(x), 2), round(float(y), 2)) for x, y in xy]


class Telemetry(Unit):
    """Live figures of the arm for the station.

    Parameters
    ----------
    bus : Bus
    kinematics : Kinematics
        The cell's (for the tip on the workpiece).
    params : callable
        ``params() -> TaskParameters``: the current task (set speed, glue type).
    partials : callable
        ``partials() -> list[Demonstration]``: the partial demonstrations given so far (the last
        one is the re-teach that an ``adapt`` event reports).
    model : callable, optional
        ``model(task) -> TaskModel``: the learned model of a task (the skill server's; raises
        KeyError, OSError or ValueError when there is none). Without it no paths are published.
    status : callable, optional
        ``status() -> (state, progress)``: the controller's; without it (the arm in another
        process) both follow the skill server's execute events.
    rate_hz : float
    """

    def __init__(
        self,
        bus: Bus,
        kinematics: Kinematics,
        params: Callable[[], TaskParameters],
        partials: Callable[[], list],
        model: Callable[[str], TaskModel] | None = None,
        status: Callable[[], tuple[str, float]] | None = None,
        rate_hz: float = 20.0,
        name: str = "telemetry",
    ) -> None:
        super().__init__(bus, name=name)
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
        self.params = params
        self.partials = partials
        self.model = model
        self.status = status
        self.rate_hz = float(rate_hz)
        self._kin = kinematics
        self._states: deque[RobotState] = deque(maxlen=6)
        self._lock = threading.Lock()
        self._tips: list[np.ndarray] = []  # the measured tip of the current execution, mm
        self._valve: list[bool] = []
        self._bead: tuple[int, GlueDeposit | None] = (0, None)  # (samples, deposit) cached
        self._bead_level: float | None = None  # the cartridge when the execution began
        self._used_ml = 0.0  # glue of the executions whose use the cartridge shows
        self._remote = ("idle", 0.0)
        self._paths: dict[str, np.ndarray] = {}
        self._t0 = time.monotonic()
        self.last: TelemetryMessage | None = None
        self.last_paths: Paths | None = None

    async def on_start(self) -> None:
        self.subscribe(topics.ROBOT_STATE, self._on_state, inline=True)
        self.subscribe(topics.SKILL_EVENTS, self._on_event, inline=True)
        self.every(1.0 / self.rate_hz, self.publish_once, name="telemetry")

    # -- the robot
    def _on_state(self, state: RobotState) -> None:
        with self._lock:
            last = self._states[-1] if self._states else None
            self._states.append(state)
            if last is not None and state.glue_level_ml < last.glue_level_ml:
                self._used_ml += last.glue_level_ml - state.glue_level_ml
            if not state.executing:
                return
            if last is None or not last.executing:  # a new execution: a fresh bead
                self._tips, self._valve, self._bead = [], [], (0, None)
                self._bead_level = state.glue_level_ml
            self._tips.append(self._kin.to_workpiece(np.array(state.tool_position)))
            self._valve.append(state.valve_open)

    def valve_open(self) -> bool:
        """Whether the glue valve was open at the last measured state."""
        with self._lock:
            return bool(self._states) and self._states[-1].valve_open

    def tool_mm(self) -> np.ndarray | None:
        """The last measured nozzle tip on the workpiece, mm, shape (3,)."""
        with self._lock:
            if not self._states:
                return None
            return self._kin.to_workpiece(np.array(self._states[-1].tool_position))

    def joints(self) -> np.ndarray | None:
        """The last measured joint angles, rad, shape (7,)."""
        with self._lock:
            return np.array(self._states[-1].joint_positions) if self._states else None

    def speed_mm_s(self) -> float:
        """Tool speed over the last few states, mm/s."""
        with self._lock:
            if len(self._states) < 2:
                return 0.0
            a, b = self._states[0], self._states[-1]
        dt = b.stamp - a.stamp
        if dt <= 1e-6:
            return 0.0
        return float(np.linalg.norm(np.subtract(b.tool_position, a.tool_position)) * 1000 / dt)

    def glue(self) -> GlueDeposit | None:
        """The glue of the current (or last) execution: the measured tip path where the valve
        was open (None before the first execution)."""
        with self._lock:
            n, bead = self._bead
            if n == len(self._tips):
                return bead
            path, valve = np.array(self._tips), np.array(self._valve, dtype=bool)
        p = self.params()
        kind = p.glue_type or "continuous"
        spacing = p.point_spacing_mm if kind == "point" else None
        if kind == "point" and spacing is None:
            kind = "continuous"
        bead = deposit(path, valve, kind, spacing)
        with self._lock:
            if len(self._tips) >= len(path):  # not a new execution meanwhile
                self._bead = (len(path), bead)
        return bead

    def glue_used_ml(self) -> float:
        """Glue used since the station started, ml: what the cartridge lost, and the bead of
        the execution under way (the cartridge shows it once the execution ends)."""
        with self._lock:
            counted = self._used_ml
            level = self._states[-1].glue_level_ml if self._states else None
            start = self._bead_level
            unaccounted = start is not None and level is not None and level >= start
        bead = self.glue() if unaccounted else None
        return float(counted + (bead.volume_ml if bead is not None else 0.0))

    def mode(self) -> tuple[str, float]:
        """The controller's state and the progress of its execution."""
        return self.status() if self.status is not None else self._remote

    def publish_once(self) -> TelemetryMessage | None:
        tool = self.tool_mm()
        if tool is None:
            return None
        mode, progress = self.mode()
        message = TelemetryMessage(
            stamp=round(time.monotonic() - self._t0, 3),
            tool_mm=(round(float(tool[0]), 2), round(float(tool[1]), 2), round(float(tool[2]), 2)),
            speed_mm_s=round(self.speed_mm_s(), 2),
            set_speed_mm_s=self.params().speed_mm_s,
            glue_used_ml=round(self.glue_used_ml(), 4),
            mode=mode,
            progress=round(float(progress), 3),
            valve_open=self.valve_open(),
        )
        self.last = message
        self.bus.publish(TELEMETRY, message)
        return message

    # -- the learned paths
    def _on_event(self, event: SkillEvent) -> None:
        if event.skill == "execute" and event.event in _MODE_AFTER:
            self._remote = (_MODE_AFTER[event.event], event.progress)
        if event.task is None or self.model is None:
            return
        learned = event.event == "done" and event.skill in ("teach", "adapt", "load")
        shown = self.last_paths is not None and self.last_paths.task == event.task
        executing = event.event == "started" and event.skill == "execute" and not shown
        if not (learned or executing):
            return
        try:
            model = self.model(event.task)
        except (KeyError, OSError, ValueError):
            return
        self.publish_paths(event.task, model, adapted=event.skill == "adapt")

    def publish_paths(self, task: str, model: TaskModel, adapted: bool = False) -> Paths:
        """Publish the learned path of ``task`` (after a re-teach, beside the old one)."""
        path = tool_path(model)
        previous = self._paths.get(task) if adapted else None
        relearned = None
        partials = self.partials() if adapted else []
        if previous is not None and partials:
            relearned = self._relearned_span(previous, model, partials[-1])
        self._paths[task] = path
        stride = max(1, int(np.ceil(len(path) / MAX_PATH_POINTS)))
        message = Paths(
            task=task,
            learned=path_points(path),
            previous=path_points(previous) if previous is not None else [],
            relearned=None
            if relearned is None
            else (relearned[0] // stride, relearned[1] // stride),
            n_kernels=int(model.n_kernels_),
        )
        self.last_paths = message
        self.bus.publish(PATHS, message)
        return message

    @staticmethod
    def _relearned_span(previous: np.ndarray, model: TaskModel, partial) -> tuple[int, int] | None:
        """Samples [a, b) of the new path that the partial demonstration replaced.

        The partial demonstration was inserted where the Adapt step's rule
        (:func:`~apprentice.robot.locate.locate`) found it on the old path (from ``t_start``);
        on the new path it lasts its own duration from there.
        """
        position = model.dmp_ if isinstance(model, dmpplus.CartesianDMPPlus) else model
        times = position.dt_ * np.arange(len(previous))
        try:
            t_start, _t_end, _gap = locate_on_path(previous[:, :3], times, partial)
        except ValueError:
            return None
        a = round(t_start / position.dt_)
        b = round((t_start + partial.duration) / position.dt_) + 1
        return a, min(b, position.n_samples_)
