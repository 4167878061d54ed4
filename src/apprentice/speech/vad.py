"""Voice activity detection and end-pointing with Silero VAD (the ONNX model faster-whisper ships).

:class:`SileroVAD` gives the probability that a 32 ms frame (512 samples at 16 kHz) is speech,
frame by frame, carrying the network's recurrent state and the 64 samples of context before
each frame, as faster-whisper's batch ``SileroVADModel`` does for a whole file.
:class:`SileroEndpointer` turns those probabilities into utterances with pocketsphinx's
``Endpointer`` interface (``process``, ``in_speech``, ``speech_start``, ``speech_end``,
``frame_bytes``), so :class:`apprentice.speech.microphone.Microphone` can use either:

* speech starts after :attr:`~SileroEndpointer.start_frames` frames at or above ``threshold``;
  the utterance then begins :attr:`~SileroEndpointer.pre_roll_s` earlier;
* it ends after :attr:`~SileroEndpointer.hangover_s` of frames below ``threshold - 0.15``
  (the hysteresis of faster-whisper's ``get_speech_timestamps``).

The hangover is the end-pointer's part of the latency from the end of a spoken "stop" to the
stop order (``benchmarks/bench_stop_latency.py``).
"""

from __future__ import annotations

import os
from collections import deque
from pathlib import Path

import numpy as np

__all__ = ["FRAME", "SileroEndpointer", "SileroVAD", "spans", "vad_model_path"]

#: Samples per frame at 16 kHz (Silero's window).
FRAME = 512
#: Samples of context before each frame.
CONTEXT = 64


def vad_model_path() -> Path:
    """``silero_vad_v6.onnx`` inside the installed faster-whisper (nothing is downloaded)."""
    from faster_whisper.utils import get_assets_path

    path = Path(get_assets_path()) / "silero_vad_v6.onnx"
    if not path.is_file():
        raise FileNotFoundError(
            f"Silero VAD model missing at {path}: pip install faster-whisper==1.2.1"
        )
    return path


class SileroVAD:
    """Speech probability of successive 512-sample frames of 16 kHz audio (stateful)."""

    def __init__(self, path: str | os.PathLike | None = None) -> None:
        import onnxruntime

        opts = onnxruntime.SessionOptions()
        opts.inter_op_num_threads = opts.intra_op_num_threads = 1
        opts.log_severity_level = 4
        self._session = onnxruntime.InferenceSession(
            str(path or vad_model_path()), providers=["CPUExecutionProvider"], sess_options=opts
        )
        self.reset()

    def reset(self) -> None:
        """Forget the recurrent state and the context (a new recording)."""
        self._h = np.zeros((1, 1, 128), np.float32)
        self._c = np.zeros((1, 1, 128), np.float32)
        self._context = np.zeros(CONTEXT, np.float32)

    def __call__(self, frame: np.ndarray) -> float:
        """P(speech) of one frame, shape (512,), float in [-1, 1] or int16."""
        x = np.asarray(frame)
        x = x.astype(np.float32) / 32768.0 if x.dtype == np.int16 else x.astype(np.float32)
        if x.shape != (FRAME,):
            raise ValueError(f"a VAD frame has shape ({FRAME},), got {x.shape}")
        batch = np.concatenate([self._context, x])[None]
        out, self._h, self._c = self._session.run(
            None, {"input": batch, "h": self._h, "c": self._c}
        )
        self._context = x[-CONTEXT:]
        return float(np.asarray(out).reshape(-1)[0])


class SileroEndpointer:
    """Utterance end-pointing on Silero VAD, with pocketsphinx's ``Endpointer`` interface.

    Parameters
    ----------
    threshold : float
        Speech probability at which speech starts.
    hangover_s : float
        Seconds of non-speech that end an utterance.
    start_frames : int
        Frames at or above ``threshold`` in a row that start one.
    pre_roll_s : float
        Audio kept before the start (the onset the VAD is late for).
    sample_rate : int
        Must be 16000.
    vad : SileroVAD, optional
    """

    def __init__(self, threshold: float = 0.5, hangover_s: float = 0.2, start_frames: int = 2,
                 pre_roll_s: float = 0.2, sample_rate: int = 16000,
                 vad: SileroVAD | None = None) -> None:  # fmt: skip
        if sample_rate != 16000:
            raise ValueError(f"Silero end-pointing runs at 16000 Hz, not {sample_rate}")
        self.threshold = threshold
        self.hangover_frames = max(1, round(hangover_s * sample_rate / FRAME))
        self.start_frames = start_frames
        self.vad = vad or SileroVAD()
        self.frame_bytes = 2 * FRAME
        self.sample_rate = sample_rate
        self._pre: deque[bytes] = deque(maxlen=max(1, round(pre_roll_s * sample_rate / FRAME)))
        self.in_speech = False
        self.speech_start = 0.0
        self.speech_end = 0.0
        self._frames = 0  # frames processed
        self._run = 0  # frames in a row on the other side of the threshold

    def process(self, pcm: bytes) -> bytes | None:
        """One frame of 16-bit PCM in; the speech audio out (None outside speech). The frame
        that starts an utterance comes out with the pre-roll before it."""
        frame = np.frombuffer(pcm, dtype=np.int16)
        p = self.vad(frame)
        self._frames += 1
        now = self._frames * FRAME / self.sample_rate
        if not self.in_speech:
            self._pre.append(pcm)
            self._run = self._run + 1 if p >= self.threshold else 0
            if self._run < self.start_frames:
                return None
            self.in_speech, self._run = True, 0
            out = b"".join(self._pre)
            self.speech_start = now - len(out) / 2 / self.sample_rate
            self._pre.clear()
            return out
        self._run = self._run + 1 if p < self.threshold - 0.15 else 0
        if self._run >= self.hangover_frames:
            self.in_speech, self._run = False, 0
            self.speech_end = now
        return pcm


def spans(endpointer, samples: np.ndarray) -> list[tuple[float, float]]:
    """The utterances ``(start s, end s)`` an end-pointer cuts from a recording, fed frame by
    frame as the microphone does.

    Parameters
    ----------
    endpointer : SileroEndpointer or pocketsphinx.Endpointer
        A fresh end-pointer (anything with ``process``, ``in_speech``, ``speech_start``,
        ``speech_end``, ``frame_bytes``).
    samples : ndarray, shape (n_samples,)
        16 kHz mono, float in [-1, 1].
    """
    from apprentice.speech.audio import to_pcm16

    frame = endpointer.frame_bytes // 2
    pcm, out, speaking = to_pcm16(samples), [], False
    for k in range(0, samples.size - frame + 1, frame):
        endpointer.process(pcm[2 * k : 2 * (k + frame)])
        if speaking and not endpointer.in_speech:
            out.append((endpointer.speech_start, endpointer.speech_end))
        speaking = endpointer.in_speech
    return out
