"""The original DMP of Ijspeert, Nakanishi, Hoffmann, Pastor and Schaal (2013)."""

from __future__ import annotations

import numpy as np

from ._base import MovementPrimitive
from ._validation import check_n_kernels, check_positive
from .canonical import ExponentialPhase

#: Below this |g - y0| (relative to the movement's extent) a dimension's forcing is not scaled.
AMPLITUDE_RTOL = 1e-6


class ClassicDMP(MovementPrimitive):
    """Discrete DMP with untruncated Gaussian kernels and weights only [1]_.

    .. math::

        \\tau^2 \\ddot y = \\alpha_z (\\beta_z (g - y) - \\tau \\dot y) + f(x), \\quad
        f(x) = \\frac{\\sum_i \\psi_i(x) w_i}{\\sum_i \\psi_i(x)}\\, x\\, (g - y_0), \\quad
        \\psi_i(x) = \\exp\\left(-h_i (x - c_i)^2\\right)

    with the exponential canonical system :math:`\\tau \\dot x = -\\alpha_x x` in the
    demonstration's normalised time (the phase falls to ``exp(-alpha_x)`` at its end), the
    usual centres ``c_i = exp(-alpha_x (i-1)/(N-1))`` and ``alpha_x = alpha_z / 3``. Widths
    follow the common convention that neighbouring kernels cross where they are
    ``exp(-1)`` high at the next centre, ``h_i = 1 / (c_{i+1} - c_i)^2`` with the last width
    repeating the one before it (as in dfki-ric/movement_primitives). Each weight is learned by
    locally weighted regression, eq. (2.14) of [1]_, on the same discrete target as DMP+ (see
    :mod:`dmpplus.transformation`), so that the formulations differ only in their forcing terms.

    **When g == y0.** The amplitude factor ``g - y0`` makes the forcing term vanish in a
    dimension whose start and goal coincide (a closed curve, or a dimension that returns to its
    start), and amplifies noise when they nearly coincide. As recommended in the literature
    ([1]_ section 2.1.4; [2]_), such a dimension (``|g - y0|`` below ``1e-6`` times the
    movement's extent in that dimension) is learned and reproduced with an amplitude of 1: its
    forcing term is not scaled, and a new goal or start simply shifts its attractor.
    ``amplitude_scaled_`` records, per dimension, which rule is in use.

    Parameters
    ----------
    n_kernels : int
        ``N``, at least 2.
    alpha_z : float
    beta_z : float, optional
        ``alpha_z / 4`` by default.
    alpha_x : float, optional
        ``alpha_z / 3`` by default.

    Attributes
    ----------
    centers_, widths_ : ndarray, shape (n_kernels,)
    weights_ : ndarray, shape (n_kernels, n_dims_)
    amplitude_scaled_ : ndarray of bool, shape (n_dims_,)
    y0_, goal_, yd0_, dt_, duration_, n_samples_
        As for :class:`dmpplus.DMPPlus`.

    References
    ----------
    .. [1] A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
       primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
       328-373, 2013.
    .. [2] H. Hoffmann, P. Pastor, D.-H. Park, S. Schaal, "Biologically-inspired dynamical
       systems for movement generation: automatic real-time goal adaptation and obstacle
       avoidance", ICRA 2009.
    """

    def __init__(
        self,
        n_kernels: int = 20,
        alpha_z: float = 25.0,
        beta_z: float | None = None,
        alpha_x: float | None = None,
    ):
        super().__init__(n_kernels=n_kernels, alpha_z=alpha_z, beta_z=beta_z)
        self.alpha_x = alpha_x

    @property
    def alpha_x_(self) -> float:
        """Decay rate in use, ``alpha_z / 3`` unless given."""
        return self.gains.alpha_z / 3.0 if self.alpha_x is None else float(self.alpha_x)

    def _check_params(self) -> None:
        check_n_kernels(self.n_kernels)
        self.gains  # noqa: B018 -- validates alpha_z and beta_z
        if self.alpha_x is not None:
            check_positive(self.alpha_x, "alpha_x")

    def _start_learning(self) -> None:
        self.centers_ = np.exp(-self.alpha_x_ * np.linspace(0.0, 1.0, self.n_kernels))
        widths = np.empty(self.n_kernels)
        widths[:-1] = 1.0 / np.diff(self.centers_) ** 2
        widths[-1] = widths[-2]
        self.widths_ = widths

    def _check_demonstrations(self, n_demos: int) -> None:
        if n_demos != 1:
            raise ValueError(
                f"ClassicDMP learns from one demonstration, got {n_demos}: its forcing is "
                "scaled by each demonstration's g - y0; use DMPPlus for several"
            )

    def _kernel_time_scale(self) -> float:
        sigma = 1.0 / np.sqrt(2.0 * self.widths_)  # psi = exp(-h (x - c)^2)
        return float((sigma / (self.alpha_x_ * self.centers_)).min()) * self.duration_

    def _phase(self, t: np.ndarray, tau: float) -> np.ndarray:
        return ExponentialPhase(self.duration_, self.alpha_x_).analytical_solution(t, tau)

    def _activations(self, x: np.ndarray) -> np.ndarray:
        """Normalised activations, shape (n, n_kernels)."""
        psi = np.exp(-self.widths_ * (x[:, None] - self.centers_) ** 2)
        return psi / (psi.sum(axis=1, keepdims=True) + np.finfo(float).tiny)

    def _amplitude(self, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Per-dimension scaling of the forcing term, shape (n_dims,)."""
        return np.where(self.amplitude_scaled_, goal - y0, 1.0)

    def _learn(self, x: np.ndarray, f: np.ndarray, y: np.ndarray) -> None:
        extent = np.ptp(y, axis=0)
        self.amplitude_scaled_ = np.abs(self.goal_ - self.y0_) > AMPLITUDE_RTOL * extent
        s = x[:, None] * self._amplitude(self.y0_, self.goal_)  # (n, n_dims)
        psi = np.exp(-self.widths_ * (x[:, None] - self.centers_) ** 2)  # (n, N)
        numerator = psi.T @ (s * f)
        denominator = psi.T @ (s * s)
        self.weights_ = np.divide(
            numerator, denominator, out=np.zeros_like(numerator), where=denominator > 0
        )

    def forcing_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The forcing term at phases ``x`` (n,) for start ``y0`` and goal, (n, n_dims)."""
        return (self._activations(x) @ self.weights_) * x[:, None] * self._amplitude(y0, goal)
