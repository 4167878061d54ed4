"""``apprentice chat`` in a process of its own, for the tests that give it a sound device."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from tests.terminal import default_interrupt

#: The command-line entry point of the virtual environment the tests run in.
APPRENTICE = str(Path(sys.executable).with_name("apprentice"))

#: A gluing session said into the microphone, up to the robot's learning.
TEACHING_SESSION = ["hello", "take the bear", "glue the head", "use point glue",
                    "points five millimetres apart", "start teaching mode", "stop teaching",
                    "yes"]  # fmt: skip


def assert_in_order(text: str, steps) -> None:
    """Each of ``steps`` occurs in ``text``, in this order."""
    position = 0
    for step in steps:
        found = text.find(step, position)
        assert found >= 0, f"missing (in order): {step!r}\n{text}"
        position = found


class ChatProcess:
    """``apprentice chat ARGS`` run in ``env``, its output collected line by line as it comes;
    killed after ``limit`` seconds if still running (a hung session fails its test, not the
    suite). Its log goes to ``log_path``."""

    def __init__(self, args, env, log_path: Path, limit: float = 300) -> None:
        self.log_path = log_path
        self.proc = subprocess.Popen(
            [APPRENTICE, "-v", "chat", *args],
            env=env,
            text=True,
            stdout=subprocess.PIPE,
            stderr=log_path.open("w"),
            preexec_fn=default_interrupt,  # the operator's Ctrl-C reaches it
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=lambda: self.lines.extend(self.proc.stdout),
                                        daemon=True)  # fmt: skip
        self._reader.start()
        self._timer = threading.Timer(limit, self.proc.kill)
        self._timer.start()

    @property
    def transcript(self) -> str:
        """What it printed so far, and its log."""
        return "".join(self.lines) + self.log_path.read_text()

    def said(self, prefix: str) -> int:
        """How many lines it printed that start with ``prefix``."""
        return sum(line.startswith(prefix) for line in self.lines)

    def wait_until_played(self, count: int, timeout: float = 120) -> None:
        """Wait until it has played ``count`` sentences on the loudspeaker (by its log)."""
        deadline = time.monotonic() + timeout
        while self.log_path.read_text().count("played a sentence of") < count:
            assert self.proc.poll() is None and time.monotonic() < deadline, self.transcript
            time.sleep(0.1)

    def wait_for(self, prefix: str, count: int = 1, timeout: float = 120) -> None:
        """Wait until it has printed ``count`` lines starting with ``prefix``."""
        deadline = time.monotonic() + timeout
        while self.said(prefix) < count:
            assert self.proc.poll() is None and time.monotonic() < deadline, self.transcript
            time.sleep(0.1)

    def interrupt(self) -> int:
        """Press Ctrl-C; returns its exit status. A chat that does not end within 30 s is killed
        (the test fails on the timeout; the process must not outlive it)."""
        self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
            raise
        finally:
            self._timer.cancel()
            self._reader.join(timeout=5)

    def heard(self) -> list[str]:
        """The operator's sentences it took."""
        return [line.split(": ", 1)[1].strip() for line in self.lines
                if line.startswith("operator (heard): ")]  # fmt: skip
