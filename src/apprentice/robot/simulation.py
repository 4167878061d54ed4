"""The simulated KUKA LBR iiwa 14: MuJoCo physics at 2 ms behind the 50 Hz robot interface.

Each control cycle (20 ms) runs ten physics steps. In every step the joint controller computes the
motor torques from the measured state:

* **position mode** (stiff joint impedance with model-based gains; the reference moves linearly
  from the previous to the new joint target over the cycle):

  .. math:: \\tau = M(q)\\,\\big(K_p (q_r - q) + K_d (\\dot q_r - \\dot q)\\big) + c(q, \\dot q)

  with :math:`c` MuJoCo's ``qfrc_bias`` (gravity, Coriolis and centrifugal forces) and
  :math:`K_p = \\omega^2, K_d = 2\\omega` (critically damped, :math:`\\omega = 2\\pi \\cdot 12` Hz);

* **compliant mode** (hand guiding: gravity-compensated, lightly damped joints; any force on the
  tool moves the arm):

  .. math:: \\tau = c(q, \\dot q) - D \\dot q

  with an external wrench on the glue head from :attr:`SimulatedIiwa.external_wrench`, which
  stands in for the operator's hand.

Torques are clipped to the motors' ``ctrlrange`` (the URDF's 300 N m). The joint speed limits are
the iiwa 14 R820 data-sheet values (85, 85, 100, 75, 130, 135, 135 deg/s); the URDF's 10 rad/s are
not the real arm's.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import mujoco
import numpy as np

from apprentice.robot.interface import CONTROL_PERIOD, JointState, Mode
from apprentice.robot.kinematics import REST_POSTURE, Kinematics
from apprentice.robot.model import NOZZLE_SITE, build_model
from apprentice.robot.profiles import PEAK_SPEED_FACTOR, minimum_jerk

__all__ = ["VELOCITY_LIMIT", "SimulatedIiwa", "WrenchFunction"]

logger = logging.getLogger(__name__)

#: iiwa 14 R820 joint speed limits, rad/s.
VELOCITY_LIMIT = np.deg2rad([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0])

WrenchFunction = Callable[
    [float, np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]
]
"""``f(time, tip_position, tip_velocity, tip_rotation, tip_angular_velocity) -> (force, torque)``:
the base-frame tip state (m, m/s, rotation matrix (3, 3), rad/s) in, the wrench applied at the
tip (N, N m, base frame) out."""


class SimulatedIiwa:
    """The MuJoCo iiwa, implementing :class:`~apprentice.robot.interface.RobotInterface`.

    Parameters
    ----------
    q0 : array, shape (7,), optional
        Initial joint angles, rad; default :data:`~apprentice.robot.kinematics.REST_POSTURE`.
    model : mujoco.MjModel, optional
        The cell; default :func:`~apprentice.robot.model.build_model`.
    stiffness_hz : float
        Bandwidth :math:`\\omega / 2\\pi` of the position-mode joint impedance.
    compliant_damping : float
        :math:`D` of compliant mode, N m s / rad.
    time_scale : float
        Wall-clock seconds per simulated second: 1 paces :meth:`wait_cycle` in real time as a
        real arm's driver would (it blocks until the next cycle is due); 0, the default, runs
        as fast as the computer allows.

    Attributes
    ----------
    safety_break : bool
        The safety circuit input; set it to True to open the circuit (tests inject faults so).
    external_wrench : WrenchFunction or None
        Force and torque on the nozzle tip in each physics step (the operator's hand).
    """

    def __init__(
        self,
        q0: np.ndarray | None = None,
        model: mujoco.MjModel | None = None,
        stiffness_hz: float = 12.0,
        compliant_damping: float = 2.0,
        time_scale: float = 0.0,
    ) -> None:
        if not time_scale >= 0:
            raise ValueError(f"time_scale must be >= 0, got {time_scale!r}")
        self.time_scale = float(time_scale)
        self._pace: float | None = None  # wall-clock time the next cycle is due (paced mode)
        self.model = build_model() if model is None else model
        self.data = mujoco.MjData(self.model)
        self.kinematics = Kinematics(self.model)
        self.control_period = CONTROL_PERIOD
        self.n_substeps = round(CONTROL_PERIOD / self.model.opt.timestep)
        if not np.isclose(self.n_substeps * self.model.opt.timestep, CONTROL_PERIOD):
            raise ValueError(
                f"physics step {self.model.opt.timestep} s does not divide the control period"
            )
        self.joint_lower = self.model.jnt_range[:7, 0].copy()
        self.joint_upper = self.model.jnt_range[:7, 1].copy()
        self.velocity_limit = VELOCITY_LIMIT.copy()
        omega = 2 * np.pi * stiffness_hz
        self.kp, self.kd = omega**2, 2 * omega
        self.compliant_damping = float(compliant_damping)
        self.safety_break = False
        self.external_wrench: WrenchFunction | None = None
        self._site = self.model.site(NOZZLE_SITE)
        self._site_id = self._site.id
        self._head_body = self.model.site_bodyid[self._site_id]
        self._torque_limit = self.model.actuator_ctrlrange[:, 1].copy()
        #: the motors' effort limits, N m (the commanded torque saturates there)
        self.torque_limit = self._torque_limit[:7].copy()
        self._jacp = np.zeros((3, self.model.nv))
        self._jacr = np.zeros((3, self.model.nv))
        self._acc = np.zeros(self.model.nv)
        self._mass_acc = np.zeros(self.model.nv)
        self.mode: Mode = "position"
        self.reset(REST_POSTURE if q0 is None else q0)

    # ------------------------------------------------------------------ set-up
    def reset(self, q: np.ndarray) -> JointState:
        """Put the arm at rest at ``q`` (rad, shape (7,)), in position mode holding there."""
        q = np.asarray(q, dtype=float)
        if q.shape != (7,):
            raise ValueError(f"q must have shape (7,), got {q.shape}")
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:7] = q
        mujoco.mj_forward(self.model, self.data)
        self._q_prev = q.copy()
        self._q_cmd = q.copy()
        self.mode = "position"
        self.safety_break = False
        self.external_wrench = None
        return self.read_state()

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    # ------------------------------------------------------------------ RobotInterface
    def read_state(self) -> JointState:
        """The current measured state (see :class:`~apprentice.robot.interface.JointState`)."""
        q = self.data.qpos[:7].copy()
        return JointState(
            stamp=self.time,
            q=q,
            qd=self.data.qvel[:7].copy(),
            tau=self.data.ctrl[:7].copy(),
            tool_position=self.kinematics.to_workpiece(self.data.site_xpos[self._site_id]),
            safety_break=self.safety_break,
        )

    def set_mode(self, mode: Mode) -> None:
        """Switch control mode; entering position mode holds the current position."""
        if mode not in ("position", "compliant"):
            raise ValueError(f"mode must be 'position' or 'compliant', got {mode!r}")
        if mode == "position" and self.mode != "position":
            self._q_prev = self._q_cmd = self.data.qpos[:7].copy()
        self.mode = mode
        logger.debug("mode -> %s at t=%.3f s", mode, self.time)

    def command_joints(self, q: np.ndarray) -> None:
        """Joint target to reach at the end of the next cycle (rad, shape (7,))."""
        q = np.asarray(q, dtype=float)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be 7 finite joint angles, got {q!r}")
        self._q_cmd = q.copy()

    def command_cartesian(self, position_mm: np.ndarray) -> None:
        """Nozzle tip target (mm, workpiece frame), solved by IK from the last joint target.

        Raises
        ------
        ValueError
            If the IK does not reach the target within 0.1 mm.
        """
        result = self.kinematics.solve(position_mm, self._q_cmd, tol_mm=0.01)
        if not result.converged and result.position_error_mm > 0.1:
            raise ValueError(
                f"Cartesian target {np.round(position_mm, 2)} mm is out of reach "
                f"({result.position_error_mm:.2f} mm short)"
            )
        self.command_joints(result.q)

    def hold(self) -> None:
        """Stop: hold the position measured now, with zero velocity reference."""
        q = self.data.qpos[:7].copy()
        self.mode = "position"
        self._q_prev = self._q_cmd = q
        self.data.qvel[:] = 0.0  # the brakes stop the motion within the cycle

    def wait_cycle(self) -> JointState:
        """Run the ten physics steps of one control cycle and return the new state."""
        n = self.n_substeps
        q_start, q_end = self._q_prev, self._q_cmd
        qd_ref = (q_end - q_start) / self.control_period
        m, d = self.model, self.data
        for i in range(1, n + 1):
            mujoco.mj_step1(m, d)
            if self.mode == "position":
                q_ref = q_start + (i / n) * (q_end - q_start)
                self._acc[:7] = self.kp * (q_ref - d.qpos[:7]) + self.kd * (qd_ref - d.qvel[:7])
                mujoco.mj_mulM(m, d, self._mass_acc, self._acc)
                tau = self._mass_acc[:7] + d.qfrc_bias[:7]
            else:
                tau = d.qfrc_bias[:7] - self.compliant_damping * d.qvel[:7]
            d.ctrl[:7] = np.clip(tau, -self._torque_limit, self._torque_limit)
            d.qfrc_applied[:] = 0.0
            if self.external_wrench is not None:
                self._apply_wrench(self.external_wrench)
            mujoco.mj_step2(m, d)
        self._q_prev = q_end
        mujoco.mj_kinematics(m, d)  # site pose of the final state for read_state
        if self.time_scale:
            self._wait_for_the_cycle()
        return self.read_state()

    def _wait_for_the_cycle(self) -> None:
        now = time.perf_counter()
        due = (
            self._pace if self._pace is not None else now
        ) + self.time_scale * self.control_period
        if due > now:
            time.sleep(due - now)
            self._pace = due
        else:  # late (or the first cycle): restart the clock rather than rush to catch up
            self._pace = now

    def _apply_wrench(self, wrench: WrenchFunction) -> None:
        m, d = self.model, self.data
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self._site_id)
        tip = d.site_xpos[self._site_id].copy()
        rotation = d.site_xmat[self._site_id].reshape(3, 3).copy()
        force, torque = wrench(
            float(d.time), tip, self._jacp @ d.qvel, rotation, self._jacr @ d.qvel
        )
        mujoco.mj_applyFT(
            m,
            d,
            np.asarray(force, dtype=float),
            np.asarray(torque, dtype=float),
            tip,
            self._head_body,
            d.qfrc_applied,
        )

    # ------------------------------------------------------------------ helpers
    def move_to(self, q_goal: np.ndarray, speed: float = 0.5) -> JointState:
        """Drive to ``q_goal`` in position mode along a minimum-jerk joint path.

        Parameters
        ----------
        q_goal : array, shape (7,)
            Goal joint angles, rad.
        speed : float
            Peak speed of the joint that moves farthest, rad/s.
        """
        self.set_mode("position")
        q_start = self.data.qpos[:7].copy()
        distance = float(np.abs(np.asarray(q_goal) - q_start).max())
        duration = max(PEAK_SPEED_FACTOR * distance / speed, 2 * self.control_period)
        n = int(np.ceil(duration / self.control_period))
        for k in range(1, n + 1):
            self.command_joints(q_start + minimum_jerk(k / n) * (q_goal - q_start))
            state = self.wait_cycle()
        for _ in range(5):  # settle
            state = self.wait_cycle()
        return state
