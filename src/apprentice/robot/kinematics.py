"""Forward kinematics of the glue nozzle and damped least-squares inverse kinematics.

The task is five-dimensional: the nozzle tip's position (3) and the nozzle axis pointing along a
target axis ``a*`` (2; the rotation about the nozzle's own axis is left free): straight down at
the workpiece unless a taught orientation tilts it (:mod:`~apprentice.robot.pointing`). The iiwa has
seven joints, so two degrees of freedom remain; they are spent in the null space on staying near a
rest posture, away from the joint limits.

One damped least-squares step (Wampler 1986; Buss 2004) is

.. math::

    \\Delta q = J^T (J J^T + \\lambda^2 I)^{-1} e + (I - J^+ J)\\, k_0 (q_{rest} - q)

with the task error :math:`e = [p^* - p;\\; s\\, x^T (a \\times a^*);\\; s\\, y^T (a \\times a^*)]`
(:math:`a` the nozzle axis, :math:`a^*` the target axis, :math:`x, y` the nozzle frame's other axes,
:math:`s` a length that makes radians commensurate with metres) and :math:`J` the matching rows of
the site Jacobian from MuJoCo. Joints are clamped to their limits (minus a margin) after every
step; a joint that sits at a limit and is pushed further drops out of the Jacobian for the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from apprentice.robot.model import NOZZLE_SITE, WORKPIECE_SITE, build_model

__all__ = ["REST_POSTURE", "IKResult", "Kinematics", "cross3"]

#: A posture with the nozzle above the workpiece, pointing down (rad).
REST_POSTURE = np.array([0.0, 0.85, 0.0, -1.65, 0.0, 0.65, 0.0])
_MM = 1000.0


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` costs ten times more on one pair)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@dataclass(frozen=True)
class IKResult:
    """Outcome of one inverse-kinematics solve.

    Attributes
    ----------
    q : array, shape (7,)
        Joint angles, rad (within the limits).
    position_error_mm : float
        Distance from the reached nozzle tip to the target, mm.
    axis_error_rad : float
        Angle between the nozzle axis and its target axis (straight down by default), rad.
    iterations : int
        DLS steps taken.
    converged : bool
        Whether both errors fell below the tolerances.
    """

    q: np.ndarray
    position_error_mm: float
    axis_error_rad: float
    iterations: int
    converged: bool


class Kinematics:
    """Forward and inverse kinematics of the nozzle tip in the workpiece frame (millimetres).

    Parameters
    ----------
    model : mujoco.MjModel, optional
        The gluing cell; default :func:`~apprentice.robot.model.build_model`. The instance keeps its
        own ``MjData``, so it never disturbs a running simulation.
    limit_margin : float
        Distance kept from every joint limit, rad.
    damping : float
        :math:`\\lambda` of the damped least squares.
    null_gain : float
        :math:`k_0`, the pull towards the rest posture in the null space.
    rest : array, shape (7,)
        :math:`q_{rest}`, the posture the null-space motion pulls towards, rad.
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        limit_margin: float = 0.02,
        damping: float = 1e-3,
        null_gain: float = 0.05,
        rest: np.ndarray = REST_POSTURE,
    ) -> None:
        self.model = build_model() if model is None else model
        self.data = mujoco.MjData(self.model)
        self._site = self.model.site(NOZZLE_SITE).id
        self.limit_margin = float(limit_margin)
        self.damping = float(damping)
        self.null_gain = float(null_gain)
        self.rest = np.asarray(rest, dtype=float)
        self.lower = self.model.jnt_range[:7, 0] + self.limit_margin
        self.upper = self.model.jnt_range[:7, 1] - self.limit_margin
        mujoco.mj_kinematics(self.model, self.data)
        wp = self.data.site(WORKPIECE_SITE)
        #: workpiece frame in the base frame: origin (m) and rotation (3, 3)
        self.workpiece_origin = wp.xpos.copy()
        self.workpiece_rotation = wp.xmat.reshape(3, 3).copy()
        self.down = -self.workpiece_rotation[:, 2]
        self._jacp = np.zeros((3, self.model.nv))
        self._jacr = np.zeros((3, self.model.nv))
        self._scale = 0.1  # m per rad in the task error

    # ------------------------------------------------------------------ frames
    def to_base(self, position_mm: np.ndarray) -> np.ndarray:
        """Workpiece-frame points (mm), shape (..., 3) -> base-frame points (m)."""
        return self.workpiece_origin + np.asarray(position_mm) / _MM @ self.workpiece_rotation.T

    def to_workpiece(self, position_m: np.ndarray) -> np.ndarray:
        """Base-frame points (m), shape (..., 3) -> workpiece-frame points (mm)."""
        return (np.asarray(position_m) - self.workpiece_origin) @ self.workpiece_rotation * _MM

    # ------------------------------------------------------------------ forward
    def _update(self, q: np.ndarray) -> None:
        self.data.qpos[:7] = q
        mujoco.mj_kinematics(self.model, self.data)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nozzle tip position (mm, workpiece frame) and nozzle axis (unit, base frame) at ``q``.

        Parameters
        ----------
        q : array, shape (7,)
            Joint angles, rad.

        Returns
        -------
        position : array, shape (3,)
        axis : array, shape (3,)
        """
        self._update(np.asarray(q, dtype=float))
        site = self.data.site(self._site)
        return self.to_workpiece(site.xpos), site.xmat.reshape(3, 3)[:, 2].copy()

    def forward_orientation(self, joints: np.ndarray) -> np.ndarray:
        """Nozzle frame orientations in the workpiece frame for a joint trajectory.

        Parameters
        ----------
        joints : array, shape (n_samples, 7)

        Returns
        -------
        array, shape (n_samples, 4)
            Unit quaternions ``(w, x, y, z)``; the nozzle axis is the frame's third axis.
        """
        out = np.empty((len(joints), 4))
        site = self.data.site(self._site)
        for k, q in enumerate(np.asarray(joints, dtype=float)):
            self._update(q)
            frame = self.workpiece_rotation.T @ site.xmat.reshape(3, 3)
            mujoco.mju_mat2Quat(out[k], frame.ravel())
        return out

    def forward_path(self, joints: np.ndarray) -> np.ndarray:
        """Nozzle tip positions for a joint trajectory.

        Parameters
        ----------
        joints : array, shape (n_samples, 7)

        Returns
        -------
        array, shape (n_samples, 3)
            Tip positions in mm, workpiece frame.
        """
        return np.array([self.forward(q)[0] for q in np.asarray(joints, dtype=float)])

    # ------------------------------------------------------------------ inverse
    def solve(
        self,
        target_mm: np.ndarray,
        q0: np.ndarray,
        tol_mm: float = 0.01,
        tol_axis: float = 1e-4,
        max_iter: int = 200,
        max_step: float = 0.2,
        axis: np.ndarray | None = None,
    ) -> IKResult:
        """Joint angles that put the nozzle tip at ``target_mm``, its axis along ``axis``.

        Parameters
        ----------
        target_mm : array, shape (3,)
            Tip position in the workpiece frame, mm.
        q0 : array, shape (7,)
            Start (warm start: the previous solution along a path), rad.
        tol_mm, tol_axis : float
            Position (mm) and axis (rad) tolerances for convergence.
        max_iter : int
            Most DLS steps.
        max_step : float
            Largest joint change per step, rad (keeps far starts stable).
        axis : array, shape (3,), optional
            Unit nozzle axis in the workpiece frame; straight down by default.
        """
        target = self.to_base(np.asarray(target_mm, dtype=float))
        down = self.down if axis is None else self.workpiece_rotation @ np.asarray(axis, float)
        q = np.clip(np.asarray(q0, dtype=float), self.lower, self.upper)
        eye5 = np.eye(5)
        site = self.data.site(self._site)
        pos_err = axis_err = np.inf
        for iteration in range(max_iter + 1):
            self._update(q)
            frame = site.xmat.reshape(3, 3)
            dp = target - site.xpos
            cross = cross3(frame[:, 2], down)
            pos_err = math.sqrt(dp @ dp) * _MM
            axis_err = math.atan2(math.sqrt(cross @ cross), frame[:, 2] @ down)
            if pos_err < tol_mm and axis_err < tol_axis:
                return IKResult(q, pos_err, axis_err, iteration, True)
            if iteration == max_iter:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self._site)
            J = np.vstack([self._jacp[:, :7], self._scale * (frame[:, :2].T @ self._jacr[:, :7])])
            e = np.concatenate([dp, self._scale * (frame[:, :2].T @ cross)])
            dq = self._dls_step(J, e, q, eye5)
            blocked = ((q <= self.lower) & (dq < 0)) | ((q >= self.upper) & (dq > 0))
            if blocked.any():
                J[:, blocked] = 0.0
                dq = self._dls_step(J, e, q, eye5)
                dq[blocked] = 0.0
            largest = float(np.abs(dq).max())
            if largest > max_step:
                dq *= max_step / largest
            q = np.clip(q + dq, self.lower, self.upper)
        return IKResult(q, pos_err, axis_err, max_iter, False)

    def _dls_step(self, J: np.ndarray, e: np.ndarray, q: np.ndarray, eye: np.ndarray) -> np.ndarray:
        # one factorisation for both the task step and the null-space projector J^+ J
        x = np.linalg.solve(J @ J.T + self.damping**2 * eye, np.column_stack([e, J]))
        projector = np.eye(J.shape[1]) - J.T @ x[:, 1:]
        return J.T @ x[:, 0] + projector @ (self.null_gain * (self.rest - q))

    def solve_path(
        self,
        targets_mm: np.ndarray,
        q0: np.ndarray,
        tol_mm: float = 0.01,
        axes: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Joint trajectory for a tip path, each solve warm-started from the previous one.

        Parameters
        ----------
        targets_mm : array, shape (n_samples, 3)
            Tip path in the workpiece frame, mm.
        q0 : array, shape (7,)
            Start of the first solve.
        tol_mm : float
            Position tolerance per sample, mm.
        axes : array, shape (n_samples, 3), optional
            Unit nozzle axis of each sample, workpiece frame; straight down by default.

        Returns
        -------
        joints : array, shape (n_samples, 7)
        errors_mm : array, shape (n_samples,)
            Remaining position error of each sample, mm.

        Raises
        ------
        ValueError
            If a sample cannot be reached (the message names the sample and the error).
        """
        targets = np.asarray(targets_mm, dtype=float)
        if targets.ndim != 2 or targets.shape[1] != 3:
            raise ValueError(f"targets_mm must have shape (n_samples, 3), got {targets.shape}")
        if axes is not None and np.shape(axes) != targets.shape:
            raise ValueError(f"axes must have shape {targets.shape}, got {np.shape(axes)}")
        joints = np.empty((len(targets), 7))
        errors = np.empty(len(targets))
        q = np.asarray(q0, dtype=float)
        for k, target in enumerate(targets):
            result = self.solve(target, q, tol_mm=tol_mm, axis=None if axes is None else axes[k])
            if not result.converged:
                raise ValueError(
                    f"IK failed at path sample {k} (target {np.round(target, 2)} mm): "
                    f"{result.position_error_mm:.3f} mm, {result.axis_error_rad:.2e} rad left"
                )
            joints[k], errors[k], q = result.q, result.position_error_mm, result.q
        return joints, errors
