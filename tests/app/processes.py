"""Processes of the tests that run the system in several processes (``apprentice serve``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

APPRENTICE = str(Path(sys.executable).with_name("apprentice"))


class Process:
    """An ``apprentice`` sub-command in a process of its own, its output collected as it comes.

    Parameters
    ----------
    args : list of str
        The sub-command and its arguments.
    env : dict, optional
        Extra environment variables.
    program : str or None
        The program; None if ``args`` starts with it (``roscore``, ``rostopic`` ...).
    stdin : str, optional
        Text for its standard input (closed after it); none by default.
    """

    def __init__(
        self,
        args: list[str],
        env: dict[str, str] | None = None,
        program: str | None = APPRENTICE,
        stdin: str | None = None,
    ) -> None:
        self.args = args
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            [program, *args] if program else args,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL if stdin is None else subprocess.PIPE,
            text=True,
            env={**os.environ, **(env or {})},
        )
        if stdin is not None:
            self.proc.stdin.write(stdin)
            self.proc.stdin.close()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_for(self, text: str, timeout: float = 60.0, start: int = 0) -> int:
        """Wait until a line from ``start`` on contains ``text``; its index."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for k in range(start, len(self.lines)):
                if text in self.lines[k]:
                    return k
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.02)
        raise AssertionError(f"{self.args[:3]}: no {text!r} in:\n{self.output[-3000:]}")

    def stop_after(self, timeout: float) -> int:
        """Wait for the process to end by itself (kill -9 after ``timeout`` s); the status."""
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._reader.join(timeout=5)
        return self.proc.returncode

    def kill(self) -> None:
        """kill -9."""
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=10)

    def stop(self) -> int:
        """SIGTERM, then wait (kill -9 after 15 s); the exit status."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._reader.join(timeout=5)
        return self.proc.returncode
