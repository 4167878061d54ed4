"""The sound device, through the optional ``sounddevice`` package (PortAudio).

Install it with ``pip install 'apprentice[audio]'`` and PortAudio with ``apt-get install
libportaudio2``; without them speech goes to and from WAV files.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy is not imported for the commands that only take --device
    import numpy as np

__all__ = [
    "PLAY_LATENCY_S",
    "AudioDeviceError",
    "add_device_argument",
    "available",
    "play",
    "require",
    "sounddevice",
]


class AudioDeviceError(OSError):
    """No sound device can be used: ``sounddevice``, PortAudio or the device is missing, or it
    does not take the format asked for. The message says which."""


def sounddevice():
    """The ``sounddevice`` module, or :class:`AudioDeviceError` saying what to install."""
    try:
        import sounddevice as sd
    except (ImportError, OSError) as exc:  # OSError: the module is there, PortAudio is not
        raise AudioDeviceError(
            "no sound device: install 'sounddevice' (pip install 'apprentice[audio]') and "
            f"PortAudio (apt-get install libportaudio2) ({exc})"
        ) from exc
    return sd


def available(kind: str) -> bool:
    """Whether a device of ``kind`` (``"input"``: a microphone, ``"output"``: a loudspeaker)
    can be opened here."""
    try:
        sounddevice().query_devices(kind=kind)
    except Exception:  # AudioDeviceError, or PortAudioError: no such device
        return False
    return True


def require(kind: str) -> None:
    """Raise :class:`AudioDeviceError` saying what is missing when no device of ``kind``
    (``"input"`` or ``"output"``) can be opened; PortAudio's own words ("Error querying device
    -1") name no cause."""
    sd = sounddevice()
    try:
        sd.query_devices(kind=kind)
    except Exception as exc:  # PortAudioError: no default device of that kind
        what = "loudspeaker (output)" if kind == "output" else "microphone (input)"
        raise AudioDeviceError(
            f"no {what} sound device here: PortAudio finds no default {kind} device (no sound "
            "card, or no PulseAudio/ALSA default; see 'python -m sounddevice')"
        ) from exc


#: Output latency of :func:`play`, in seconds: how much the stream buffers ahead of the
#: loudspeaker (the robot's turn, :class:`~apprentice.speech.microphone.HalfDuplex`, lasts 0.5 s
#: longer than its voice).
PLAY_LATENCY_S = 0.2


def play(samples: np.ndarray, rate: int, blocking: bool = True) -> None:
    """Play mono float samples, shape (n_samples,), on the default output device.

    Blocking, the samples go to the stream in one write, during which PortAudio runs without
    Python's interpreter lock, and the call returns once they have been played. A callback
    (``sounddevice.play``, which ``blocking=False`` uses) needs the lock for every block: while
    another thread holds it (a recognition holds it for tenths of a second, seconds on a busy
    machine) the loudspeaker runs empty and the voice goes on later than it should, past the
    robot's turn. Measured in the virtual room beside a thread recognising speech all the time:
    5.7 s of speech took 60 to 93 s to play through the callback, 5.3 to 5.7 s written.

    Raises
    ------
    AudioDeviceError
        When ``sounddevice``, PortAudio or an output device is missing, or it fails.
    """
    import numpy as np

    sd = sounddevice()
    try:
        if not blocking:
            sd.play(samples, rate)
            return
        with sd.OutputStream(samplerate=rate, channels=1, dtype="float32",
                             latency=PLAY_LATENCY_S) as stream:  # fmt: skip
            stream.write(np.ascontiguousarray(samples, np.float32).reshape(-1))
    except Exception as exc:  # PortAudioError has no stable import path
        raise AudioDeviceError(f"cannot play on the sound device: {exc}") from exc


def add_device_argument(parser) -> None:
    """The ``--device`` option of the commands that listen to a microphone."""
    parser.add_argument(
        "--device",
        metavar="N|NAME",
        type=device_argument,
        help="with --microphone: the input device, by PortAudio index or a "
        "part of its name (default: the system's default input)",
    )


def device_argument(text: str) -> int | str:
    """A ``--device`` argument: a PortAudio device index, or a part of a device's name."""
    text = text.strip()
    if not text:
        raise ValueError("a device is an index or a part of its name, not empty")
    return int(text) if text.isdigit() else text
