"""DMP+: truncated kernels with local biases, with a linear or an exponential phase."""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable

import numpy as np

from ._base import MovementPrimitive
from ._validation import check_n_kernels, check_positive
from .canonical import ExponentialPhase, LinearPhase
from .kernels import (
    EPSILON,
    TRUNCATION_SLACK,
    Kernels,
    exponential_layout,
    fit_local_lines,
    forcing,
    linear_layout,
)
from .stop import Stop
from .transformation import integrate

DECAYS = ("linear", "exponential")


class DMPPlus(MovementPrimitive):
    """Dynamic Movement Primitive Plus (Wang et al. 2016; Wu et al.).

    Eq. (1) driven by the forcing term of eq. (2): a normalised mixture of local lines
    ``w_i x + b_i`` under truncated Gaussian kernels, eq. (3), each line learned by locally
    weighted regression on the target forcing term. One transformation system per dimension,
    all sharing one phase.

    Parameters
    ----------
    n_kernels : int
        ``N``, at least 2.
    decay : {"linear", "exponential"}
        The canonical system: ``"linear"``, eq. (6), the paper's contribution, with kernels
        laid out by eq. (8); or ``"exponential"``, eq. (4), the earlier DMP+, with kernels
        that have the same support in time as the linear layout's (eq. 8' of
        :func:`dmpplus.kernels.exponential_layout`).
    p, q : float
        Kernel width and truncation of eq. (8), ``0 < p < q``: a kernel's standard deviation is
        a ``p``-th of the spacing and it is truncated at ``q`` standard deviations.
    alpha_z : float
        Gain of eq. (1).
    beta_z : float, optional
        Gain of eq. (1), ``alpha_z / 4`` by default (critical damping).
    alpha_x : float, optional
        Exponential decay only: the phase at the end of the demonstration is
        ``exp(-alpha_x)``; ``ln 100`` by default (0.01 at the end). Any value works: after the
        end the forcing is a stop (:mod:`dmpplus.stop`), so no kernel needs to switch off
        before it (an earlier cap, ``alpha_x <= p (N-1) / (2 q)``, ensured that).

    Attributes
    ----------
    centers_, widths_, radii_ : ndarray, shape (n_kernels_,)
        Kernel centres ``c``, inverse variances ``h`` and truncation radii ``theta``.
    weights_, biases_ : ndarray, shape (n_kernels_, n_dims_)
        Slopes ``w`` and intercepts ``b`` of the local lines.
    phase_period_ : float
        ``T`` of the canonical system (seconds for the phase to fall by one).
    phase_start_ : float
        Phase at the start of the movement (1 unless the model was scaled to the right).
    y0_, goal_, yd0_ : ndarray, shape (n_dims_,)
        Start, goal and starting velocity.
    dt_, duration_, n_samples_ : float, float, int
        Sampling step, length and sample count of the reproduction by default.
    mse_ : float
        Set by :func:`dmpplus.select_n_kernels`: the reproduction MSE, eq. (7).
    relearned_kernels_ : ndarray of int
        Set by :func:`dmpplus.join` and :func:`dmpplus.insert`: the kernels they re-learned.
    new_kernels_ : ndarray of int
        Set by :func:`dmpplus.insert`: the kernels it laid over the new segment.

    Examples
    --------
    >>> import numpy as np, dmpplus
    >>> t = np.linspace(0, 1, 101)
    >>> y = np.c_[np.sin(np.pi * t), t ** 2]
    >>> m = dmpplus.DMPPlus(n_kernels=10).fit(t, y)
    >>> bool(dmpplus.mse(y, m.rollout()) < 1e-6)
    True
    """

    centers_: np.ndarray
    widths_: np.ndarray
    radii_: np.ndarray
    biases_: np.ndarray
    phase_period_: float
    phase_start_: float
    relearned_kernels_: np.ndarray
    new_kernels_: np.ndarray

    def __init__(
        self,
        n_kernels: int = 10,
        decay: str = "linear",
        p: float = 2.0,
        q: float = 3.0,
        alpha_z: float = 25.0,
        beta_z: float | None = None,
        alpha_x: float | None = None,
    ):
        super().__init__(n_kernels=n_kernels, alpha_z=alpha_z, beta_z=beta_z)
        self.decay = decay
        self.p = p
        self.q = q
        self.alpha_x = alpha_x

    def _check_params(self) -> None:
        check_n_kernels(self.n_kernels)
        if self.decay not in DECAYS:
            raise ValueError(f"decay must be one of {DECAYS}, got {self.decay!r}")
        p, q = check_positive(self.p, "p"), check_positive(self.q, "q")
        if p >= q:
            raise ValueError(
                f"p must be smaller than q (a kernel reaches q/p spacings), got p={p}, q={q}"
            )
        self.gains  # noqa: B018 -- validates alpha_z and beta_z
        if self.alpha_x is not None:
            check_positive(self.alpha_x, "alpha_x")

    @property
    def alpha_x_(self) -> float:
        """Decay rate of the exponential phase in use (see ``alpha_x``)."""
        return math.log(100.0) if self.alpha_x is None else float(self.alpha_x)

    @property
    def kernels_(self) -> Kernels:
        """The fitted kernels (:class:`NotFittedError` before :meth:`fit`)."""
        return Kernels(self.centers_, self.widths_, self.radii_)

    @property
    def n_kernels_(self) -> int:
        """Number of kernels of the fitted model (differs from ``n_kernels`` after surgery)."""
        return int(self.centers_.shape[0])

    @property
    def phase_system(self) -> LinearPhase | ExponentialPhase:
        """The canonical system of the fitted model."""
        if self.decay == "linear":
            return LinearPhase(self.phase_period_, self.phase_start_)
        return ExponentialPhase(self.phase_period_, self.alpha_x_, self.phase_start_)

    def _start_learning(self) -> None:
        self.phase_period_ = self.duration_
        self.phase_start_ = 1.0
        n, p, q = self.n_kernels, float(self.p), float(self.q)
        if self.decay == "linear":
            k = linear_layout(n, p, q)
        else:
            k = exponential_layout(n, p, q, self.alpha_x_)
        self.centers_, self.widths_, self.radii_ = k.centers, k.widths, k.radii

    def _kernel_time_scale(self) -> float:
        sigma = 1.0 / np.sqrt(self.widths_)  # in phase
        if self.decay == "linear":
            return float(sigma.min()) * self.phase_period_
        rate = self.alpha_x_ * np.abs(self.centers_)  # |dx/dt| T at each centre
        return float((sigma / np.maximum(rate, 1e-300)).min()) * self.phase_period_

    def _phase(self, t: np.ndarray, tau: float) -> np.ndarray:
        return self.phase_system.analytical_solution(t, tau)

    def _learn(self, x: np.ndarray, f: np.ndarray, y: np.ndarray) -> None:
        self.weights_, self.biases_ = fit_local_lines(x, f, self.kernels_)

    @property
    def end_phase_(self) -> float:
        """The phase at the end of the movement, ``T`` seconds after its start (``tau = 1``)."""
        if self.decay == "linear":
            return 0.0
        return self.phase_start_ * math.exp(-self.alpha_x_)

    def forcing_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Eq. (2) at phases ``x`` (n,) up to the end, then a stop, eq. (2a); (n, n_dims).

        After the end (phase below :attr:`end_phase_`) the forcing brings the system to rest
        on the goal and then vanishes: see :class:`dmpplus.stop.Stop`. Up to the end it is
        independent of start and goal.
        """
        moving = int(np.searchsorted(-x, -self.end_phase_, side="right"))  # x non-increasing
        if moving == x.shape[0]:
            return forcing(x, self.kernels_, self.weights_, self.biases_)
        f = np.empty((x.shape[0], self.n_dims_))
        f[:moving] = forcing(x[:moving], self.kernels_, self.weights_, self.biases_)
        s = self._time_past_end(x[moving:]) * self.phase_period_
        f[moving:] = self.stop(y0, goal).forcing(s)
        return f

    def stop(self, y0: np.ndarray, goal: np.ndarray) -> Stop:
        """How the movement from ``y0`` to ``goal`` comes to rest after its end, eq. (2a)."""
        t = self.default_times(1.0)
        x = np.maximum(self._phase(t, 1.0), self.end_phase_)
        f = forcing(x, self.kernels_, self.weights_, self.biases_)
        y, yd, ydd = integrate(t, f, 1.0, y0, self.yd0_, goal, self.gains)
        return Stop.plan(
            y[-1] - goal, yd[-1], ydd[-1], float(np.linalg.norm(ydd, axis=1).max()), self.gains
        )

    def _forcing_at(
        self, tau: float, y0: np.ndarray, goal: np.ndarray
    ) -> Callable[[float], np.ndarray]:
        """``forcing(t)`` for real-time loops: a few microseconds a call (see ``integrator``).

        The kernels active at one phase are a run of consecutive kernels wherever both ends
        of the supports grow with the centres (every layout and surgery of this library); the
        run is found by bisection and only its kernels are evaluated.
        """
        order = np.argsort(self.centers_, kind="stable")
        c, h = self.centers_[order], self.widths_[order]
        reach = self.radii_[order] * (1.0 + TRUNCATION_SLACK)
        lo, hi = c - reach, c + reach
        if np.any(np.diff(lo) < 0) or np.any(np.diff(hi) < 0):
            return super()._forcing_at(tau, y0, goal)
        w, b = self.weights_[order], self.biases_[order]
        lo_list, hi_list = lo.tolist(), hi.tolist()
        c_list, nh_list = c.tolist(), (-0.5 * h).tolist()
        x_end, start, rate = self.end_phase_, self.phase_start_, 1.0 / (tau * self.phase_period_)
        linear = self.decay == "linear"
        alpha = self.alpha_x_
        zero = np.zeros(self.n_dims_)
        stacked: dict[tuple[int, int], np.ndarray] = {}  # [w_i..w_j; b_i..b_j] of each run
        stop: list[Stop] = []
        exp = math.exp

        def forcing(t: float) -> np.ndarray:
            x = start - t * rate if linear else start * math.exp(-alpha * t * rate)
            if x < x_end:
                if not stop:
                    stop.append(self.stop(y0, goal))
                past = self._time_past_end(np.array([x])) * self.phase_period_
                after: np.ndarray = stop[0].forcing(past)[0]
                return after
            i, j = bisect.bisect_left(hi_list, x), bisect.bisect_right(lo_list, x)
            if i >= j:
                return zero.copy()
            psi = [exp(nh_list[k] * (x - c_list[k]) ** 2) for k in range(i, j)]
            scale = 1.0 / (sum(psi) + EPSILON)
            xs = x * scale
            run = stacked.get((i, j))
            if run is None:
                run = stacked[(i, j)] = np.vstack([w[i:j], b[i:j]])
            f: np.ndarray = np.dot([p * xs for p in psi] + [p * scale for p in psi], run)
            return f

        return forcing

    def _time_past_end(self, x: np.ndarray) -> np.ndarray:
        """Time past the end at phases ``x`` below :attr:`end_phase_`, in units of ``tau T``."""
        if self.decay == "linear":
            past: np.ndarray = self.end_phase_ - x
        else:
            past = np.log(self.end_phase_ / np.maximum(x, 1e-300)) / self.alpha_x_
        return past
