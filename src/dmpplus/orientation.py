"""DMP+ of orientations (unit quaternions) and of poses (position and orientation).

**The chart.** An orientation trajectory ``q(t)`` ending at the goal ``g`` is written in the
tangent space at the goal, with the logarithmic map of Ude et al. [1]_ (:mod:`dmpplus.quaternion`):

.. math:: e(t) = 2 \\log\\left(g \\ast \\bar q(t)\\right), \\qquad
          q(t) = \\exp\\left(-\\tfrac12 e(t)\\right) \\ast g

``e`` is the rotation vector that takes ``q(t)`` to ``g`` (in the world frame), the quantity that
drives Ude's attractor ``alpha_z (beta_z 2 log(g * q̄) - eta)``. The DMP+ transformation system,
eq. (1), runs on ``e`` towards ``0``, as Koutras and Doulgeri [2]_ propose: the system is then
linear, so everything DMP+ does on positions (reproduction to rounding error by a perfect forcing
term, the linear phase, scaling, join and insert) holds for orientations. Ude's own formulation
integrates the quaternion with the angular velocity instead; it agrees with this one to first
order in the rotation and is not linear in ``e``.

**Learning.** The lines of the kernels are learned by least squares on the *reproduction*: the
rollout of eq. (1) is linear in the lines, so the lines that bring it closest to the
demonstration (position and chart alike) solve one least-squares problem with ``2 N`` unknowns
shared by every dimension, eq. (10) of :mod:`dmpplus.relearning` with every kernel free (the
step join and insert use on their junction kernels). Locally weighted regression of the target
forcing term, as :class:`DMPPlus` learns, fits each line on its own and minimises the forcing's
error rather than the reproduction's; on poses made from handwriting (``bench_orientation.py``)
its rotation error at N = 10 was 2 to 3 times that of movement_primitives' CartesianDMP with 20
weights per dimension, and the least squares bring it to 0.15-0.2 times. The price is the fit's
cost, which grows as ``n_samples * N`` (a dense least-squares problem) instead of
``n_samples + N``, except on samples dense enough for the quadrature of eq. (10') of
:mod:`dmpplus.relearning`, which :func:`~dmpplus.relearning.fit_through_integrator` then
takes, at a cost set by the kernels alone (``bench_orientation.py --sections 3``).

The chart covers every orientation except the one at ``2 pi`` from the goal (``g * q̄ = -1``): a
recording is first made sign-continuous (``q`` and ``-q`` are one rotation; consecutive samples
are put in the same hemisphere), so a movement that turns by more than ``pi`` keeps its way
round. A new goal or start is taken with the sign nearer the demonstrated one.

**Join.** The second movement is performed from the first one's goal with the same rotation
increments in the world frame, ``q'_2(t) = q_2(t) * s̄_2 * g_1``; the joined goal is
``G = g_2 * s̄_2 * g_1``. In the chart of ``G`` the second movement is unchanged
(``2 log(G * q̄'_2) = 2 log(g_2 * q̄_2)``), while the first becomes
``e'_1 = 2 log(C * exp(e_1 / 2))`` with ``C = g_2 * s̄_2``, a smooth but non-linear function of
``e_1``. The first model is therefore carried into the new chart by adding to its local lines
the change that learning makes when the reproduced ``e_1`` becomes ``e'_1`` (towards
``e'_1(T_1)`` rather than 0): learning is linear in the trajectory, so this is the lines learned
on ``e'_1`` less those learned on ``e_1``, both on the first model's reproduction, with the
model's kernels and its own learning (above). The forcing term is linear in the lines, so only
the approximation of the smooth change ``d = e'_1 - e_1`` adds error; the result is joined with
the second by :func:`dmpplus.join`. This costs a fit of the first movement, not O(1).
**Insert** keeps the goal, hence the chart: the new segment is mapped into it and given to
:func:`dmpplus.insert`.

References
----------
.. [1] A. Ude, B. Nemec, T. Petrič, J. Morimoto, "Orientation in Cartesian space dynamic
   movement primitives", ICRA 2014.
.. [2] L. Koutras, Z. Doulgeri, "A correct formulation for the orientation dynamic movement
   primitives for robot control in the Cartesian space", CoRL 2019, PMLR 100.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import quaternion as quat
from ._estimator import Estimator
from ._validation import as_time_grid, check_finite
from .dmp_plus import DMPPlus
from .relearning import fit_through_integrator
from .transformation import Integrator

__all__ = ["CartesianDMPPlus", "PoseIntegrator", "QuaternionDMPPlus"]

FloatArray = NDArray[np.float64]


class _ChartPrimitive(Estimator):
    """A linear-decay DMP+ run on ``[position, 2 log(g * q̄)]`` (see the module notes).

    Subclasses set :attr:`n_position`, the number of position columns before the quaternion.
    """

    n_position = 0
    # fitted attributes, set by fit (reading one before raises NotFittedError)
    dmp_: DMPPlus
    start_quaternion_: FloatArray
    goal_quaternion_: FloatArray

    def __init__(
        self,
        n_kernels: int = 10,
        p: float = 2.0,
        q: float = 3.0,
        alpha_z: float = 25.0,
        beta_z: float | None = None,
    ) -> None:
        self.n_kernels = n_kernels
        self.p = p
        self.q = q
        self.alpha_z = alpha_z
        self.beta_z = beta_z

    @property
    def n_columns(self) -> int:
        """Columns of a trajectory: the position's and the quaternion's four."""
        return self.n_position + 4

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the fitted model to ``path`` as JSON (atomically); see :func:`dmpplus.load`."""
        from .serialization import save

        save(self, path)

    # -- learning --------------------------------------------------------------------------
    def fit(self, t: ArrayLike, y: ArrayLike) -> Self:
        """Learn from one demonstration.

        Parameters
        ----------
        t : array-like, shape (n_samples,)
            Sample times, s (as for :meth:`DMPPlus.fit`).
        y : array-like, shape (n_samples, n_columns)
            Positions (if any) then unit quaternions ``w, x, y, z``; the quaternions' signs may
            switch between samples.

        Returns
        -------
        self
        """
        position, q = self._split(y, "y")
        goal = q[-1]
        chart = np.c_[position, 2.0 * quat.log(quat.multiply(goal, quat.conjugate(q)))]
        self.dmp_ = _fit_on_position(DMPPlus(decay="linear", **self.get_params()), t, chart)
        self.goal_quaternion_ = goal
        self.start_quaternion_ = q[0]
        return self

    def _split(self, y: ArrayLike, name: str) -> tuple[FloatArray, FloatArray]:
        """Positions (n, n_position) and sign-continuous unit quaternions (n, 4) of ``y``."""
        y = np.asarray(y, dtype=float)
        if y.ndim != 2 or y.shape[1] != self.n_columns:
            raise ValueError(
                f"{name} must have shape (n_samples, {self.n_columns}) for a "
                f"{type(self).__name__}, got {y.shape}"
            )
        check_finite(y, name)
        q = quat.continuous(quat.normalize(y[:, self.n_position :], name=f"{name}'s quaternions"))
        return y[:, : self.n_position], q

    # -- fitted quantities -----------------------------------------------------------------
    @property
    def y0_(self) -> FloatArray:
        """Start pose, shape (n_columns,)."""
        return np.concatenate([self.dmp_.y0_[: self.n_position], self.start_quaternion_])

    @property
    def goal_(self) -> FloatArray:
        """Goal pose, shape (n_columns,)."""
        return np.concatenate([self.dmp_.goal_[: self.n_position], self.goal_quaternion_])

    @property
    def n_kernels_(self) -> int:
        """Number of kernels of the fitted model (after surgery, more than ``n_kernels``)."""
        return self.dmp_.n_kernels_

    @property
    def duration_(self) -> float:
        """Length of the reproduction by default, s."""
        return float(self.dmp_.duration_)

    @property
    def relearned_kernels_(self) -> NDArray[np.int_]:
        """Kernels re-learned by the join or insert that made this model."""
        return np.asarray(self.dmp_.relearned_kernels_)

    # -- reproduction ----------------------------------------------------------------------
    def rollout(
        self,
        t: ArrayLike | None = None,
        y0: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float = 1.0,
    ) -> FloatArray:
        """Reproduce the movement.

        Parameters
        ----------
        t : array-like, shape (n_samples,), optional
            As for :meth:`DMPPlus.rollout`.
        y0, goal : array-like, shape (n_columns,), optional
            New start and goal poses (position then quaternion).
        tau : float
            Temporal scaling.

        Returns
        -------
        ndarray, shape (n_samples, n_columns)
            Positions then unit quaternions, in the hemisphere of the goal.
        """
        goal_p, goal_q = self._pose(goal, "goal", self.dmp_.goal_, self.goal_quaternion_)
        start_p, start_q = self._pose(y0, "y0", self.dmp_.y0_, self.start_quaternion_)
        e0 = 2.0 * quat.log(quat.multiply(goal_q, quat.conjugate(start_q)))
        if y0 is None and goal is None:
            chart = self.dmp_.rollout(t=t, tau=tau)
        else:
            chart = self.dmp_.rollout(
                t=t, y0=np.r_[start_p, e0], goal=np.r_[goal_p, np.zeros(3)], tau=tau
            )
        q = self._to_quaternions(chart, goal_q)
        return np.concatenate([chart[:, : self.n_position], q], axis=1)

    def integrator(
        self, y0: ArrayLike | None = None, goal: ArrayLike | None = None, tau: float = 1.0
    ) -> tuple[PoseIntegrator, Callable[[float], FloatArray]]:
        """A step-by-step integrator of the pose and the forcing term as a function of time.

        The chart's :meth:`DMPPlus.integrator`, whose every step returns the pose.

        Parameters
        ----------
        y0, goal : array-like, shape (n_columns,), optional
            New start and goal poses, as for :meth:`rollout`.
        tau : float
            Temporal scaling.

        Returns
        -------
        integrator : PoseIntegrator
            Advance it with ``integrator.step(forcing(t + h), h)``, which returns the pose
            (n_columns,) at ``t + h``.
        forcing : callable
            ``forcing(t) -> ndarray (n_position + 3,)``, the chart's forcing term at ``t`` s.

        Examples
        --------
        >>> import numpy as np, dmpplus
        >>> from dmpplus import quaternion
        >>> t = np.linspace(0, 1, 101)
        >>> pose = np.c_[t, t**2, 0 * t, quaternion.exp(np.c_[t, 0 * t, 0 * t] / 2)]
        >>> m = dmpplus.CartesianDMPPlus(10).fit(t, pose)
        >>> stepper, forcing = m.integrator()
        >>> for k in range(100):
        ...     y = stepper.step(forcing((k + 1) * 0.01), 0.01)
        >>> bool(np.abs(y - m.rollout()[-1]).max() < 1e-3)
        True
        """
        goal_p, goal_q = self._pose(goal, "goal", self.dmp_.goal_, self.goal_quaternion_)
        start_p, start_q = self._pose(y0, "y0", self.dmp_.y0_, self.start_quaternion_)
        if y0 is None and goal is None:
            chart, forcing = self.dmp_.integrator(tau=tau)
        else:
            e0 = 2.0 * quat.log(quat.multiply(goal_q, quat.conjugate(start_q)))
            chart, forcing = self.dmp_.integrator(
                y0=np.r_[start_p, e0], goal=np.r_[goal_p, np.zeros(3)], tau=tau
            )
        return PoseIntegrator(chart, goal_q, self.n_position), forcing

    def _to_quaternions(self, chart: FloatArray, goal_q: FloatArray) -> FloatArray:
        return quat.multiply(quat.exp(-0.5 * chart[:, self.n_position :]), goal_q)

    def _pose(
        self, value: ArrayLike | None, name: str, position: FloatArray, q: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """A pose argument's position and quaternion, the quaternion's sign nearer ``q``."""
        if value is None:
            return position[: self.n_position], q
        v = np.asarray(value, dtype=float)
        if v.shape != (self.n_columns,):
            raise ValueError(f"{name} must have shape ({self.n_columns},), got {v.shape}")
        check_finite(v, name)
        new_q = quat.normalize(v[None, self.n_position :], name=f"{name}'s quaternion")[0]
        return v[: self.n_position], new_q if float(new_q @ q) >= 0.0 else -new_q

    # -- surgery ---------------------------------------------------------------------------
    def _joined(self, second: object, smoothing: float) -> Self:
        """:func:`dmpplus.join` for orientation models (see the module notes)."""
        from .surgery import join

        if not isinstance(second, type(self)) or type(second) is not type(self):
            raise ValueError(f"cannot join a {type(self).__name__} with a {type(second).__name__}")
        # C = g2 * s̄2 carries the first movement's chart onto the joined goal's
        c = quat.multiply(second.goal_quaternion_, quat.conjugate(second.start_quaternion_))
        moved = self._in_chart(c)
        result = self._like(join(moved, second.dmp_, smoothing=smoothing))
        result.start_quaternion_ = self.start_quaternion_.copy()
        result.goal_quaternion_ = quat.multiply(c, self.goal_quaternion_)  # G = g2 * s̄2 * g1
        return result

    def _in_chart(self, c: FloatArray) -> DMPPlus:
        """The inner model carried from the chart of ``g`` to that of ``c * g``."""
        a = self.dmp_
        sim = a.simulate()
        k = slice(self.n_position, None)
        moved_y = sim.y.copy()
        moved_y[:, k] = 2.0 * quat.log(quat.multiply(c, quat.exp(0.5 * sim.y[:, k])))
        # learning is linear in the trajectory: the lines learned on the moved reproduction
        # less those learned on the reproduction are the regression of the target's change
        before, after = _relearned(a, sim.t, sim.y), _relearned(a, sim.t, moved_y)
        moved = copy.deepcopy(a)
        moved.weights_ = a.weights_ + (after.weights_ - before.weights_)
        moved.biases_ = a.biases_ + (after.biases_ - before.biases_)
        moved.yd0_ = a.yd0_ + (after.yd0_ - before.yd0_)
        moved.y0_ = after.y0_
        moved.goal_ = after.goal_
        return moved

    def _inserted(
        self, t_start: float, t_end: float, t_new: ArrayLike, y_new: ArrayLike, **kwargs: Any
    ) -> Self:
        """:func:`dmpplus.insert` for orientation models: the segment in the model's chart."""
        from .surgery import insert

        t_new = as_time_grid(t_new, name="t_new", min_samples=3)
        position, q = self._split(y_new, "y_new")
        k = round(float(t_start) / self.dmp_.dt_)
        old = self.rollout()[min(max(k, 0), self.dmp_.n_samples_ - 1), self.n_position :]
        q = quat.continuous(q, reference=old)
        goal = self.goal_quaternion_
        chart = np.c_[position, 2.0 * quat.log(quat.multiply(goal, quat.conjugate(q)))]
        result = self._like(insert(self.dmp_, t_start, t_end, t_new, chart, **kwargs))
        result.goal_quaternion_ = goal.copy()
        first = result.dmp_.y0_[self.n_position :]
        result.start_quaternion_ = quat.multiply(quat.exp(-0.5 * first), goal)
        return result

    def _like(self, dmp: DMPPlus) -> Self:
        new = type(self)(**self.get_params())
        new.dmp_ = dmp
        return new


class PoseIntegrator:
    """Step-by-step integration of a pose or orientation model: its chart, returned as poses.

    Made by :meth:`CartesianDMPPlus.integrator` (or :meth:`QuaternionDMPPlus.integrator`):
    each :meth:`step` advances the chart's :class:`~dmpplus.transformation.Integrator` and
    maps its state to the pose, ``q = exp(-e / 2) * g`` (module notes), with scalar arithmetic
    (a few microseconds, for real-time loops).

    Attributes
    ----------
    chart : Integrator
        The integrator of ``[position, e]`` (couple terms to it through ``step``'s
        ``coupling``, in chart coordinates).
    """

    def __init__(self, chart: Integrator, goal_quaternion: FloatArray, n_position: int) -> None:
        self.chart = chart
        self._goal = [float(v) for v in goal_quaternion]
        self._k = n_position

    @property
    def y(self) -> FloatArray:
        """The current pose, shape (n_position + 4,)."""
        return self._pose(self.chart.y)

    def step(
        self, f: FloatArray, h: float, coupling: FloatArray | float | None = None
    ) -> FloatArray:
        """Advance by ``h`` s, the forcing reaching ``f`` at the step's end; returns the pose.

        As :meth:`Integrator.step`; the result is a new array (n_position + 4,).
        """
        return self._pose(self.chart.step(f, h, coupling))

    def _pose(self, chart: FloatArray) -> FloatArray:
        values = chart.tolist()  # floats: scalar arithmetic on them is ~10x numpy's on scalars
        k = self._k
        x, y, z = -0.5 * values[k], -0.5 * values[k + 1], -0.5 * values[k + 2]
        angle = math.sqrt(x * x + y * y + z * z)
        w, s = math.cos(angle), (math.sin(angle) / angle if angle > 1e-12 else 1.0)
        x, y, z = s * x, s * y, s * z
        gw, gx, gy, gz = self._goal
        values[k:] = [
            w * gw - x * gx - y * gy - z * gz,
            w * gx + x * gw + y * gz - z * gy,
            w * gy - x * gz + y * gw + z * gx,
            w * gz + x * gy - y * gx + z * gw,
        ]
        return np.array(values)


class QuaternionDMPPlus(_ChartPrimitive):
    """DMP+ of an orientation, unit quaternions ``(w, x, y, z)``, with the linear phase.

    The movement is learned in the tangent space at its goal, ``e = 2 log(g * q̄)`` (module
    :mod:`dmpplus.orientation`), by a 3-D :class:`DMPPlus` with ``decay="linear"``; :func:`join`
    and :func:`insert` work on it.

    Parameters
    ----------
    n_kernels, p, q, alpha_z, beta_z
        As for :class:`DMPPlus`.

    Attributes
    ----------
    dmp_ : DMPPlus
        The 3-D model of ``e``.
    y0_, goal_ : ndarray, shape (4,)
        Start and goal quaternions.
    n_kernels_, duration_, relearned_kernels_
        As for :class:`DMPPlus`.

    Examples
    --------
    >>> import numpy as np, dmpplus
    >>> from dmpplus import quaternion
    >>> t = np.linspace(0, 1, 101)
    >>> q = quaternion.exp(np.c_[0.8 * t, np.sin(np.pi * t), 0 * t] / 2)  # turning about x, y
    >>> m = dmpplus.QuaternionDMPPlus(n_kernels=10).fit(t, q)
    >>> bool(np.abs(m.rollout() - q).max() < 1e-3)
    True
    """

    n_position = 0


class CartesianDMPPlus(_ChartPrimitive):
    """DMP+ of a pose: position ``x, y, z`` and unit quaternion ``w, x, y, z``, one phase.

    One 6-D :class:`DMPPlus` (linear decay) runs the position and the orientation's chart
    ``2 log(g * q̄)`` side by side, sharing kernels and phase (module :mod:`dmpplus.orientation`).

    Parameters
    ----------
    n_kernels, p, q, alpha_z, beta_z
        As for :class:`DMPPlus`.

    Attributes
    ----------
    dmp_ : DMPPlus
        The 6-D model of ``[position, e]``.
    y0_, goal_ : ndarray, shape (7,)
        Start and goal poses.
    n_kernels_, duration_, relearned_kernels_
        As for :class:`DMPPlus`.

    Examples
    --------
    >>> import numpy as np, dmpplus
    >>> from dmpplus import quaternion
    >>> t = np.linspace(0, 1, 101)
    >>> pose = np.c_[t, t**2, 0 * t, quaternion.exp(np.c_[t, 0 * t, 0 * t] / 2)]  # (101, 7)
    >>> a = dmpplus.CartesianDMPPlus(10).fit(t, pose)
    >>> joined = dmpplus.join(a, a)  # the same again, from where the first ended
    >>> np.round(joined.goal_, 3).tolist()  # twice the displacement, 2 rad about x
    [2.0, 2.0, 0.0, 0.54, 0.841, 0.0, 0.0]
    """

    n_position = 3


def _fit_on_position(model: DMPPlus, t: ArrayLike, y: FloatArray) -> DMPPlus:
    """``model`` fitted to ``(t, y)``, every line learned by least squares on position.

    :meth:`DMPPlus.fit` sets the start, goal, starting velocity and phase; the lines are then
    those that bring the reproduction closest to the demonstration, eq. (10) of
    :mod:`dmpplus.relearning` with every kernel free, rather than the locally weighted
    regression of the target forcing (see the module notes, *Learning*): by the sums at the
    samples, or by quadrature where :func:`~dmpplus.relearning.prefers_quadrature` says it is
    cheaper (dense samples).
    """
    model.fit(t, y)
    times = as_time_grid(t, name="t")
    free = np.arange(model.n_kernels_)
    model.weights_, model.biases_ = fit_through_integrator(model, free, times - times[0], y)
    return model


def _relearned(model: DMPPlus, t: FloatArray, y: FloatArray) -> DMPPlus:
    """``model`` with its lines learned afresh on ``(t, y)`` as :meth:`_ChartPrimitive.fit` does.

    The kernels and the phase stay those of ``model`` (a joined or inserted model's kernels are
    not the layout ``fit`` would lay), so the result differs from ``model`` only through ``y``.
    """
    probe = copy.deepcopy(model)
    probe._start_learning = lambda: None  # type: ignore[method-assign]  # keep the kernels
    return _fit_on_position(probe, t, y)
