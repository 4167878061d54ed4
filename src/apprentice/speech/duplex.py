"""The sound device in a process of its own: the robot's voice played and the room recorded by one
duplex stream, and the robot's echo cancelled there.

Echo cancellation (:mod:`apprentice.speech.echo`) needs the delay between what the loudspeaker
is given and what the microphone records to stay put to the sample. One duplex stream keeps it
(its callback plays a frame for each frame it records, on the device's one clock), as long as
the callback is never late: in the chat's process a recognition holds the interpreter for
tenths of a second, the output ran empty, and PulseAudio raised its latency step by step (the
delay went from 0.34 to 2.3 s; docs/speech.md). So the stream runs in a child process that does
nothing else: it plays the sentences it is sent, cancels the echo from each recorded frame and
sends the frame on. :class:`DuplexAudio` is its handle in the chat's process.
"""

from __future__ import annotations

import logging
import multiprocessing
import queue
import threading
from collections import deque
from multiprocessing.connection import Connection

import numpy as np

from apprentice.speech.audio import TARGET_RATE, resample, to_pcm16
from apprentice.speech.device import AudioDeviceError, sounddevice

__all__ = ["DUPLEX_LATENCY_S", "FRAME", "DuplexAudio"]

log = logging.getLogger(__name__)

#: Latency of the duplex stream, in seconds: the echo's delay is about this much more, and must
#: stay well inside the canceller's tail (:data:`~apprentice.speech.echo.TAIL_S`).
DUPLEX_LATENCY_S = 0.3
#: Samples per frame: 30 ms at 16 kHz, the frame of pocketsphinx's endpointer.
FRAME = 480


class DuplexAudio:
    """Plays sentences and hands out echo-cancelled frames of the room, 16 kHz mono int16.

    Parameters
    ----------
    device : int or str, optional
        PortAudio input device; the output is the default one.
    frame : int
        Samples per recorded frame (the endpointer's).
    """

    def __init__(self, device: int | str | None = None, frame: int = FRAME) -> None:
        self.frame, self.device = int(frame), device
        self._process: multiprocessing.process.BaseProcess | None = None
        self._conn: Connection | None = None
        self._send_lock = threading.Lock()
        self._frames: queue.Queue = queue.Queue()
        self._waiting: dict[int, threading.Event] = {}
        self._played: set[int] = set()
        self._count = 0
        self._name: str | None = None  # the device's, once started
        self._closed = False
        self._start_lock = threading.Lock()

    def start(self) -> str:
        """Start the device's process (once: again, it does nothing); returns the device's name.

        Raises
        ------
        AudioDeviceError
            When the device cannot be opened (or sounddevice, PortAudio or libspeexdsp is
            missing): the message says which; or it was closed.
        """
        with self._start_lock:
            if self._closed:
                raise AudioDeviceError("the sound device was closed")
            if self._name is None:
                self._name = self._spawn()
            return self._name

    def _spawn(self) -> str:
        context = multiprocessing.get_context("spawn")
        conn, child = context.Pipe()
        process = context.Process(target=_serve, args=(child, self.frame, self.device),
                                  name="sound-device", daemon=True)  # fmt: skip
        self._conn, self._process = conn, process
        process.start()
        child.close()
        kind, detail = conn.recv() if conn.poll(30) else ("error", "no answer")
        if kind != "ready":
            self.close()
            self._closed = False  # it may be tried again
            raise AudioDeviceError(detail)
        threading.Thread(
            target=self._receive, args=(conn,), name="sound-device-reader", daemon=True
        ).start()
        return detail

    def play(self, samples: np.ndarray, rate: int) -> None:
        """Play mono float samples, shape (n_samples,), at ``rate`` Hz (starting the device if
        need be); returns once they have been played.

        Raises
        ------
        AudioDeviceError
            When the device cannot be started or was closed, or it ended before they were
            played.
        """
        self.start()
        pcm = to_pcm16(resample(np.asarray(samples, np.float32), int(rate), TARGET_RATE))
        with self._send_lock:
            if self._conn is None:
                raise AudioDeviceError("cannot play: the sound device is not open")
            self._count += 1
            key, done = self._count, threading.Event()
            self._waiting[key] = done
            self._conn.send(("play", key, pcm))
        done.wait()
        if key not in self._played:
            raise AudioDeviceError("the sound device closed before the sentence was played")
        self._played.discard(key)

    def read(self, timeout: float) -> np.ndarray | None:
        """The next recorded frame with the echo cancelled, shape (frame,), or None if none came
        within ``timeout`` seconds.

        Raises
        ------
        AudioDeviceError
            The device failed (or its process ended).
        """
        try:
            item = self._frames.get(timeout=timeout)
        except queue.Empty:
            return None
        if isinstance(item, AudioDeviceError):
            raise item
        return item

    def close(self) -> None:
        """Stop the device's process; sentences not yet played are released unplayed."""
        with self._send_lock:
            conn, self._conn, self._closed = self._conn, None, True
        if conn is not None:
            try:
                conn.send(("stop",))
            except OSError:
                pass  # the process has ended already
        if self._process is not None:
            self._process.join(5)
            if self._process.is_alive():
                self._process.kill()
        self._release()

    def _release(self) -> None:
        for done in list(self._waiting.values()):
            done.set()
        self._waiting.clear()

    def _receive(self, conn: Connection) -> None:
        try:
            while True:
                kind, *detail = conn.recv()
                if kind == "frame":
                    samples, lost = detail
                    if lost:
                        log.warning("the sound device's buffers ran over or empty: some audio "
                                    "was lost")  # fmt: skip
                    self._frames.put(np.frombuffer(samples, np.int16))
                elif kind == "played":
                    self._played.add(detail[0])
                    self._waiting.pop(detail[0], threading.Event()).set()
                else:  # "error"
                    self._frames.put(AudioDeviceError(detail[0]))
        except (EOFError, OSError):
            self._frames.put(AudioDeviceError("the sound device's process ended"))
        self._release()


class _Playlist:
    """Sentences for the stream's callback, frame by frame (in the device's process)."""

    def __init__(self) -> None:
        self._waiting: deque[tuple[int, np.ndarray]] = deque()
        self._lock = threading.Lock()

    def add(self, key: int, pcm: np.ndarray) -> None:
        with self._lock:
            self._waiting.append((key, pcm))

    def frame(self, n: int) -> tuple[np.ndarray, list[int]]:
        """The next ``n`` samples to play (zeros where nothing is), and the sentences that
        ended in them."""
        out, filled, ended = np.zeros(n, np.int16), 0, []
        with self._lock:
            while filled < n and self._waiting:
                key, pcm = self._waiting[0]
                take = min(n - filled, pcm.size)
                out[filled : filled + take] = pcm[:take]
                filled += take
                if take == pcm.size:
                    self._waiting.popleft()
                    ended.append(key)
                else:
                    self._waiting[0] = (key, pcm[take:])
        return out, ended


def _serve(conn, frame: int, device: int | str | None) -> None:
    """The device's process: a duplex stream, the echo canceller, and the pipe to the chat."""
    from apprentice.speech.echo import EchoCanceller  # the chat's process never loads it

    try:
        sd = sounddevice()
        canceller = EchoCanceller(frame, TARGET_RATE)
    except (AudioDeviceError, FileNotFoundError) as exc:
        conn.send(("error", str(exc)))
        return
    playlist, stopping = _Playlist(), threading.Event()
    recorded: queue.Queue[tuple[bytes, np.ndarray, bool, list[int]]] = queue.Queue()

    def record_and_play(indata, outdata, n, time, status) -> None:
        played, ended = playlist.frame(n)
        outdata[:] = played.tobytes()
        recorded.put((bytes(indata), played, bool(status), ended))

    def commands() -> None:
        try:
            while (message := conn.recv())[0] == "play":
                playlist.add(message[1], np.frombuffer(message[2], np.int16))
        except (EOFError, OSError):
            pass
        stopping.set()

    try:
        with sd.RawStream(samplerate=TARGET_RATE, channels=1, dtype="int16", blocksize=frame,
                          device=(device, None), latency=DUPLEX_LATENCY_S,
                          callback=record_and_play) as stream:  # fmt: skip
            conn.send(("ready", str(stream.device)))
            threading.Thread(target=commands, daemon=True).start()
            while not stopping.is_set():
                try:
                    indata, played, lost, ended = recorded.get(timeout=0.2)
                except queue.Empty:
                    continue
                clean = canceller.cancel(np.frombuffer(indata, np.int16), played)
                conn.send(("frame", clean.tobytes(), lost))
                for key in ended:
                    conn.send(("played", key))
    except Exception as exc:  # PortAudioError and the like: reported to the chat
        try:
            conn.send(("error", f"the sound device failed: {exc}"))
        except OSError:
            pass
