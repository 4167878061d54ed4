"""What every formulation shares: fitting a demonstration and reproducing it with Euler steps."""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Self

import numpy as np
from numpy.typing import ArrayLike

from ._estimator import Estimator
from ._validation import as_time_grid, as_trajectory, check_positive, check_vector
from .exceptions import NotFittedError
from .transformation import (
    Gains,
    Integrator,
    Trajectory,
    check_sampling,
    initial_velocity,
    integrate,
    target_forcing,
)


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
        """Learn the primitive from one demonstration.

        Parameters
        ----------
        t : array-like, shape (n_samples,)
            Sample times in seconds, strictly increasing and uniformly spaced, at least 3.
        y : array-like, shape (n_samples,) or (n_samples, n_dims)
            Demonstrated positions.

        Returns
        -------
        self
        """
        self._check_params()
        t, y = as_trajectory(t, y)
        self.dt_ = float((t[-1] - t[0]) / (t.shape[0] - 1))
        self.n_samples_ = int(t.shape[0])
        self.n_dims_ = int(y.shape[1])
        check_sampling(self.dt_, self.gains)
        self.y0_ = y[0].copy()
        self.goal_ = y[-1].copy()
        self.yd0_ = initial_velocity(y, self.dt_)
        self._start_learning()
        rel = t - t[0]
        f = target_forcing(y, self.dt_, self.goal_, self.gains)
        self._learn(self._phase(rel[:-1], 1.0), f, y)
        return self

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
        """Reproduce the movement with Euler steps of the sampling of ``t``.

        Parameters
        ----------
        t : array-like, shape (n_samples,), optional
            Uniformly spaced times; only their spacing and number count (the movement starts
            at ``t[0]``). Default: the demonstration's times stretched by ``tau``.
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
        h = float(rel[-1] / (rel.shape[0] - 1))
        f = self.forcing_term(self._phase(rel, tau), y0, goal)
        y, yd, ydd = integrate(f, h, tau, y0, yd0, goal, self.gains)
        return Trajectory(t, y, yd, ydd)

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
        forcing : callable
            ``forcing(t) -> ndarray (n_dims,)``, the forcing term at time ``t`` (seconds from
            the start) for this start, goal and ``tau``.
        """
        tau, y0, goal, yd0 = self._start(tau, y0, goal, yd0)

        def forcing(t: float) -> np.ndarray:
            f: np.ndarray = self.forcing_term(self._phase(np.array([float(t)]), tau), y0, goal)[0]
            return f

        return Integrator(y0, yd0, goal, self.gains, tau), forcing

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
