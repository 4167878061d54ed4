"""Kinaesthetic teaching: an operator guides the compliant arm by hand; the robot records itself.

In simulation the operator is a :class:`VirtualOperator`: a hand that holds the glue head and
pulls it, through the stiffness and damping of a human arm, towards a point that moves along the
intended outline. The point moves with a human-like velocity profile (minimum jerk, Flash & Hogan
1985, over the arc length of each stroke, so the hand slows down at the corners between strokes)
plus physiological tremor (a few tenths of a millimetre at 8--12 Hz) and a slow wander. The hand
also holds the nozzle's axis, by a torque proportional to its angle from the intended axis:
straight down, or tilted progressively along the path when the operator means to tilt it
(``tilt_rad``).

The arm is in compliant mode (gravity-compensated, lightly damped), and what is recorded at 50 Hz
is the robot's own measurement: the joint angles of the simulated joints and the nozzle tip and
orientation from their forward kinematics, never the intended path.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np

from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import GLUE_HEIGHT_MM
from apprentice.robot.interface import JointState
from apprentice.robot.kinematics import Kinematics, cross3
from apprentice.robot.pointing import DOWN, rotate
from apprentice.robot.profiles import minimum_jerk
from apprentice.robot.simulation import SimulatedIiwa
from dmpplus import quaternion

__all__ = [
    "LiveHand",
    "TeachingResult",
    "VirtualOperator",
    "distance_to_polyline",
    "guide",
    "teach",
]

logger = logging.getLogger(__name__)


@dataclass
class VirtualOperator:
    """A simulated human hand tracing a path with the glue head.

    Parameters
    ----------
    path_mm : array, shape (n_points, 3)
        The intended nozzle tip path, workpiece frame, mm.
    strokes : sequence of float
        Arc lengths (mm) where the hand slows to a halt between strokes (corners), besides the
        path's ends; each stroke is traced with a minimum-jerk profile.
    mean_speed : float
        Mean tip speed along the path, mm/s.
    tremor_mm : float
        Amplitude of the physiological tremor, mm.
    seed : int
        Seed of the tremor's phases and of the wander.
    stiffness, damping : float
        Translational stiffness (N/m) and damping (N s/m) of the hand.
    rot_stiffness, rot_damping : float
        The same for the tilt of the nozzle (N m / rad, N m s / rad).
    tilt_rad : tuple of 2 floats
        The tilt the hand gives the nozzle by the path's end, a rotation vector about the
        workpiece's x and y axes (rad); reached in proportion to the arc length traced, from
        vertical at the start. ``(0, 0)``: the nozzle is held vertical.
    """

    path_mm: np.ndarray
    strokes: tuple[float, ...] = ()
    mean_speed: float = 40.0
    tremor_mm: float = 0.25
    seed: int = 0
    stiffness: float = 2500.0
    damping: float = 80.0
    rot_stiffness: float = 40.0
    rot_damping: float = 2.0
    tilt_rad: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        path = np.asarray(self.path_mm, dtype=float)
        if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2:
            raise ValueError(f"path_mm must have shape (n_points >= 2, 3), got {path.shape}")
        if self.mean_speed <= 0:
            raise ValueError(f"mean_speed must be > 0 mm/s, got {self.mean_speed}")
        self.path_mm = path
        self._s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        inner = sorted(float(b) for b in self.strokes if 0.0 < b < self._s[-1])
        self._bounds = np.array([0.0, *inner, self._s[-1]])
        self._t_bounds = np.concatenate([[0.0], np.cumsum(np.diff(self._bounds) / self.mean_speed)])
        rng = np.random.default_rng(self.seed)
        self._freqs = rng.uniform(8.0, 12.0, (2, 3))
        self._phases = rng.uniform(0, 2 * np.pi, (2, 3))
        self._wander_freqs = rng.uniform(0.2, 0.6, (2, 3))
        self._wander_phases = rng.uniform(0, 2 * np.pi, (2, 3))

    @property
    def duration(self) -> float:
        """Time to trace the whole path, s."""
        return float(self._t_bounds[-1])

    def _arc_length(self, t: np.ndarray | float) -> np.ndarray:
        """Arc length (mm) the hand has traced at ``t`` (s from the start), shape (...)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(self._t_bounds, t, side="right") - 1, 0, len(self._bounds) - 2)
        t0, t1 = self._t_bounds[k], self._t_bounds[k + 1]
        arc: np.ndarray = self._bounds[k] + minimum_jerk((t - t0) / (t1 - t0)) * (
            self._bounds[k + 1] - self._bounds[k]
        )
        return arc

    def intended(self, t: np.ndarray | float) -> np.ndarray:
        """Where the hand means the tip to be at ``t`` (s from the start), mm, shape (..., 3)."""
        s = self._arc_length(t)
        return np.stack([np.interp(s, self._s, self.path_mm[:, j]) for j in range(3)], axis=-1)

    def intended_axis(self, t: np.ndarray | float) -> np.ndarray:
        """The nozzle axis the hand means at ``t`` (s), workpiece frame, unit, shape (..., 3)."""
        done = self._arc_length(t)[..., None] / self._s[-1]
        rx, ry = (float(v) for v in self.tilt_rad)
        return rotate(quaternion.exp(0.5 * done * np.array([rx, ry, 0.0])), DOWN)

    def tremor(self, t: np.ndarray | float) -> np.ndarray:
        """Tremor and wander of the hand at time ``t`` (s), mm, shape (..., 3)."""
        t = np.asarray(t, dtype=float)[..., None, None]
        shake = np.sin(2 * np.pi * self._freqs * t + self._phases).sum(axis=-2) / 2
        wander = np.sin(2 * np.pi * self._wander_freqs * t + self._wander_phases).sum(axis=-2) / 2
        return self.tremor_mm * shake + 0.6 * self.tremor_mm * wander


@dataclass(frozen=True)
class TeachingResult:
    """What a teaching session produced.

    Attributes
    ----------
    demonstration : Demonstration
        The recording at 50 Hz: measured joints and their forward kinematics.
    intended : array, shape (n_samples, 3)
        Where the operator meant the tip to be at each recorded instant, mm (without tremor).
    path_deviation_mm : array, shape (n_samples,)
        Distance of each recorded tip position from the intended path (the polyline), mm.
    """

    demonstration: Demonstration
    intended: np.ndarray
    path_deviation_mm: np.ndarray


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance of each point (shape (n, 3)) to a polyline (shape (m, 3)), shape (n,)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    denom = np.maximum((ab * ab).sum(axis=1), 1e-12)
    out = np.empty(len(points))
    for i, p in enumerate(points):
        u = np.clip(((p - a) * ab).sum(axis=1) / denom, 0.0, 1.0)
        out[i] = np.sqrt((((a + u[:, None] * ab) - p) ** 2).sum(axis=1).min())
    return out


def teach(
    robot: SimulatedIiwa,
    operator: VirtualOperator,
    label: str,
    rest_s: float = 0.3,
    on_cycle: Callable[[JointState], None] | None = None,
    cycling: Callable[[], AbstractContextManager[Any]] = nullcontext,
) -> TeachingResult:
    """Record a kinaesthetic demonstration of ``operator``'s path at the control rate (50 Hz).

    The arm is first driven (in position mode) to the path's start, nozzle down; then it goes
    compliant and the operator takes it by hand, holds still for ``rest_s``, traces the path,
    and holds still again for ``rest_s``. Every cycle the measured joints are recorded.

    Parameters
    ----------
    robot : SimulatedIiwa
        The arm (its ``external_wrench`` is the operator's hand during the session).
    operator : VirtualOperator
        Who guides it, and along what.
    label : str
        Label of the demonstration.
    rest_s : float
        Still time before and after the stroke, s.
    on_cycle : callable, optional
        Called with every measured state (safety checks, state publishing); an exception it
        raises ends the session and propagates.
    cycling : callable, optional
        A context manager entered around the recording's control cycles only
        (:meth:`~apprentice.robot.loop.ControlLoop.cycling`): the set-up before them and the
        computation of the recording after them are not cycles, and the controller's state
        stream then reads the arm afresh (the loop's heartbeat would fall behind, and the
        watchdog stop the arm, while the recording's kinematics are computed).
    """
    kin = robot.kinematics
    start = kin.solve(operator.path_mm[0], robot.read_state().q)
    if not start.converged:
        raise ValueError(f"the path's start {operator.path_mm[0]} mm is out of reach")
    robot.move_to(start.q)
    robot.set_mode("compliant")
    t_start = robot.time + rest_s
    n_cycles = round((operator.duration + 2 * rest_s) / robot.control_period) + 1
    # The hand's target at every physics step, precomputed (base frame, m and m/s).
    step = robot.model.opt.timestep
    t_phys = robot.time + step * np.arange(n_cycles * robot.n_substeps + 2) - t_start
    target = kin.to_base(operator.intended(t_phys) + operator.tremor(t_phys))
    target_velocity = np.gradient(kin.to_base(operator.intended(t_phys)), step, axis=0)
    target_axis = operator.intended_axis(t_phys) @ kin.workpiece_rotation.T  # base frame
    time0 = robot.time
    op = operator

    def hand(time, tip, velocity, rotation, angular_velocity):
        i = round((time - time0) / step)
        force = op.stiffness * (target[i] - tip) + op.damping * (target_velocity[i] - velocity)
        tilt = cross3(rotation[:, 2], target_axis[i])
        torque = op.rot_stiffness * tilt - op.rot_damping * angular_velocity
        return force, torque

    robot.external_wrench = hand
    t, q = np.empty(n_cycles), np.empty((n_cycles, 7))
    state = robot.read_state()
    t0 = state.stamp
    with cycling():
        try:
            for k in range(n_cycles):
                t[k], q[k] = state.stamp - t0, state.q
                if on_cycle is not None:
                    on_cycle(state)
                if k + 1 < n_cycles:
                    state = robot.wait_cycle()
        finally:
            robot.external_wrench = None
            robot.set_mode("position")
    demo = _recording(kin, t, q, label)
    position = demo.position
    intended = op.intended(t + t0 - t_start)
    deviation = distance_to_polyline(position, op.path_mm)
    logger.info(
        "taught %r: %d samples at %.1f Hz, deviation from the intended path %.2f mm max",
        label,
        demo.n_samples,
        demo.sample_rate,
        deviation.max(),
    )
    return TeachingResult(demo, intended, deviation)


class LiveHand:
    """A person's hand on the glue head whose target comes from outside, at any moment.

    The station's pointer sets where the hand pulls (:meth:`pull_to`) from another thread; in
    every physics step the hand pulls the tip towards that point with a spring-damper, keeping
    the nozzle down as :class:`VirtualOperator`'s hand does. The pull is capped at
    ``max_pull_mm`` of stretch, and the hand's damping is that of a firm grip, so that a pointer
    thrown across the view moves the arm at a guided pace (about ``stiffness * max_pull_mm /
    damping`` = 170 mm/s at most, under the 250 mm/s tool-speed limit) instead of flinging it.

    Parameters
    ----------
    stiffness, damping : float
        N/m and N s/m.
    rot_stiffness, rot_damping : float
        N m / rad and N m s / rad, for the nozzle's tilt.
    max_pull_mm : float
        Longest stretch of the spring, mm.
    height_mm : float
        Height of the target above the workpiece surface, mm.
    """

    def __init__(
        self,
        stiffness: float = 2500.0,
        damping: float = 300.0,
        rot_stiffness: float = 40.0,
        rot_damping: float = 2.0,
        max_pull_mm: float = 20.0,
        height_mm: float = GLUE_HEIGHT_MM,
    ) -> None:
        if not (stiffness > 0 and damping > 0 and max_pull_mm > 0):
            raise ValueError("stiffness, damping and max_pull_mm must be > 0")
        self.stiffness, self.damping = float(stiffness), float(damping)
        self.rot_stiffness, self.rot_damping = float(rot_stiffness), float(rot_damping)
        self.max_pull_mm = float(max_pull_mm)
        self.height_mm = float(height_mm)
        self._lock = threading.Lock()
        self._target_mm: np.ndarray | None = None
        self.pulls = 0

    def pull_to(self, x_mm: float, y_mm: float) -> None:
        """Pull the tip towards (x, y) on the workpiece (mm); thread-safe."""
        with self._lock:
            self._target_mm = np.array([x_mm, y_mm, self.height_mm], dtype=float)
            self.pulls += 1

    def release(self) -> None:
        """Let go of the glue head."""
        with self._lock:
            self._target_mm = None

    @property
    def holding(self) -> bool:
        """Whether the hand pulls now."""
        with self._lock:
            return self._target_mm is not None

    def wrench(self, kinematics) -> Callable:
        """The :data:`~apprentice.robot.simulation.WrenchFunction` of this hand."""
        down = kinematics.down

        def hand(time, tip, velocity, rotation, angular_velocity):
            with self._lock:
                target = self._target_mm
            if target is None:
                return np.zeros(3), np.zeros(3)
            stretch = kinematics.to_base(target) - tip
            length = float(np.linalg.norm(stretch))
            limit = self.max_pull_mm / 1000.0
            if length > limit:
                stretch *= limit / length
            force = self.stiffness * stretch - self.damping * velocity
            torque = self.rot_stiffness * cross3(rotation[:, 2], down)
            return force, torque - self.rot_damping * angular_velocity

        return hand


def guide(
    robot: SimulatedIiwa,
    hand: LiveHand,
    label: str,
    until: Callable[[], bool],
    on_cycle: Callable[[JointState], None] | None = None,
    max_s: float = 600.0,
) -> Demonstration | None:
    """Record what the compliant arm does while a :class:`LiveHand` guides it, at 50 Hz.

    The arm turns compliant where it is; every cycle its measured joints are recorded, until
    ``until()`` is true (or ``max_s`` have passed). The recording kept is the stretch from the
    first to the last cycle in which the hand held the glue head.

    Returns
    -------
    Demonstration or None
        The robot's own measurement (joints and their forward kinematics), or None if the hand
        never took the glue head (or held it for fewer than 3 cycles).
    """
    kin = robot.kinematics
    robot.set_mode("compliant")
    robot.external_wrench = hand.wrench(kin)
    t, q, held = [], [], []
    try:
        state = robot.wait_cycle()  # the first compliant cycle: every state checked is a new one
        t0 = state.stamp
        for _ in range(round(max_s / robot.control_period)):
            t.append(state.stamp - t0)
            q.append(state.q)
            held.append(hand.holding)
            if on_cycle is not None:
                on_cycle(state)
            if until():
                break
            state = robot.wait_cycle()
    finally:
        robot.external_wrench = None
        robot.set_mode("position")
    held_at = np.flatnonzero(held)
    if len(held_at) < 3:
        return None
    a, b = int(held_at[0]), int(held_at[-1]) + 1
    demo = _recording(kin, np.array(t[a:b]) - t[a], np.array(q[a:b]), label)
    logger.info("guided %r by hand: %d samples over %.1f s", label, demo.n_samples, demo.duration)
    return demo


def _recording(kin: Kinematics, t: np.ndarray, joints: np.ndarray, label: str) -> Demonstration:
    """The demonstration of measured joints: the tool's position and orientation from them."""
    return Demonstration(
        t=t,
        position=kin.forward_path(joints),
        joints=joints,
        label=label,
        orientation=kin.forward_orientation(joints),
    )
