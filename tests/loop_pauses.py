"""How long the event loop is held up: a ticker that wakes every few milliseconds and records
the gaps between its wake-ups (the longest is the longest time the loop could not run anything
else, a STOP from the station among it)::

    async with LoopPauses() as pauses:
        ...  # the work under test
    pauses.longest  # s
"""

from __future__ import annotations

import asyncio
import time

__all__ = ["LoopPauses"]


class LoopPauses:
    """Records the gaps between wake-ups of a ticker on the running loop (an async context).

    Parameters
    ----------
    period_s : float
        The ticker's sleep, s: the resolution of the measurement.

    Attributes
    ----------
    gaps : list of (float, float)
        ``(gap, end)``: each gap in s and when it ended (``time.monotonic()``).
    started : float
        ``time.monotonic()`` on entering.
    """

    def __init__(self, period_s: float = 0.005) -> None:
        self.period_s = period_s
        self.gaps: list[tuple[float, float]] = []
        self.started = 0.0
        self._done = asyncio.Event()
        self._task: asyncio.Task[None] | None = None

    async def __aenter__(self) -> LoopPauses:
        self._task = asyncio.ensure_future(self._tick())
        await asyncio.sleep(0)  # the ticker runs from here on
        self.started = time.monotonic()
        return self

    async def __aexit__(self, *exc: object) -> None:
        self._done.set()
        assert self._task is not None
        await self._task

    async def _tick(self) -> None:
        last = time.monotonic()
        while not self._done.is_set():
            await asyncio.sleep(self.period_s)
            now = time.monotonic()
            self.gaps.append((now - last, now))
            last = now

    @property
    def longest(self) -> float:
        """The longest gap, s (0 before any)."""
        return max((gap for gap, _ in self.gaps), default=0.0)

    def over(self, threshold_s: float) -> list[tuple[float, float]]:
        """``(gap, when)`` of the gaps longer than ``threshold_s``, ``when`` in s since the
        start."""
        return [(gap, end - self.started) for gap, end in self.gaps if gap > threshold_s]
