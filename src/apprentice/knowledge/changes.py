"""What changed in a knowledge base since a reader last looked: a bounded journal of its writes.

Every write of :class:`~apprentice.knowledge.store.KnowledgeBase` notes which tasks it touched
(or that it may have touched any, for raw SPARQL updates) and whether it touched the workpieces.
A reader such as the state publisher keeps the revision it has seen and asks
:meth:`ChangeLog.since` for what happened after it, so that it re-reads only the tasks that
changed instead of the whole repertoire.

>>> log = ChangeLog()
>>> start = log.revision
>>> log.note(tasks={"glue_bear"})
>>> log.since(start)
Changes(revision=1, tasks=frozenset({'glue_bear'}), workpieces=False)
>>> log.note(tasks=None)            # a raw SPARQL update: anything may have changed
>>> log.since(start).tasks is None
True
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["ChangeLog", "Changes"]


@dataclass(frozen=True)
class Changes:
    """What changed between two revisions.

    Attributes
    ----------
    revision : int
        The revision now (pass it to the next :meth:`ChangeLog.since`).
    tasks : frozenset of str or None
        Names of the tasks written; None if any task may have changed (a raw SPARQL update, or
        more writes than the journal keeps).
    workpieces : bool
        Whether a workpiece (figurine, part, alias, material) may have changed.
    """

    revision: int
    tasks: frozenset[str] | None
    workpieces: bool

    @property
    def empty(self) -> bool:
        """Whether nothing changed."""
        return self.tasks is not None and not self.tasks and not self.workpieces


class ChangeLog:
    """A thread-safe journal of the last ``size`` writes.

    Parameters
    ----------
    size : int
        Writes remembered; a reader further behind is told that anything may have changed.
    """

    def __init__(self, size: int = 4096) -> None:
        if not size > 0:
            raise ValueError(f"size must be > 0, got {size!r}")
        self._lock = threading.Lock()
        self._revision = 0
        self._entries: deque[tuple[int, frozenset[str] | None, bool]] = deque(maxlen=size)

    @property
    def revision(self) -> int:
        """Number of writes noted so far."""
        with self._lock:
            return self._revision

    def note(self, tasks: Iterable[str] | None = (), workpieces: bool = False) -> None:
        """Record one write: the task names it touched (None: possibly any) and whether it
        touched the workpieces."""
        names = None if tasks is None else frozenset(tasks)
        with self._lock:
            self._revision += 1
            self._entries.append((self._revision, names, workpieces))

    def since(self, revision: int) -> Changes:
        """What changed after ``revision`` (a revision from :attr:`revision` or a former call)."""
        with self._lock:
            now = self._revision
            if revision >= now:
                return Changes(now, frozenset(), False)
            kept = [e for e in self._entries if e[0] > revision]
            if len(kept) < now - revision:  # older writes have been forgotten
                return Changes(now, None, True)
            names: set[str] = set()
            workpieces = False
            for _, touched, wp in kept:
                workpieces = workpieces or wp
                if touched is None:
                    return Changes(now, None, True)
                names |= touched
            return Changes(now, frozenset(names), workpieces)
