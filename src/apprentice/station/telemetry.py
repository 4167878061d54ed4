"""What the live graphs and the camera show: the tool, its speed, the glue, the learned paths.

:class:`Telemetry` reads the robot's state stream (``robot/state``, 50 Hz) and the skill
server's events, and publishes

* ``station/telemetry`` at ``rate_hz``: the nozzle tip on the workpiece, its speed beside the
  task's set speed, the glue used so far, the controller's state;
* ``station/paths`` whenever a task is learned, re-taught or loaded: the learned path, and after
  a re-teach the path before it with the re-learned stretch marked.

It keeps the glue laid by the current execution (:meth:`glue`), for the camera: while the arm
moves, the bead along the measured path so far; once the execution ends, the controller's own
deposit (with the valve as it was).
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
from apprentice.robot.controller import LAPController
from apprentice.robot.figurines import GLUE_HEIGHT_MM
from apprentice.robot.glue import GlueDeposit, deposit
from apprentice.robot.locate import locate
from apprentice.station.messages import PATHS, TELEMETRY, Paths
from apprentice.station.messages import Telemetry as TelemetryMessage

__all__ = ["Telemetry", "path_points"]

#: How far from its gluing height the nozzle lays the live bead, mm.
BEAD_HEIGHT_TOLERANCE_MM = 1.0
#: Most points of a path sent to the page.
MAX_PATH_POINTS = 400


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
    controller : LAPController
    skills : SkillServer
        For the learned models (``skills.loaded``, ``skills._model``).
    params : callable
        ``params() -> TaskParameters``: the dialogue's current task (set speed, glue type).
    partials : callable
        ``partials() -> list[Demonstration]``: the partial demonstrations given so far (the last
        one is the re-teach that an ``adapt`` event reports).
    rate_hz : float
    """

    def __init__(
        self,
        bus: Bus,
        controller: LAPController,
        skills,
        params: Callable[[], TaskParameters],
        partials: Callable[[], list],
        rate_hz: float = 20.0,
        name: str = "telemetry",
    ) -> None:
        super().__init__(bus, name=name)
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
        self.controller = controller
        self.skills = skills
        self.params = params
        self.partials = partials
        self.rate_hz = float(rate_hz)
        self._kin = controller.kinematics
        self._states: deque[RobotState] = deque(maxlen=6)
        self._lock = threading.Lock()
        self._executed: list[np.ndarray] = []
        self._glue: GlueDeposit | None = None
        self._executions_seen = len(controller.executions)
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
            self._states.append(state)
            if not state.executing:
                return
            tip = self._kin.to_workpiece(np.array(state.tool_position))
            # the state does not tell the approach from the gluing: glue is drawn where the
            # nozzle runs at its gluing height (the approach comes down from above)
            if abs(tip[2] - GLUE_HEIGHT_MM) <= BEAD_HEIGHT_TOLERANCE_MM:
                if not self._executed:
                    self._glue = None  # a new execution: a fresh bead
                self._executed.append(tip)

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
        """The glue of the current (or last) execution, for the camera."""
        self._collect_finished()
        with self._lock:
            if self._glue is not None or len(self._executed) < 2:
                return self._glue
            path = np.array(self._executed)
        p = self.params()
        kind = p.glue_type or "continuous"
        spacing = p.point_spacing_mm if kind == "point" else None
        if kind == "point" and spacing is None:
            kind = "continuous"
        return deposit(path, np.ones(len(path), dtype=bool), kind, spacing)

    def _collect_finished(self) -> None:
        executions = self.controller.executions
        if len(executions) > self._executions_seen:
            with self._lock:
                self._glue = executions[-1].glue
                self._executed = []
            self._executions_seen = len(executions)

    def glue_used_ml(self) -> float:
        """Glue used since the station started, ml (finished executions and the current one)."""
        self._collect_finished()
        done = sum(e.glue.volume_ml for e in self.controller.executions)
        with self._lock:
            live = self._glue is None and len(self._executed) >= 2
        current = self.glue().volume_ml if live else 0.0
        return float(done + current)

    def publish_once(self) -> TelemetryMessage | None:
        tool = self.tool_mm()
        if tool is None:
            return None
        status = self.controller.status()
        message = TelemetryMessage(
            stamp=round(time.monotonic() - self._t0, 3),
            tool_mm=tuple(round(float(v), 2) for v in tool),
            speed_mm_s=round(self.speed_mm_s(), 2),
            set_speed_mm_s=self.params().speed_mm_s,
            glue_used_ml=round(self.glue_used_ml(), 4),
            mode=status.state,
            progress=round(float(status.progress), 3),
        )
        self.last = message
        self.bus.publish(TELEMETRY, message)
        return message

    # -- the learned paths
    def _on_event(self, event: SkillEvent) -> None:
        if event.task is None:
            return
        learned = event.event == "done" and event.skill in ("teach", "adapt", "load")
        shown = self.last_paths is not None and self.last_paths.task == event.task
        executing = event.event == "started" and event.skill == "execute" and not shown
        if not (learned or executing):
            return
        try:
            model = self.skills._model(event.task)
        except (KeyError, OSError, ValueError):
            return
        self.publish_paths(event.task, model, adapted=event.skill == "adapt")

    def publish_paths(self, task: str, model: dmpplus.DMPPlus, adapted: bool = False) -> Paths:
        """Publish the learned path of ``task`` (after a re-teach, beside the old one)."""
        path = model.rollout()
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
    def _relearned_span(
        previous: np.ndarray, model: dmpplus.DMPPlus, partial
    ) -> tuple[int, int] | None:
        """Samples [a, b) of the new path that the partial demonstration replaced.

        The partial demonstration was inserted where :func:`locate` found it on the old path
        (from ``t_start``); on the new path it lasts its own duration from there.
        """
        try:
            t_start, _t_end, _gap = locate(_Rollout(previous, model.dt_), partial)
        except ValueError:
            return None
        a = round(t_start / model.dt_)
        b = round((t_start + partial.duration) / model.dt_) + 1
        return a, min(b, model.n_samples_)


class _Rollout:
    """A recorded path standing in for the model it came from, for :func:`locate`."""

    def __init__(self, path: np.ndarray, dt: float) -> None:
        self._path, self._dt = path, dt

    def rollout(self) -> np.ndarray:
        return self._path

    def default_times(self) -> np.ndarray:
        return self._dt * np.arange(len(self._path))
