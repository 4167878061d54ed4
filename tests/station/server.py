"""``apprentice station`` in a process of its own, for the tests: started on free ports with a
home of its own, its addresses read from what it prints."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from tests.terminal import default_interrupt

URL = re.compile(r"operator station: (http://\S+)/#token=(\S+)")
ROSBRIDGE = re.compile(r"rosbridge v2: ws://([\d.]+):(\d+)")


class StationProcess:
    """A running ``apprentice station`` (use as a context manager).

    Attributes
    ----------
    url : str
        The operator page, without the token.
    token : str
    rosbridge_port : int
    output : list of str
        Every line it printed (stdout and stderr).
    """

    def __init__(self, home: Path, *args: str, timeout: float = 120.0) -> None:
        self.home = home
        self.args = args
        self.timeout = timeout
        self.output: list[str] = []
        self.url = self.token = ""
        self.rosbridge_port = 0

    def __enter__(self) -> StationProcess:
        env = {**os.environ, "APPRENTICE_HOME": str(self.home), "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "apprentice.app.cli", "station", "--port", "0",
             "--rosbridge-port", "0", *self.args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
            preexec_fn=default_interrupt,  # stopped with SIGINT, as from a terminal
        )  # fmt: skip
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        deadline = time.monotonic() + self.timeout
        while not (self.url and self.rosbridge_port):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.__exit__()
                raise RuntimeError("the station did not start:\n" + "".join(self.output))
            time.sleep(0.05)
        return self

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.output.append(line)
            if m := URL.search(line):
                self.url, self.token = m.group(1), m.group(2)
            if m := ROSBRIDGE.search(line):
                self.rosbridge_port = int(m.group(2))

    def page(self, path: str = "/") -> str:
        """The address of a page, with the token in its fragment."""
        return f"{self.url}{path}#token={self.token}"

    def log(self) -> str:
        return "".join(self.output)

    def __exit__(self, *exc: object) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
