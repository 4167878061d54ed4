"""The movement-learning methods the experiments compare, behind one ``fit``/``rollout`` API.

Each method is a factory ``make(n_kernels) -> model`` whose model has ``fit(t, y) -> model`` and
``rollout() -> array (P, D)`` at the demonstration's times: the ``dmpplus`` models as they are,
the peers through :mod:`apprentice.experiments.peers`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

import dmpplus
from apprentice.experiments import peers

__all__ = ["METHODS", "Method", "Model", "available_methods"]


class Model(Protocol):
    """What the experiments need of a movement model: fit a demonstration, reproduce it."""

    def fit(self, t: np.ndarray, y: np.ndarray) -> Any:
        """Learn from times (P,) and positions (P, D)."""
        ...

    def rollout(self) -> np.ndarray:
        """The reproduction at the demonstration's times, shape (P, D)."""
        ...


@dataclass(frozen=True)
class Method:
    """One formulation or peer library.

    Attributes
    ----------
    name : str
        Key used in ``results.json``.
    label : str
        Name in tables and plots.
    make : callable
        ``make(n_kernels)`` returns an unfitted model.
    ours : bool
        True for the formulations of ``dmpplus``, False for peer libraries.
    """

    name: str
    label: str
    make: Callable[[int], Model]
    ours: bool


def _dmpplus(decay: str) -> Callable[[int], Model]:
    def make(n_kernels: int) -> Model:
        return dmpplus.DMPPlus(n_kernels=n_kernels, decay=decay)

    return make


def _classic(n_kernels: int) -> Model:
    return dmpplus.ClassicDMP(n_kernels=n_kernels)


def _peer(name: str) -> Callable[[int], Model]:
    def make(n_kernels: int) -> Model:
        return peers.make_peer(name, n_kernels)

    return make


#: every method, in the order of the tables
METHODS: dict[str, Method] = {
    "dmpplus_linear": Method("dmpplus_linear", "DMP+ linear", _dmpplus("linear"), True),
    "dmpplus_exponential": Method(
        "dmpplus_exponential", "DMP+ exponential", _dmpplus("exponential"), True
    ),
    "classic": Method("classic", "original DMP", _classic, True),
    "movement_primitives": Method(
        "movement_primitives", "movement_primitives DMP", _peer("movement_primitives"), False
    ),
    "pydmps": Method("pydmps", "pydmps DMPs_discrete", _peer("pydmps"), False),
}


def available_methods() -> tuple[list[Method], list[str]]:
    """The methods that can run here, and the names of the peers that are not installed."""
    found = peers.available_peers()
    missing = [name for name, version in found.items() if version is None]
    return [m for m in METHODS.values() if m.name not in missing], missing
