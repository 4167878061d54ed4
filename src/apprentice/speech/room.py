"""A virtual room for the microphone and the loudspeaker, where there is no sound card.

A PulseAudio server of its own (Debian's ``pulseaudio``, ``pulseaudio-utils`` and ALSA's pulse
plugin ``libasound2-plugins``) with one null sink, the *room*, paced by the server's clock:
whatever is played goes into the room, and the microphone (the default source, the sink's
monitor) records the room. The robot's voice reaches the microphone as from a loudspeaker
beside it; an operator is played into the room with :meth:`VirtualRoom.play`, and the room
listens to its monitor (``parec``) to tell when it is quiet. Processes that
should use the room run with :attr:`VirtualRoom.env` (``HOME`` with an ``.asoundrc`` that makes
PulseAudio ALSA's default device, and the server's ``XDG_RUNTIME_DIR``).

Used by the tests of the spoken chat and by ``benchmarks/bench_barge_in.py``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

__all__ = ["VirtualRoom"]

#: Sample rate at which the room is listened to, to tell when it is quiet.
EAR_RATE = 16000
#: A room below this level (RMS of 50 ms, dBFS) is quiet.
QUIET_DBFS = -70.0

#: The server's configuration: one null sink, its monitor the default source.
ROOM_SCRIPT = """\
load-module module-native-protocol-unix
load-module module-null-sink sink_name=room rate=16000 channels=1
set-default-sink room
set-default-source room.monitor
"""


class VirtualRoom:
    """A PulseAudio server with a null sink, started in ``directory`` (see the module docs).

    Use as a context manager; the server is stopped on exit.

    Raises
    ------
    FileNotFoundError
        When ``pulseaudio``, ``parec`` or ``paplay`` is missing (the message says what to install).
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        for tool in ("pulseaudio", "parec", "paplay"):
            if shutil.which(tool) is None:
                raise FileNotFoundError(
                    f"{tool} not found: apt-get install --no-install-recommends pulseaudio "
                    "pulseaudio-utils libasound2-plugins"
                )
        self.directory = Path(directory)
        home, run = self.directory / "home", self.directory / "run"
        home.mkdir(parents=True, exist_ok=True)
        run.mkdir(mode=0o700, exist_ok=True)
        (home / ".asoundrc").write_text(
            "pcm.!default { type pulse }\nctl.!default { type pulse }\n"
        )
        #: The environment of a process whose default sound device is the room.
        self.env = {**os.environ, "HOME": str(home), "XDG_RUNTIME_DIR": str(run),
                    "APPRENTICE_HOME": str(home / "apprentice")}  # fmt: skip

    def __enter__(self) -> VirtualRoom:
        script = self.directory / "room.pa"
        script.write_text(ROOM_SCRIPT)
        self._run("pulseaudio", "--daemonize=yes", "--exit-idle-time=-1", "-n", "-F", str(script),
                  f"--log-target=file:{self.directory / 'pulse.log'}")  # fmt: skip
        self._last_sound = time.monotonic()
        self._ear = subprocess.Popen(
            [
                "parec",
                "--raw",
                "--format=s16le",
                "--channels=1",
                f"--rate={EAR_RATE}",
                "--latency-msec=200",
                "-d",
                "room.monitor",
            ],
            env=self.env,
            stdout=subprocess.PIPE,
        )
        threading.Thread(target=self._listen, name="room-ear", daemon=True).start()
        return self

    def __exit__(self, *exc) -> None:
        self._ear.kill()
        self._ear.wait()
        subprocess.run(["pulseaudio", "--kill"], env=self.env, check=False, timeout=30)

    def _run(self, *cmd: str) -> str:
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True, check=True,
                              timeout=60).stdout  # fmt: skip

    def _listen(self) -> None:
        """Note when the room was last loud (a 50 ms block above :data:`QUIET_DBFS`)."""
        block = EAR_RATE // 20 * 2
        ear = self._ear.stdout
        assert ear is not None  # the recorder was started with stdout=PIPE
        while chunk := ear.read(block):
            x = np.frombuffer(chunk[: len(chunk) // 2 * 2], "<i2").astype(np.float64) / 32768
            if x.size and 20 * np.log10(np.sqrt(np.mean(x * x)) + 1e-12) > QUIET_DBFS:
                self._last_sound = time.monotonic()

    def wait_until_quiet(self, for_s: float = 1.0, timeout: float = 60.0) -> None:
        """Return once the room has been silent for ``for_s`` seconds from now on (by its level:
        the chat's duplex stream plays silence between the robot's sentences).

        Raises
        ------
        TimeoutError
            If that did not happen within ``timeout`` seconds.
        """
        start = time.monotonic()
        deadline = start + timeout
        while time.monotonic() < deadline:
            if time.monotonic() - max(self._last_sound, start) >= for_s:
                return
            time.sleep(0.05)
        raise TimeoutError(f"the room was not quiet for {for_s} s within {timeout} s")

    def play(self, wav: str | os.PathLike) -> None:
        """Play a WAV file into the room (an operator speaking), until it has ended."""
        self._run("paplay", str(wav))
