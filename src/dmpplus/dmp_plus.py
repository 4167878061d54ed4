"""DMP+: truncated kernels with local biases, with a linear or an exponential phase."""

from __future__ import annotations

import math

import numpy as np

from ._base import MovementPrimitive
from ._validation import check_n_kernels, check_positive
from .canonical import ExponentialPhase, LinearPhase
from .kernels import Kernels, exponential_layout, fit_local_lines, forcing, linear_layout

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
        evenly spaced in time (see :func:`dmpplus.kernels.exponential_layout`).
    p, q : float
        Kernel width and truncation of eq. (8), ``0 < p < q``: a kernel's standard deviation is
        a ``p``-th of the spacing and it is truncated at ``q`` standard deviations.
    alpha_z : float
        Gain of eq. (1).
    beta_z : float, optional
        Gain of eq. (1), ``alpha_z / 4`` by default (critical damping).
    alpha_x : float, optional
        Exponential decay only: the phase at the end of the demonstration is
        ``exp(-alpha_x)``. Default ``min(ln 100, p (N-1) / (2 q))``: the phase falls to 0.01
        at the end, unless that would leave the last kernel's support reaching zero phase
        (``alpha_x >= p (N-1) / q``), when the forcing term would never vanish; the cap keeps
        the last kernel's support above half its centre, so that the system still reaches its
        goal with no forcing, as the linear decay does.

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
        if self.alpha_x is not None:
            return float(self.alpha_x)
        return min(math.log(100.0), self.p * (self.n_kernels - 1) / (2.0 * self.q))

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

    def _phase(self, t: np.ndarray, tau: float) -> np.ndarray:
        return self.phase_system.analytical_solution(t, tau)

    def _learn(self, x: np.ndarray, f: np.ndarray, y: np.ndarray) -> None:
        self.weights_, self.biases_ = fit_local_lines(x, f, self.kernels_)

    def forcing_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Eq. (2) at phases ``x`` (n,), shape (n, n_dims); independent of start and goal."""
        return forcing(x, self.kernels_, self.weights_, self.biases_)
