"""Waiting on a condition instead of sleeping for a guessed time: tests that pass on a busy machine.

``await until(lambda: ...)`` polls the condition (letting the event loop run) and returns as soon as
it holds; a condition that never holds fails the test after ``timeout`` seconds with ``what``.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable

__all__ = ["until", "wait_until"]


async def until(condition: Callable[[], object], what: str = "", timeout: float = 30.0) -> None:
    """Let the loop run until ``condition()`` is true; AssertionError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not within {timeout} s: {what or condition}")
        await asyncio.sleep(0.002)


def wait_until(condition: Callable[[], object], what: str = "", timeout: float = 30.0) -> None:
    """:func:`until` for a test's own thread (another thread makes the condition true)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not within {timeout} s: {what or condition}")
        time.sleep(0.002)
