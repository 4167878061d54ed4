"""Utterances from a microphone, cut by Silero VAD (or pocketsphinx's endpointer).

The input device is opened through ``sounddevice`` (:mod:`apprentice.speech.device`) as 16-bit
mono, at 16 kHz when the device takes that rate, or else at its own default rate if the
endpointer's voice activity detector handles it (8, 32 or 48 kHz); each utterance is then
resampled to 16 kHz as a whole by the recogniser's front end, so no chunk edge is resampled.
pocketsphinx's endpointer decides where speech starts and ends (a 0.3 s window of which 90 %
must be speech, or not speech, to switch), or, with ``vad="silero"`` at 16 kHz, Silero VAD
(:mod:`apprentice.speech.vad`; 0.2 s of non-speech end an utterance).

A thread reads the device all the time, also while an utterance is being recognised, so that
the operator may go on speaking; or, with echo cancellation (``chat --echo-cancel``), the frames
come from :class:`~apprentice.speech.duplex.DuplexAudio`, the device in a process of its own
that also plays the robot's voice and takes its echo out of what is recorded. The microphone
hears the robot's voice from the loudspeaker (without the canceller all of it, with it what the
canceller leaves); :class:`HalfDuplex` tracks the robot's turn, and an utterance recorded
(partly) during it is marked :attr:`Utterance.over_robot`, for the listener to take only a stop
order from it, so that the operator can stop the robot while it talks (which needs the echo
cancelled: a stop said over the robot's voice is otherwise decoded together with it; see
docs/speech.md); an utterance that goes on after the turn (the operator started as the robot's
voice faded) is cut there, and the rest is the operator's. The turn is counted in recorded audio
from the moment the robot starts speaking; the reader keeps the device's buffer nearly empty, so
that is the turn on the wall clock to within the buffer's latency, which the turn's tail (0.5 s,
and the duplex stream's latency) covers with the room's echo.
"""

from __future__ import annotations

import logging
import queue
import re
import threading
import time
from collections import deque
from collections.abc import Callable, Generator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

from apprentice.speech.audio import TARGET_RATE
from apprentice.speech.device import AudioDeviceError, sounddevice
from apprentice.speech.duplex import DuplexAudio

__all__ = [
    "ENDPOINTER_RATES",
    "HalfDuplex",
    "Microphone",
    "Recording",
    "StopOrders",
    "Utterance",
    "words_of",
]

log = logging.getLogger(__name__)

#: Sample rates pocketsphinx's voice activity detector handles exactly.
ENDPOINTER_RATES = (8000, 16000, 32000, 48000)
#: The shortest stretch of an utterance after the robot's turn heard as an utterance of its own.
MIN_AFTER_TURN_S = 0.3
#: Seconds around the estimated time of a word of the robot's within which it counts as being
#: said (the estimate is the word's place in the sentence's characters; the loudspeaker starts
#: a sentence up to the duplex stream's latency late).
WORD_MARGIN_S = 1.0


@dataclass(frozen=True)
class Utterance:
    """What the endpointer cut from the recording.

    Attributes
    ----------
    samples : ndarray of int16, shape (n_samples,)
    rate : int
        Sample rate, in Hz.
    over_robot : bool
        Whether it was recorded (partly) while the robot was speaking.
    spotted : str
        The stop order the keyword spotter heard (:mod:`apprentice.speech.spotter`): this is the
        spotter's utterance, handed over as soon as the stop was said (``samples`` is empty);
        ``""`` for the end-pointer's utterances.
    start_s, end_s : float
        Where the stretch of speech lies in the recording, s since it started (the spotter's
        and the end-pointer's VADs cut the same speech a few frames apart): a stop order
        heard by both is one order (:class:`StopOrders`).
    robot_words : frozenset of str
        For a spotted stop heard during the robot's turn: the words the robot was saying
        meanwhile (:meth:`HalfDuplex.words`), which the spotter may have heard ("say 'stop' at
        any time").
    """

    samples: np.ndarray
    rate: int
    over_robot: bool = False
    spotted: str = ""
    start_s: float = 0.0
    end_s: float = 0.0
    robot_words: frozenset[str] = frozenset()


def words_of(text: str) -> frozenset[str]:
    """The words of ``text``, lower case, without punctuation (``"Say 'stop'."`` ->
    ``{"say", "stop"}``)."""
    return frozenset(re.findall(r"[a-z]+", text.lower()))


class StopOrders:
    """Takes each spoken stop order once: the spotter hands it over at once and the recogniser
    hears the same words later (or, on a busy machine, first); the second for the same
    stretch of speech is not an order of its own. A later stop, in speech of its own, is.

    Parameters
    ----------
    margin_s : float
        Two stretches closer than this are the same speech, s (the two VADs disagree by a few
        frames; the spotter's stretch ends when it judged it, up to 0.3 s after the speech).
    """

    def __init__(self, margin_s: float = 0.3) -> None:
        self.margin_s = margin_s
        self._taken: deque[tuple[float, float]] = deque(maxlen=16)

    def first(self, utterance: Utterance) -> bool:
        """Whether ``utterance``'s stop order is the first for its stretch of speech (then it
        is taken: a later one for the same stretch is not)."""
        a, b, m = utterance.start_s, utterance.end_s, self.margin_s
        if any(a <= end + m and start <= b + m for start, end in self._taken):
            return False
        self._taken.append((a, b))
        return True


@dataclass
class HalfDuplex:
    """Who has the floor: the robot's turn, during which the microphone hears the robot.

    Parameters
    ----------
    tail : float
        Seconds the robot's turn lasts after its voice (room echo, buffering).
    """

    tail: float = 0.5
    _left: float = field(default=0.0, init=False, repr=False)
    _elapsed: float = field(default=0.0, init=False, repr=False)  # of the turn, recorded s
    _said: list[tuple[float, float, str]] = field(default_factory=list, init=False, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False, repr=False)

    def robot_speaks(self, seconds: float, text: str = "") -> None:
        """The robot starts saying ``text``, ``seconds`` long (after what it is still saying)."""
        if not seconds >= 0:
            raise ValueError(f"seconds must be >= 0, got {seconds!r}")
        with self._lock:
            if self._left <= 0.0:  # a new turn
                self._elapsed, self._said = 0.0, []
            begins = self._elapsed + max(self._left - self.tail, 0.0)
            self._left = max(self._left - self.tail, 0.0) + seconds + self.tail
            self._said += _timed_words(text, begins, seconds)

    def words(self, margin: float = WORD_MARGIN_S) -> frozenset[str]:
        """The words the robot is saying about now, in its turn (within ``margin`` seconds of
        their time, which is estimated from their place in the sentence); empty outside it."""
        with self._lock:
            if self._left <= 0.0:
                return frozenset()
            now = self._elapsed
            return frozenset(w for a, b, w in self._said if a - margin <= now <= b + margin)

    @property
    def left(self) -> float:
        """Seconds of recorded audio the robot's turn still covers."""
        with self._lock:
            return max(self._left, 0.0)

    def robot_turn(self, seconds: float) -> bool:
        """Whether the next ``seconds`` of recorded audio fall in the robot's turn (counting
        them off)."""
        with self._lock:
            if self._left <= 0.0:
                return False
            self._left -= seconds
            self._elapsed += seconds
            return True


def _timed_words(text: str, begins: float, seconds: float) -> list[tuple[float, float, str]]:
    """The words of a sentence ``seconds`` long said from ``begins`` on, (start s, end s,
    word) each, placed in proportion to their characters' place in ``text``."""
    scale = seconds / max(len(text), 1)
    return [(begins + m.start() * scale, begins + m.end() * scale, m.group())
            for m in re.finditer(r"[a-z]+", text.lower())]  # fmt: skip


@dataclass(frozen=True)
class Recording:
    """A microphone being read by its thread (:meth:`Microphone.listen`)."""

    thread: threading.Thread
    stopping: threading.Event

    def stop(self, timeout: float = 2.0) -> None:
        """Stop reading and close the device (waits up to ``timeout`` seconds)."""
        self.stopping.set()
        self.thread.join(timeout)


@dataclass
class Microphone:
    """An input device, read one utterance at a time.

    Parameters
    ----------
    device : int or str, optional
        PortAudio input device (index, or a substring of its name); the default when omitted.
    window : float
        Endpointer decision window, in seconds.
    duplex : DuplexAudio, optional
        Record through this duplex stream (which also plays the robot's voice, and cancels its
        echo) instead of an input stream of this process; it is started by :meth:`listen` and
        closed when the recording stops. ``device`` is then not used.
    vad : {"pocketsphinx", "silero"}
        Who cuts utterances: pocketsphinx's endpointer (``window``; the default, and always at
        other rates and with the duplex stream, whose frames are sized for it) or Silero VAD
        (:class:`apprentice.speech.vad.SileroEndpointer`, 0.2 s hangover, at 16 kHz). With
        Silero the chat in the virtual room took the robot's turn wrongly (``test_room.py``
        failed, it passes with pocketsphinx's), so it is not the default yet.
    spotter : bool
        Also run the stop-order spotter (:class:`apprentice.speech.spotter.StopSpotter`) on
        every frame, at 16 kHz: a stop order it hears is handed over at once, as an
        :class:`Utterance` with :attr:`~Utterance.spotted` set, before the end-pointer has cut
        it and long before the recogniser has understood it.
    """

    device: int | str | None = None
    window: float = 0.3
    duplex: DuplexAudio | None = None
    vad: str = "pocketsphinx"
    spotter: bool = False

    def __post_init__(self) -> None:
        if self.vad not in ("silero", "pocketsphinx"):
            raise ValueError(f"vad must be 'silero' or 'pocketsphinx', got {self.vad!r}")

    def _endpointer(self, rate: int):
        """The end-pointer for recording at ``rate`` (see :attr:`vad`)."""
        if self.vad == "silero" and rate == TARGET_RATE and self.duplex is None:
            from apprentice.speech.vad import SileroEndpointer

            return SileroEndpointer()
        from pocketsphinx import Endpointer

        return Endpointer(window=self.window, sample_rate=rate)

    def rate(self) -> int:
        """The sample rate the device is opened at (see the module docstring).

        Raises
        ------
        AudioDeviceError
            No such input device, or it takes none of :data:`ENDPOINTER_RATES`.
        """
        sd = sounddevice()
        try:
            info = sd.query_devices(self.device, kind="input")
        except Exception as exc:  # PortAudioError, ValueError (no such device)
            which = "" if self.device is None else f" {self.device!r}"
            raise AudioDeviceError(f"no input device{which}: {exc}") from exc
        native = int(info["default_samplerate"])
        for rate in dict.fromkeys((TARGET_RATE, native)):
            if rate in ENDPOINTER_RATES:
                try:
                    sd.check_input_settings(self.device, channels=1, dtype="int16",
                                            samplerate=rate)  # fmt: skip
                except Exception:  # PortAudioError: the device refuses the format
                    continue
                return rate
        raise AudioDeviceError(
            f"input device {info['name']!r} records 16-bit mono at neither {TARGET_RATE} Hz nor "
            f"its default {native} Hz in {ENDPOINTER_RATES}: choose another device"
        )

    def listen(
        self, on_utterance: Callable[[Utterance | AudioDeviceError], None],
        floor: HalfDuplex | None = None,
    ) -> Recording:  # fmt: skip
        """Start recording in a thread of its own; returns the :class:`Recording` to stop.

        Parameters
        ----------
        on_utterance : callable
            Called from the recording thread with each :class:`Utterance`, or once with the
            :class:`AudioDeviceError` that ended the recording (the device failed).
        floor : HalfDuplex, optional
            The robot's turn, to mark what is heard during it (:attr:`Utterance.over_robot`).

        Raises
        ------
        AudioDeviceError
            No such input device, or it takes no usable sample rate.
        """
        if self.duplex is not None:
            log.info("listening on input device %s at %d Hz, the robot's echo cancelled",
                     self.duplex.start(), TARGET_RATE)  # fmt: skip
            rate = TARGET_RATE
        else:
            rate = self.rate()
        stop = threading.Event()
        thread = threading.Thread(target=self._record, args=(rate, floor, on_utterance, stop),
                                  name="microphone", daemon=True)  # fmt: skip
        thread.start()
        return Recording(thread, stop)

    def utterances(self, floor: HalfDuplex | None = None) -> Generator[Utterance, None, None]:
        """Record until the caller stops iterating (close the iterator to close the device).

        Raises
        ------
        AudioDeviceError
            The device cannot be opened or fails while recording.
        """
        heard: queue.Queue = queue.Queue()
        recording = self.listen(heard.put, floor)
        try:
            while True:
                item = heard.get()
                if isinstance(item, AudioDeviceError):
                    raise item
                yield item
        finally:
            recording.stop()

    def _record(self, rate: int, floor: HalfDuplex | None,
                heard: Callable[[Utterance | AudioDeviceError], None],
                stop: threading.Event) -> None:  # fmt: skip
        """Read the device until ``stop``; hand each utterance (or the error) to ``heard``."""
        endpointer = self._endpointer(rate)
        frame = endpointer.frame_bytes // 2  # samples per endpointer frame
        spotter = None
        if self.spotter and rate == TARGET_RATE:
            spotter = _Spotting(heard)
        elif self.spotter:
            log.warning("no stop spotter: it listens at %d Hz, the device records at %d Hz",
                        TARGET_RATE, rate)  # fmt: skip
        speech: list[np.ndarray] = []
        recorded = 0.0  # seconds read, the endpointer's clock
        robot_until = -1.0  # when the robot's turn was last heard, on that clock
        try:
            with self._frames(rate, frame) as read:
                while not stop.is_set():
                    samples = read()
                    if samples is None:
                        continue
                    recorded += frame / rate
                    words = floor.words() if floor is not None else frozenset()
                    if floor is not None and floor.robot_turn(frame / rate):
                        robot_until = recorded
                    if spotter is not None:
                        spotter.feed(samples, words if robot_until >= recorded else None)
                    out = endpointer.process(samples.tobytes())
                    if out is not None:
                        speech.append(np.frombuffer(out, dtype=np.int16))
                    if speech and not endpointer.in_speech:
                        log.debug("utterance %.2f-%.2f s of the recording; the robot's turn "
                                  "was last heard at %.2f s", endpointer.speech_start,
                                  endpointer.speech_end, robot_until)  # fmt: skip
                        split = round((robot_until - endpointer.speech_start) * rate)
                        start = endpointer.speech_start
                        for part in _split_at_turn(np.concatenate(speech), rate, split):
                            end = start + part.samples.size / rate
                            heard(replace(part, start_s=start, end_s=end))
                            start = end
                        speech = []
        except Exception as exc:  # PortAudioError and the like: reported to the listener
            failure = AudioDeviceError(f"the microphone failed: {exc}")
            failure.__cause__ = exc
            heard(failure)
        finally:
            if spotter is not None:
                spotter.close()

    @contextmanager
    def _frames(self, rate: int, frame: int):
        """A function returning the next recorded frame (int16, shape (frame,)), or None when
        none came for a while: from :attr:`duplex`, or from an input stream opened here."""
        if self.duplex is not None:
            if self.duplex.frame != frame:
                raise ValueError(f"the duplex stream's frames have {self.duplex.frame} samples, "
                                 f"the endpointer's {frame}")  # fmt: skip
            try:
                yield lambda: self.duplex.read(timeout=0.2)
            finally:
                self.duplex.close()
            return
        with sounddevice().RawInputStream(
            samplerate=rate, channels=1, dtype="int16", blocksize=frame, device=self.device
        ) as stream:
            log.info("listening on input device %s at %d Hz", stream.device, rate)

            pace = _RealTime(rate)

            def read() -> np.ndarray:
                buf, overflowed = stream.read(frame)
                if overflowed:
                    log.warning("the microphone's buffer overflowed: some audio was lost")
                pace.wait(frame)
                return np.frombuffer(buf, np.int16)

            yield read


class _Spotting:
    """The stop-order spotter beside the end-pointer, in a thread of its own so that the
    reader never waits for it: the reader's frames regrouped into the spotter's, each stop it
    hears handed to ``heard`` as an :class:`Utterance` with :attr:`~Utterance.spotted` set, its
    stretch of speech on the recording's clock, and, when the stretch began before the robot's
    turn ended, :attr:`~Utterance.over_robot` and the robot's words."""

    def __init__(self, heard: Callable[[Utterance | AudioDeviceError], None]) -> None:
        from apprentice.speech.spotter import StopSpotter

        self.spotter = StopSpotter()
        self.heard = heard
        self._frames: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="stop-spotter", daemon=True)
        self._thread.start()

    def feed(self, samples: np.ndarray, robot_words: frozenset[str] | None) -> None:
        """The next recorded ``samples`` (int16), and the words the robot was saying if they
        were recorded during its turn (else None)."""
        self._frames.put((samples, robot_words))

    def close(self) -> None:
        """Stop spotting (after the frames fed so far)."""
        self._frames.put(None)
        self._thread.join(2.0)

    def _run(self) -> None:
        buffer = np.zeros(0, np.int16)
        n, behind = self.spotter.frame, False
        fed, turn_until = 0.0, -1.0  # seconds of the recording
        turn: deque[tuple[float, frozenset[str]]] = deque()  # (fed, the robot's words) recently
        try:
            while (item := self._frames.get()) is not None:
                samples, robot_words = item
                fed += samples.size / TARGET_RATE
                if robot_words is not None:
                    turn_until = fed
                    turn.append((fed, robot_words))
                while turn and turn[0][0] < fed - 10.0:
                    turn.popleft()
                buffer = np.concatenate([buffer, samples])
                while buffer.size >= n:
                    found = self.spotter.process(buffer[:n])
                    buffer = buffer[n:]
                    if found is not None:
                        log.info("stop order spotted: %r (%.2f-%.2f s of the recording)",
                                 found.text, found.start_s, found.end_s)  # fmt: skip
                        over = turn_until > found.start_s  # it began in the robot's turn
                        words = frozenset().union(*(w for t, w in turn if t > found.start_s))
                        self.heard(Utterance(np.zeros(0, np.int16), TARGET_RATE, over,
                                             spotted=found.text, start_s=found.start_s,
                                             end_s=found.end_s, robot_words=words))  # fmt: skip
                if behind != (self._frames.qsize() * samples.size > TARGET_RATE):
                    behind = not behind
                    log.warning("the stop spotter is %s", "over a second behind the microphone "
                                "(a busy machine)" if behind else "back in time")  # fmt: skip
        except Exception:  # the spotter must never take the microphone down with it
            log.exception("the stop spotter failed: stop orders now wait for the recogniser")
            while self._frames.get() is not None:
                pass


class _RealTime:
    """Holds a reader back to the wall clock: a sound card delivers audio as it is recorded,
    but a virtual one (ALSA's ``file`` plugin) may deliver a whole recording at once, and the
    robot's turn (:class:`HalfDuplex`) and the operator's pauses are counted in recorded audio."""

    def __init__(self, rate: int) -> None:
        self.rate = rate
        self.start = time.monotonic()
        self.samples = 0

    def wait(self, samples: int) -> None:
        """``samples`` more were read: sleep until the wall clock has caught up with them."""
        self.samples += samples
        ahead = self.samples / self.rate - (time.monotonic() - self.start)
        if ahead > 0.05:
            time.sleep(ahead)


def _split_at_turn(samples: np.ndarray, rate: int, split: int) -> list[Utterance]:
    """One utterance, cut where the robot's turn ended (``split`` samples in; <= 0 if before):
    the operator often starts speaking as the robot's voice fades, and the endpointer then
    cuts both as one utterance."""
    if split <= 0:
        return [Utterance(samples, rate)]
    if samples.size - split < MIN_AFTER_TURN_S * rate:
        return [Utterance(samples, rate, over_robot=True)]
    return [Utterance(samples[:split], rate, over_robot=True), Utterance(samples[split:], rate)]
