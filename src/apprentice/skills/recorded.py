"""Recorded demonstrations: a :class:`~apprentice.skills.protocols.DemonstrationSource` without a
robot, from CSV files or synthesised along the figurines' outlines."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import FIGURINES, Figurine, figurine
from apprentice.robot.profiles import minimum_jerk

if TYPE_CHECKING:
    from apprentice.knowledge import KnowledgeBase

__all__ = ["RecordedDemonstrations", "TracedDemonstrations", "workpiece_outline"]


def _minimum_jerk_times(path: np.ndarray, speed_mm_s: float, rate_hz: float) -> np.ndarray:
    """Sample a path as an operator's hand would move along it: minimum-jerk timing of the arc
    length, at mean speed ``speed_mm_s``; returns positions, shape (n, 3), at ``rate_hz``."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    duration = s[-1] / speed_mm_s
    n = max(3, round(duration * rate_hz) + 1)
    arc = s[-1] * minimum_jerk(np.linspace(0.0, 1.0, n))
    return np.column_stack([np.interp(arc, s, path[:, k]) for k in range(path.shape[1])])


class RecordedDemonstrations:
    """A :class:`DemonstrationSource` of recorded demonstrations, looked up by label.

    Parameters
    ----------
    demonstrations : iterable of Demonstration
        The recordings; each is found by its ``label``.
    """

    def __init__(self, demonstrations: Iterable[Demonstration]):
        self._by_label: dict[str, Demonstration] = {}
        for demo in demonstrations:
            if not demo.label:
                raise ValueError("every recorded demonstration needs a label")
            self._by_label[demo.label] = demo

    @classmethod
    def from_directory(cls, directory: str | os.PathLike) -> RecordedDemonstrations:
        """Every ``*.csv`` demonstration of ``directory`` (see ``Demonstration.load_csv``)."""
        files = sorted(Path(directory).glob("*.csv"))
        if not files:
            raise FileNotFoundError(f"no demonstration CSV files in {directory}")
        return cls(Demonstration.load_csv(f) for f in files)

    @classmethod
    def synthetic(
        cls,
        speed_mm_s: float = 40.0,
        rate_hz: float = 50.0,
        heads_from: Mapping[str, str] | None = None,
    ) -> RecordedDemonstrations:
        """Demonstrations traced along the figurines' outlines (``apprentice.robot.figurines``).

        For each figurine F: ``"F"``, the whole closed outline traced counter-clockwise from the
        bottom centre with minimum-jerk timing at ``speed_mm_s`` mean speed, sampled at
        ``rate_hz``; and ``"F/head"``, its head alone. ``heads_from`` maps a figurine to
        another whose head its ``"F/head"`` demonstration shows instead (the bear re-taught with
        the rabbit's long ears, say), so that adaptation visibly changes a learned task.
        """
        heads_from = dict(heads_from or {})
        demos = []
        for name in FIGURINES:
            demos.append(_traced(figurine(name).path_3d("outline"), name, speed_mm_s, rate_hz))
            head = figurine(heads_from.get(name, name)).path_3d("head")
            demos.append(_traced(head, f"{name}/head", speed_mm_s, rate_hz))
        return cls(demos)

    @property
    def labels(self) -> list[str]:
        """Labels of the recordings."""
        return sorted(self._by_label)

    def record(self, label: str) -> Demonstration:
        """The recording labelled ``label``.

        Raises
        ------
        KeyError
            Naming the labels there are, if there is none with this label.
        """
        try:
            return self._by_label[label]
        except KeyError:
            raise KeyError(
                f"no recorded demonstration {label!r}; recorded: {self.labels}"
            ) from None


def _traced(path: np.ndarray, label: str, speed_mm_s: float, rate_hz: float) -> Demonstration:
    """A demonstration along ``path`` (mm, shape (n, 3)) as an operator's hand would trace it."""
    position = _minimum_jerk_times(path, speed_mm_s, rate_hz)
    return Demonstration(t=np.arange(len(position)) / rate_hz, position=position, label=label)


def workpiece_outline(kb: KnowledgeBase, name: str) -> Figurine:
    """The outline of workpiece ``name``: a shipped figurine's from code, any other's from the
    outline description stored with it in the knowledge base.

    Raises
    ------
    KeyError
        If the workpiece has no outline (unknown, or stored without one).
    """
    if name in FIGURINES:
        return figurine(name)
    text = kb.figurine_geometry(name)
    if text is None:
        raise KeyError(f"workpiece {name!r} has no outline in the knowledge base")
    return Figurine.from_description(name, json.loads(text))


class TracedDemonstrations:
    """A :class:`~apprentice.skills.protocols.DemonstrationSource` tracing any workpiece's
    outline on demand.

    ``record("cat")`` traces the whole outline of ``outline("cat")``, ``record("cat/head")`` its
    head alone, with minimum-jerk timing at ``speed_mm_s`` mean speed sampled at ``rate_hz``
    (as :meth:`RecordedDemonstrations.synthetic`, for workpieces added as data).

    Parameters
    ----------
    outline : callable
        Workpiece name -> its :class:`~apprentice.robot.figurines.Figurine` (raising KeyError
        if there is none), e.g. ``functools.partial(workpiece_outline, kb)``.
    speed_mm_s, rate_hz : float
    """

    def __init__(
        self,
        outline: Callable[[str], Figurine],
        speed_mm_s: float = 40.0,
        rate_hz: float = 50.0,
    ):
        self.outline = outline
        self.speed_mm_s = speed_mm_s
        self.rate_hz = rate_hz

    def record(self, label: str) -> Demonstration:
        """The traced demonstration of ``"<workpiece>"`` or ``"<workpiece>/<part>"``.

        Raises
        ------
        KeyError
            If the workpiece has no outline or the part is not a single path of it.
        """
        name, _, part = label.partition("/")
        shape = self.outline(name)
        try:
            path = shape.path_3d(part or "outline")
        except ValueError as exc:
            raise KeyError(str(exc)) from None
        return _traced(path, label, self.speed_mm_s, self.rate_hz)
