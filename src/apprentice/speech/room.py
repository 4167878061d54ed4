"""A virtual room for the microphone and the loudspeaker, where there is no sound card.

A PulseAudio server of its own (Debian's ``pulseaudio``, ``pulseaudio-utils`` and ALSA's pulse
plugin ``libasound2-plugins``) with one null sink, the *room*, paced by the server's clock:
whatever is played goes into the room, and the microphone (the default source, the sink's
monitor) records the room. The robot's voice reaches the microphone as from a loudspeaker
beside it; an operator is played into the room with :meth:`VirtualRoom.play`. Processes that
should use the room run with :attr:`VirtualRoom.env` (``HOME`` with an ``.asoundrc`` that makes
PulseAudio ALSA's default device, and the server's ``XDG_RUNTIME_DIR``).

Used by the tests of the spoken chat and by ``benchmarks/bench_barge_in.py``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

__all__ = ["VirtualRoom"]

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
        When ``pulseaudio`` or ``pactl`` is not installed (the message says what to install).
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        for tool in ("pulseaudio", "pactl", "paplay"):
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
        return self

    def __exit__(self, *exc) -> None:
        subprocess.run(["pulseaudio", "--kill"], env=self.env, check=False, timeout=30)

    def _run(self, *cmd: str) -> str:
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True, check=True,
                              timeout=60).stdout  # fmt: skip

    def playing(self) -> bool:
        """Whether anything is being played into the room now."""
        return bool(self._run("pactl", "list", "short", "sink-inputs").strip())

    def wait_until_quiet(self, for_s: float = 1.0, timeout: float = 60.0) -> None:
        """Return once nothing has been played into the room for ``for_s`` seconds.

        Raises
        ------
        TimeoutError
            If that did not happen within ``timeout`` seconds.
        """
        deadline, since = time.monotonic() + timeout, None
        while time.monotonic() < deadline:
            if self.playing():
                since = None
            elif since is None:
                since = time.monotonic()
            elif time.monotonic() - since >= for_s:
                return
            time.sleep(0.1)
        raise TimeoutError(f"the room was not quiet for {for_s} s within {timeout} s")

    def play(self, wav: str | os.PathLike) -> None:
        """Play a WAV file into the room (an operator speaking), until it has ended."""
        self._run("paplay", str(wav))
