"""What every formulation shares: fitting demonstrations and reproducing them in continuous time."""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Self

import numpy as np
from numpy.typing import ArrayLike

from ._estimator import Estimator
from ._validation import as_demonstrations, as_time_grid, check_positive, check_vector
from .exceptions import NotFittedError
from .transformation import Gains, Integrator, Trajectory, integrate, refine, target_forcing

#: Samples of the continuous target per kernel spacing, at least (see ``_target_samples``).
TARGET_DENSITY = 8

#: Steps of the forcing's first-order hold per standard deviation of the narrowest kernel.
FORCING_RESOLUTION = 8.0


def mse(y: ArrayLike, y_hat: ArrayLike) -> float:
    """Mean squared positional deviation, eq. (7).

    .. math:: \\mathrm{MSE} = \\frac{1}{P} \\sum_{k=1}^{P} \\lVert y_k - \\hat y_k \\rVert^2

    Parameters
    ----------
    y, y_hat : array-like, shape (n_samples,) or (n_samples, n_dims)

    Returns
    -------
    float
        In squared units of ``y``.
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.shape != y_hat.shape:
        raise ValueError(f"y and y_hat must have the same shape, got {y.shape} and {y_hat.shape}")
    d = (y - y_hat).reshape(y.shape[0], -1)
    return float(np.mean(np.sum(d * d, axis=1)))


class MovementPrimitive(Estimator, ABC):
    """A discrete movement primitive learned from one demonstration.

    Subclasses provide the phase system, the forcing term and its learning; this class holds
    the transformation system, eq. (1), shared by all of them.

    Parameters
    ----------
    n_kernels : int
        Number of kernels ``N``.
    alpha_z : float
        Damping gain of eq. (1).
    beta_z : float, optional
        Spring gain of eq. (1); ``alpha_z / 4`` (critical damping) by default.
    """

    # fitted attributes, set by fit (reading one before raises NotFittedError)
    dt_: float
    n_samples_: int
    n_dims_: int
    y0_: np.ndarray
    goal_: np.ndarray
    yd0_: np.ndarray
    weights_: np.ndarray
    mse_: float

    def __init__(self, n_kernels: int, alpha_z: float = 25.0, beta_z: float | None = None):
        self.n_kernels = n_kernels
        self.alpha_z = alpha_z
        self.beta_z = beta_z

    # -- to be provided by each formulation -------------------------------------------------
    @abstractmethod
    def _check_params(self) -> None:
        """Validate the constructor arguments (called by :meth:`fit`)."""

    @abstractmethod
    def _phase(self, t: np.ndarray, tau: float) -> np.ndarray:
        """Phase at times ``t`` (seconds from the start), shape (n_samples,)."""

    @abstractmethod
    def _learn(self, x: np.ndarray, f: np.ndarray, y: np.ndarray) -> None:
        """Learn the forcing term from its target ``f`` (n, n_dims) at phases ``x`` (n,).

        ``y`` (n_samples, n_dims) is the demonstration itself.
        """

    @abstractmethod
    def forcing_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Forcing term at phases ``x`` (n,) for a start and goal (n_dims,), shape (n, n_dims)."""

    # -- shared ----------------------------------------------------------------------------
    @property
    def gains(self) -> Gains:
        """The transformation system's gains, with ``beta_z`` defaulted."""
        alpha_z = check_positive(self.alpha_z, "alpha_z")
        beta_z = alpha_z / 4.0 if self.beta_z is None else check_positive(self.beta_z, "beta_z")
        return Gains(alpha_z, beta_z)

    def fit(self, t: ArrayLike, y: ArrayLike) -> Self:
        """Learn the primitive from one demonstration or from several.

        Each demonstration is a curve in time (eq. 1b of :mod:`dmpplus.transformation`):
        its samples may be unevenly spaced (a recording at 50 Hz with jitter). Several
        demonstrations, of any lengths and durations, are learned together by phase-normalised
        locally weighted regression: demonstration ``j`` of duration ``T_j`` is read at the
        temporal scaling ``tau_j = T_j / T``, ``T`` the mean duration, so that its target
        forcing (in canonical time, with its own goal) is pooled with the others' at the same
        phases. The model's start, goal, duration and starting velocity are then the
        demonstrations' means.

        Parameters
        ----------
        t : array-like, shape (n_samples,), or a list of them
            Sample times in seconds, strictly increasing, at least 3.
        y : array-like, shape (n_samples,) or (n_samples, n_dims), or a list of them
            Demonstrated positions, one array per array of times.

        Returns
        -------
        self
        """
        self._check_params()
        demos = as_demonstrations(t, y)
        self._check_demonstrations(len(demos))
        durations = np.array([ti[-1] - ti[0] for ti, _ in demos])
        sizes = np.array([ti.shape[0] for ti, _ in demos])
        self.n_samples_ = round(float(sizes.mean()))
        self.dt_ = float(durations.mean() / (self.n_samples_ - 1))
        self.n_dims_ = int(demos[0][1].shape[1])
        self.y0_ = np.mean([yi[0] for _, yi in demos], axis=0)
        self.goal_ = np.mean([yi[-1] for _, yi in demos], axis=0)
        self._start_learning()
        phases, targets, u0 = [], [], []
        for (ti, yi), tau in zip(demos, durations / durations.mean(), strict=True):
            s = (ti - ti[0]) / tau  # canonical time
            dense = np.linspace(0.0, s[-1], self._target_samples(s.shape[0]))
            f, v0 = target_forcing(s, yi, yi[-1], self.gains, at=dense)
            phases.append(self._phase(dense, 1.0))
            targets.append(f)
            u0.append(v0)
        self.yd0_ = np.mean(u0, axis=0)
        x, f = np.concatenate(phases), np.concatenate(targets)
        order = np.argsort(-x, kind="stable")
        self._learn(x[order], f[order], np.concatenate([yi for _, yi in demos]))
        return self

    def _target_samples(self, n_samples: int) -> int:
        """How many samples of the continuous target (1b) the regression sees.

        The target is a curve: it is sampled twice as often as the demonstration, and at least
        :data:`TARGET_DENSITY` times per kernel spacing, so that narrow kernels are fitted to
        it between the demonstration's samples too, where a finer rollout will read them.
        """
        return max(2 * n_samples - 1, TARGET_DENSITY * (self.n_kernels - 1) + 1)

    def _check_demonstrations(self, n_demos: int) -> None:
        """Refuse a number of demonstrations the formulation cannot learn."""

    def _forcing_step(self, tau: float) -> float:
        """The longest step over which the forcing is held linear, s (at scaling ``tau``).

        A :data:`FORCING_RESOLUTION`-th of the narrowest kernel's standard deviation in time,
        so that a coarse grid samples the same curve as a fine one: :meth:`simulate` runs
        substeps where the grid asked for is coarser.
        """
        return tau * self._kernel_time_scale() / FORCING_RESOLUTION

    @abstractmethod
    def _kernel_time_scale(self) -> float:
        """The narrowest kernel's standard deviation in time at ``tau = 1``, s."""

    @abstractmethod
    def _start_learning(self) -> None:
        """Lay the kernels out once the demonstration's length is known."""

    @property
    def duration_(self) -> float:
        """Length of the reproduction by default, s: ``dt_ * (n_samples_ - 1)``."""
        return self.dt_ * (self.n_samples_ - 1)

    def default_times(self, tau: float = 1.0) -> np.ndarray:
        """The demonstration's sample times stretched by ``tau``, shape (n_samples,)."""
        self._check_fitted()
        return tau * self.dt_ * np.arange(self.n_samples_)

    def simulate(
        self,
        t: ArrayLike | None = None,
        y0: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float = 1.0,
        yd0: ArrayLike | None = None,
    ) -> Trajectory:
        """Reproduce the movement at times ``t``: the exact solution of eq. (1), eq. (1a).

        The model is a curve in time: any grid, fine or coarse, even or uneven, samples the
        same curve (to the first-order hold of the forcing between samples, O(step^2)).

        Parameters
        ----------
        t : array-like, shape (n_samples,), optional
            Strictly increasing times, any spacing; the movement starts at ``t[0]`` and
            times past ``tau * duration_`` show the system settling on its goal. Default: the
            demonstration's times stretched by ``tau``.
        y0, goal : array-like, shape (n_dims,) or scalar, optional
            New start and goal (default: the demonstration's).
        tau : float
            Temporal scaling: ``tau = 2`` takes twice as long.
        yd0 : array-like, shape (n_dims,), optional
            Starting velocity (default: the demonstration's, divided by ``tau``).

        Returns
        -------
        Trajectory
            Positions, velocities and accelerations, each (n_samples, n_dims).
        """
        tau, y0, goal, yd0 = self._start(tau, y0, goal, yd0)
        t = self.default_times(tau) if t is None else as_time_grid(t, name="t")
        rel = t - t[0]
        m = max(1, math.ceil(float(np.diff(rel).max()) / self._forcing_step(tau) - 1e-9))
        fine = refine(rel, m)
        f = self.forcing_term(self._phase(fine, tau), y0, goal)
        y, yd, ydd = integrate(fine, f, tau, y0, yd0, goal, self.gains)
        return Trajectory(t, y[::m], yd[::m], ydd[::m])

    def rollout(
        self,
        t: ArrayLike | None = None,
        y0: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float = 1.0,
        yd0: ArrayLike | None = None,
    ) -> np.ndarray:
        """Reproduced positions, shape (n_samples, n_dims); arguments as :meth:`simulate`."""
        return self.simulate(t=t, y0=y0, goal=goal, tau=tau, yd0=yd0).y

    def integrator(
        self,
        y0: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float = 1.0,
        yd0: ArrayLike | None = None,
    ) -> tuple[Integrator, Callable[[float], np.ndarray]]:
        """A step-by-step integrator and the forcing term as a function of time.

        Returns
        -------
        integrator : Integrator
            Started at ``y0`` with the forcing at ``t = 0``; advance it with
            ``integrator.step(forcing(t + h), h)``: the forcing *at the end* of the step.
        forcing : callable
            ``forcing(t) -> ndarray (n_dims,)``, the forcing term at time ``t`` (seconds from
            the start) for this start, goal and ``tau``.

        Examples
        --------
        >>> import numpy as np, dmpplus
        >>> t = np.linspace(0, 1, 101)
        >>> m = dmpplus.DMPPlus(10).fit(t, np.c_[np.sin(np.pi * t), t ** 2])
        >>> stepper, forcing = m.integrator()
        >>> for k in range(100):
        ...     y = stepper.step(forcing((k + 1) * 0.01), 0.01)
        >>> bool(np.abs(y - m.rollout()[-1]).max() < 1e-4)  # rollout holds f over substeps
        True
        """
        tau, y0, goal, yd0 = self._start(tau, y0, goal, yd0)
        forcing = self._forcing_at(tau, y0, goal)
        return Integrator(y0, yd0, goal, self.gains, tau, f0=forcing(0.0)), forcing

    def _forcing_at(
        self, tau: float, y0: np.ndarray, goal: np.ndarray
    ) -> Callable[[float], np.ndarray]:
        """``forcing(t) -> (n_dims,)`` at one time; formulations may provide a faster one."""

        def forcing(t: float) -> np.ndarray:
            f: np.ndarray = self.forcing_term(self._phase(np.array([float(t)]), tau), y0, goal)[0]
            return f

        return forcing

    def _start(
        self,
        tau: float,
        y0: ArrayLike | None,
        goal: ArrayLike | None,
        yd0: ArrayLike | None,
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Validated ``tau`` and start, goal and starting velocity, defaulted from the fit."""
        self._check_fitted()
        tau = check_positive(tau, "tau")
        y0 = self.y0_ if y0 is None else check_vector(y0, self.n_dims_, "y0")
        goal = self.goal_ if goal is None else check_vector(goal, self.n_dims_, "goal")
        yd0 = self.yd0_ / tau if yd0 is None else check_vector(yd0, self.n_dims_, "yd0")
        return tau, y0, goal, yd0

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the fitted model to ``path`` as JSON (atomically); see :func:`dmpplus.load`."""
        from .serialization import save

        save(self, path)

    def _check_fitted(self) -> None:
        if "weights_" not in self.__dict__:
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet: call fit(t, y) first"
            )
