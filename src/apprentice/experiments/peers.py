"""Adapters that fit and roll out the DMPs of other libraries on the same data as ours.

Two peers, both optional dependencies (``pip install apprentice[peers]``):

``movement_primitives``
    dfki-ric/movement_primitives, ``movement_primitives.dmp.DMP``: ``DMP(n_dims, execution_time,
    dt, n_weights_per_dim)``, ``imitate(T, Y)`` then ``open_loop()``, with its default integrator
    (RK4 in Cython when built). Times are shifted to start at 0 (its forcing term assumes it).
``pydmps``
    studywolf/pydmps, ``pydmps.dmp_discrete.DMPs_discrete``: ``DMPs_discrete(n_dmps, n_bfs, dt)``,
    ``imitate_path(y_des)`` then ``rollout()``. pydmps always runs a discrete movement in one unit
    of its own time (``run_time`` = 1), so a demonstration of ``P`` samples is given the step
    ``dt = 1 / (P - 1)``: step ``k`` of its rollout is sample ``k`` of the demonstration, whatever
    the demonstration's duration in seconds. Its rollout returns the states after each step, so
    the start ``y0`` is prepended to align it with the demonstration's sample times.

Both adapters have the same small API as the ``dmpplus`` models: ``fit(t, y)`` returns the
adapter, ``rollout()`` returns an array of shape (n_samples, n_dims) at the demonstration's sample
times, so fit and rollout can be timed separately. :func:`fit_rollout` does both.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable

import numpy as np

__all__ = [
    "PEERS",
    "MovementPrimitivesCartesianDMP",
    "MovementPrimitivesDMP",
    "PeerNotInstalledError",
    "PyDMPsDiscrete",
    "available_peers",
    "fit_rollout",
    "make_peer",
]


class PeerNotInstalledError(ImportError):
    """A peer library that is asked for but not installed."""


def _as_demo(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if t.ndim != 1 or y.ndim != 2 or len(t) != len(y):
        raise ValueError(
            f"t must have shape (P,) and y (P, D) with the same P, got {t.shape} and {y.shape}"
        )
    if len(t) < 3:
        raise ValueError(f"need at least 3 samples, got {len(t)}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, y


def _check_kernels(n_kernels: int) -> int:
    if int(n_kernels) != n_kernels or n_kernels < 2:
        raise ValueError(f"n_kernels must be an integer >= 2, got {n_kernels!r}")
    return int(n_kernels)


class MovementPrimitivesDMP:
    """``movement_primitives.dmp.DMP`` behind ``fit(t, y)`` / ``rollout()``.

    Parameters
    ----------
    n_kernels : int
        ``n_weights_per_dim``.
    """

    library = "movement_primitives"

    def __init__(self, n_kernels: int = 20) -> None:
        self.n_kernels = n_kernels

    def fit(self, t, y) -> MovementPrimitivesDMP:
        """Imitate the demonstration ``t``: (P,), ``y``: (P,) or (P, D)."""
        from movement_primitives.dmp import DMP

        t, y = _as_demo(t, y)
        n = _check_kernels(self.n_kernels)
        self.t_ = t
        times = t - t[0]
        self.dmp_ = DMP(
            n_dims=y.shape[1],
            execution_time=float(times[-1]),
            dt=float(times[1] - times[0]),
            n_weights_per_dim=n,
        )
        self.dmp_.imitate(times, y)
        return self

    def rollout(self) -> np.ndarray:
        """Open-loop reproduction, array of shape (P, D) at the demonstration's times."""
        times, Y = self.dmp_.open_loop()
        want = self.t_ - self.t_[0]
        if len(times) >= len(want) and np.allclose(times[: len(want)], want, atol=1e-9):
            return np.array(Y[: len(want)])
        # open_loop steps with arange(0, T + dt, dt): interpolate if rounding moved a sample
        return np.column_stack([np.interp(want, times, Y[:, d]) for d in range(Y.shape[1])])


class MovementPrimitivesCartesianDMP:
    """``movement_primitives.dmp.CartesianDMP`` behind ``fit(t, y)`` / ``rollout()``.

    Poses ``y`` (P, 7): position then unit quaternion ``w, x, y, z`` (its convention and ours).
    Its default integration step ``int_dt = 1 ms`` and its Cython quaternion step are used.

    Parameters
    ----------
    n_kernels : int
        ``n_weights_per_dim`` (for every position and rotation dimension).
    """

    library = "movement_primitives"

    def __init__(self, n_kernels: int = 20) -> None:
        self.n_kernels = n_kernels

    def fit(self, t, y) -> MovementPrimitivesCartesianDMP:
        """Imitate the poses ``y`` (P, 7) at times ``t`` (P,)."""
        from movement_primitives.dmp import CartesianDMP

        t, y = _as_demo(t, y)
        if y.shape[1] != 7:
            raise ValueError(f"y must have shape (P, 7), got {y.shape}")
        n = _check_kernels(self.n_kernels)
        self.t_ = t
        times = t - t[0]
        self.dmp_ = CartesianDMP(
            execution_time=float(times[-1]), dt=float(times[1] - times[0]), n_weights_per_dim=n
        )
        self.dmp_.imitate(times, y)
        self.dmp_.configure(start_y=y[0], goal_y=y[-1])
        return self

    def rollout(self) -> np.ndarray:
        """Open-loop reproduction, array of shape (P, 7) at the demonstration's times."""
        times, Y = self.dmp_.open_loop()
        n = len(self.t_)
        if len(times) < n or not np.allclose(times[:n], self.t_ - self.t_[0], atol=1e-9):
            raise RuntimeError("CartesianDMP.open_loop did not return the demonstration's times")
        return np.array(Y[:n])


class PyDMPsDiscrete:
    """``pydmps.dmp_discrete.DMPs_discrete`` behind ``fit(t, y)`` / ``rollout()``.

    Parameters
    ----------
    n_kernels : int
        ``n_bfs``.
    """

    library = "pydmps"

    def __init__(self, n_kernels: int = 20) -> None:
        self.n_kernels = n_kernels

    def fit(self, t, y) -> PyDMPsDiscrete:
        """Imitate the demonstration ``t``: (P,), ``y``: (P,) or (P, D)."""
        from pydmps.dmp_discrete import DMPs_discrete

        t, y = _as_demo(t, y)
        n = _check_kernels(self.n_kernels)
        steps = len(t) - 1
        dt = 1.0 / steps
        while int(1.0 / dt) < steps:  # pydmps takes int(run_time / dt) steps
            dt = np.nextafter(dt, 0.0)
        self.n_samples_ = len(t)
        self.dmp_ = DMPs_discrete(n_dmps=y.shape[1], n_bfs=n, dt=float(dt))
        self.dmp_.imitate_path(y_des=y.T.copy())
        return self

    def rollout(self) -> np.ndarray:
        """Reproduction, array of shape (P, D) at the demonstration's sample times."""
        y_track, _, _ = self.dmp_.rollout()
        out = np.vstack([self.dmp_.y0[None, :], y_track])
        return out[: self.n_samples_]


#: peer name -> adapter class
PEERS: dict[str, type] = {
    "movement_primitives": MovementPrimitivesDMP,
    "pydmps": PyDMPsDiscrete,
}

_DISTRIBUTIONS = {"movement_primitives": "movement-primitives", "pydmps": "pydmps"}


def available_peers() -> dict[str, str | None]:
    """Which peers are installed.

    Returns
    -------
    dict
        Peer name -> installed version string, or None when the library cannot be imported.
    """
    found: dict[str, str | None] = {}
    for name in PEERS:
        try:
            importlib.import_module(name)
        except ImportError:
            found[name] = None
            continue
        try:
            found[name] = importlib.metadata.version(_DISTRIBUTIONS[name])
        except importlib.metadata.PackageNotFoundError:
            found[name] = "unknown"
    return found


def make_peer(name: str, n_kernels: int = 20):
    """An unfitted adapter for peer ``name`` with ``n_kernels`` basis functions.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`PEERS`.
    PeerNotInstalledError
        If the library is not installed.
    """
    try:
        cls: Callable = PEERS[name]
    except KeyError:
        raise ValueError(f"unknown peer {name!r}; known: {sorted(PEERS)}") from None
    try:
        importlib.import_module(name)
    except ImportError as exc:
        raise PeerNotInstalledError(
            f"peer {name!r} is not installed (pip install 'apprentice[peers]')"
        ) from exc
    return cls(n_kernels=n_kernels)


def fit_rollout(name: str, t, y, n_kernels: int = 20) -> np.ndarray:
    """Fit peer ``name`` on ``(t, y)`` and reproduce it.

    Parameters
    ----------
    name : str
        ``"movement_primitives"`` or ``"pydmps"``.
    t : array, shape (P,)
        Sample times, seconds, uniform.
    y : array, shape (P,) or (P, D)
        Demonstration.
    n_kernels : int
        Number of basis functions per dimension.

    Returns
    -------
    array, shape (P, D)
        The peer's reproduction at the demonstration's sample times.
    """
    return make_peer(name, n_kernels).fit(t, y).rollout()
