"""The original DMP of Ijspeert, Nakanishi, Hoffmann, Pastor and Schaal (2013)."""

from __future__ import annotations

import numpy as np

from ._base import MovementPrimitive
from ._validation import check_n_kernels, check_positive
from .canonical import ExponentialPhase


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

    **When g ~ y0.** The original forcing term is scaled by ``g - y0``, so it vanishes in a
    dimension whose start and goal coincide (a closed curve) and is amplified without bound
    when they nearly coincide: the weights are divided by ``g - y0`` in learning and multiplied
    by the new ``g - y0`` in reproduction, so a goal moved by a hair rescales the whole shape.
    This model follows the known fix of Hoffmann et al. [2]_ (the formulation Pastor et al.
    use too): the learned term is not scaled by ``g - y0`` but by a constant, the
    demonstration's extent in each dimension ``A`` (so the weights are unit-free), and the
    spring's pull towards a new goal is let in gradually with the phase,

    .. math:: f(x, y_0, g) = \\frac{\\sum_i \\psi_i(x) w_i}{\\sum_i \\psi_i(x)}\\, x\\, A
              - \\alpha_z \\beta_z (g - y_0)\\, x

    With the demonstration's own start and goal this reproduces exactly what the original
    scaling does (locally weighted regression is linear and the extra term is represented
    exactly); a new goal changes the movement continuously, by no more than it moves.
    ``amplitude_`` holds ``A``.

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
    amplitude_ : ndarray, shape (n_dims_,)
        ``A``, the demonstration's extent per dimension (1 where a dimension does not move).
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

    centers_: np.ndarray
    widths_: np.ndarray
    amplitude_: np.ndarray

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
        normalised: np.ndarray = psi / (psi.sum(axis=1, keepdims=True) + np.finfo(float).tiny)
        return normalised

    def _goal_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The gradual pull towards the goal, ``alpha_z beta_z (g - y0) x``, (n, n_dims)."""
        g = self.gains
        term: np.ndarray = g.alpha_z * g.beta_z * x[:, None] * (goal - y0)
        return term

    def _learn(self, x: np.ndarray, f: np.ndarray, y: np.ndarray) -> None:
        extent = np.ptp(y, axis=0)
        self.amplitude_ = np.where(extent > 0, extent, 1.0)
        f = f + self._goal_term(x, self.y0_, self.goal_)
        s = x[:, None] * self.amplitude_  # (n, n_dims)
        psi = np.exp(-self.widths_ * (x[:, None] - self.centers_) ** 2)  # (n, N)
        numerator = psi.T @ (s * f)
        denominator = psi.T @ (s * s)
        self.weights_ = np.divide(
            numerator, denominator, out=np.zeros_like(numerator), where=denominator > 0
        )

    def forcing_term(self, x: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The forcing term at phases ``x`` (n,) for start ``y0`` and goal, (n, n_dims)."""
        learned = (self._activations(x) @ self.weights_) * x[:, None] * self.amplitude_
        f: np.ndarray = learned - self._goal_term(x, y0, goal)
        return f
