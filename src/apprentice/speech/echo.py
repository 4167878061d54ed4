"""Acoustic echo cancellation: the robot's own voice taken out of what the microphone hears.

The microphone beside the robot hears its loudspeaker. The robot knows what it plays (the *far
end*, or reference), so the echo can be estimated and subtracted: an adaptive filter models the
path loudspeaker -> room -> microphone and removes the filtered reference from the microphone's
signal, leaving the operator's voice (the *near end*). This is speexdsp's multidelay
block-frequency-domain adaptive filter (MDF, Soo & Pang 1990, with Valin's 2007 learning-rate
control), followed by its preprocessor's residual-echo suppression, called through ``ctypes`` on
Debian's ``libspeexdsp1``.

The filter must span the echo's delay (the sound device's output and input latency) and the
room's reverberation: :data:`TAIL_S` = 1.024 s, chosen on the *training* voices in simulated
rooms (RT60 0.2-0.6 s, 10-80 ms delay) among 0.128, 0.256, 0.512 and 1.024 s by the stop orders
taken over the robot's voice (docs/speech.md). The filter adapts continuously, so one canceller
should serve a whole session: from a cold start it removes only 3-7 dB of the echo in the first
second, after a few of the robot's sentences 15-30 dB (scratch measurements, docs/speech.md).

With ``--echo-cancel`` the chat runs it in the sound device's own process
(:mod:`apprentice.speech.duplex`), where the echo's delay stays fixed while the machine is not
busy (docs/speech.md); ``benchmarks/bench_echo.py`` measures it offline in simulated rooms.
"""

from __future__ import annotations

import ctypes
import ctypes.util

import numpy as np

__all__ = ["TAIL_S", "EchoCanceller", "speexdsp"]

#: Length of the echo path the filter models, in seconds (see the module docstring).
TAIL_S = 1.024

#: speex_echo.h and speex_preprocess.h request numbers.
_ECHO_SET_SAMPLING_RATE = 24
_PREPROCESS_SET_DENOISE = 0
_PREPROCESS_SET_ECHO_STATE = 24

_library: ctypes.CDLL | None = None


def speexdsp() -> ctypes.CDLL:
    """libspeexdsp with the prototypes used here, loaded once.

    Raises
    ------
    FileNotFoundError
        When the library is not installed (the message says what to install).
    """
    global _library
    if _library is None:
        name = ctypes.util.find_library("speexdsp")
        if name is None:
            raise FileNotFoundError(
                "libspeexdsp not found (the echo canceller): apt-get install libspeexdsp1"
            )
        lib = ctypes.CDLL(name)
        state, pcm, c_int = ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int
        lib.speex_echo_state_init.restype = state
        lib.speex_echo_state_init.argtypes = [c_int, c_int]
        lib.speex_echo_cancellation.argtypes = [state, pcm, pcm, pcm]
        lib.speex_echo_ctl.argtypes = [state, c_int, ctypes.c_void_p]
        lib.speex_echo_state_destroy.argtypes = [state]
        lib.speex_preprocess_state_init.restype = state
        lib.speex_preprocess_state_init.argtypes = [c_int, c_int]
        lib.speex_preprocess_ctl.argtypes = [state, c_int, ctypes.c_void_p]
        lib.speex_preprocess_run.argtypes = [state, pcm]
        lib.speex_preprocess_state_destroy.argtypes = [state]
        _library = lib
    return _library


class EchoCanceller:
    """Removes the echo of the reference from the microphone's signal, one frame at a time.

    Parameters
    ----------
    frame : int
        Samples per frame (10-30 ms of audio suits the filter).
    rate : int
        Sample rate, in Hz.
    tail_s : float
        Length of the echo path modelled, in seconds (:data:`TAIL_S`).

    Raises
    ------
    FileNotFoundError
        When libspeexdsp is not installed.
    ValueError
        For a frame, rate or tail that is not positive.
    """

    def __init__(self, frame: int, rate: int, tail_s: float = TAIL_S) -> None:
        for name, value in (("frame", frame), ("rate", rate), ("tail_s", tail_s)):
            if not value > 0:
                raise ValueError(f"{name} must be positive, got {value!r}")
        self.frame, self.rate, self.tail_s = int(frame), int(rate), float(tail_s)
        self._lib = speexdsp()
        self._echo = self._lib.speex_echo_state_init(self.frame, round(tail_s * self.rate))
        self._lib.speex_echo_ctl(self._echo, _ECHO_SET_SAMPLING_RATE,
                                 ctypes.byref(ctypes.c_int(self.rate)))  # fmt: skip
        self._post = self._lib.speex_preprocess_state_init(self.frame, self.rate)
        # only the residual-echo suppression: the recogniser was tuned on speech that is not
        # denoised (and the preprocessor's gain control and dereverberation are off by default)
        self._lib.speex_preprocess_ctl(self._post, _PREPROCESS_SET_DENOISE,
                                       ctypes.byref(ctypes.c_int(0)))  # fmt: skip
        self._lib.speex_preprocess_ctl(self._post, _PREPROCESS_SET_ECHO_STATE,
                                       ctypes.c_void_p(self._echo))  # fmt: skip

    def cancel(self, microphone: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """The microphone's frame with the echo of ``reference`` removed.

        Parameters
        ----------
        microphone : ndarray of int16, shape (frame,)
            What the microphone recorded.
        reference : ndarray of int16, shape (frame,)
            What the loudspeaker was given at the same time (zeros when the robot is silent);
            its echo may arrive up to ``tail_s`` later.

        Returns
        -------
        ndarray of int16, shape (frame,)
            The frame before this one, cleaned: the residual-echo suppressor works on
            overlapping frames and delays the signal by one frame.
        """
        mic = self._frame(microphone, "microphone")
        ref = self._frame(reference, "reference")
        out = np.empty(self.frame, np.int16)
        self._lib.speex_echo_cancellation(self._echo, mic.ctypes.data, ref.ctypes.data,
                                          out.ctypes.data)  # fmt: skip
        self._lib.speex_preprocess_run(self._post, out.ctypes.data)
        return out

    def _frame(self, x: np.ndarray, name: str) -> np.ndarray:
        x = np.asarray(x)
        if x.dtype != np.int16 or x.shape != (self.frame,):
            raise ValueError(f"{name} must be int16 of shape ({self.frame},), got {x.dtype} "
                             f"of shape {x.shape}")  # fmt: skip
        return np.ascontiguousarray(x)

    def close(self) -> None:
        """Free the filter's state (also done when the canceller is garbage-collected)."""
        if self._echo is not None:
            self._lib.speex_preprocess_state_destroy(self._post)
            self._lib.speex_echo_state_destroy(self._echo)
            self._echo = self._post = None

    def __del__(self) -> None:
        if getattr(self, "_echo", None) is not None:
            self.close()
