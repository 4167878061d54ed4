"""Processes started as from an operator's terminal, whatever started the test run."""

from __future__ import annotations

import signal


def default_interrupt() -> None:
    """``preexec_fn`` for a child the test stops with Ctrl-C (SIGINT): the signal's default
    action, as a terminal gives it. A test run started in the background (``nohup``, or ``cmd &``
    in a script) ignores SIGINT, every child inherits that, and Python then installs no
    KeyboardInterrupt handler: the child would never see the test's Ctrl-C (found in session 8,
    when a fresh clone's CI was started with ``nohup ... &``)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
