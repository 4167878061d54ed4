"""Speech understanding end to end: recognise -> correct -> snap -> NLU frame.

This is the chain of the design brief's diagram (ASR n-best -> ASR correction -> NLU), used by
``apprentice listen``, ``apprentice chat --speech`` and the benchmark.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from apprentice.speech.asr import ENROLLED, Recogniser, Recognition
from apprentice.speech.correction import Corrector
from apprentice.speech.domain import DATA_DIR, DomainModels
from apprentice.speech.snap import Snapper

log = logging.getLogger(__name__)

#: The search the pipeline uses unless told otherwise (the benchmark says why).
DEFAULT_SEARCH = "grammar"

#: How many of the best hypotheses are searched for a stop order (see ``SpeechPipeline``).
STOP_WINDOW = 3
#: Words a bare stop order is made of ("stop", "stop the robot now", "halt").
STOP_WORDS = frozenset(
    {
        "stop",
        "halt",
        "emergency",
        "the",
        "robot",
        "arm",
        "now",
        "please",
        "everything",
        "it",
        "immediately",
    }
)


def corrector_path(search: str, directory: Path = DATA_DIR) -> Path:
    """Where the trained corrector for ``search`` lives."""
    return Path(directory) / f"corrector-{search}.json"


def load_corrector(search: str) -> Corrector:
    """The trained corrector for ``search``, or a FileNotFoundError naming the command to run."""
    path = corrector_path(search)
    if not path.exists():
        raise FileNotFoundError(
            f"no trained corrector at {path}: run 'python -m apprentice.speech.train' "
            "(see data/speech/README.md)"
        )
    return Corrector.load(path)


@dataclass(frozen=True)
class Understanding:
    """Everything the pipeline found out about one utterance.

    Attributes
    ----------
    recognition : Recognition
        The recogniser's n-best list and levels.
    corrected : str
        The corrector's sentence ("" if nothing was heard).
    text : str
        The final sentence, after snapping.
    snapped : bool
        Whether snapping changed the corrected sentence.
    frame : dict or None
        The NLU frame (``{"intent": ..., "slots": ...}``), None if nothing was heard.
    """

    recognition: Recognition
    corrected: str
    text: str
    snapped: bool
    frame: dict | None

    def to_dict(self) -> dict:
        """A JSON-ready dictionary (what ``apprentice listen`` prints)."""
        return {
            **self.recognition.to_dict(),
            "corrected": self.corrected,
            "text": self.text,
            "snapped": self.snapped,
            "frame": self.frame,
        }


@dataclass
class SpeechPipeline:
    """Recogniser, corrector, snapper and NLU, loaded on first use.

    Parameters
    ----------
    search : str
        Recogniser search (``"grammar"``, ``"lm"`` or ``"both"``); its own corrector is used.
    correct : bool
        Run the statistical corrector (otherwise the 1-best goes on).
    snap : bool
        Snap onto the nearest domain sentence when the NLU grammar does not accept the sentence.
    strict : bool
        Refuse audio that is not 16 kHz mono instead of converting it.
    safe_stop : bool
        Safety first: when one of the :data:`STOP_WINDOW` best hypotheses is a bare stop
        order (only :data:`STOP_WORDS`, such as "stop" or "halt the robot") and the sentence
        the corrector chose is not a stop, the stop order wins. A needless stop costs a
        restart; a missed one can hurt ("stop" is confused with "slow" by the recogniser).
    models : DomainModels, optional
        Defaults to :meth:`DomainModels.default`.
    speaker : path, optional
        The operator's speaker transform from ``apprentice enrol``.
    corrector : str, optional
        Which trained corrector (``data/speech/corrector-NAME.json``): by default the search's
        own, and for the grammar search with a speaker transform the one trained on enrolled
        voices (``"grammar+mllr"``).
    """

    search: str = DEFAULT_SEARCH
    correct: bool = True
    snap: bool = True
    strict: bool = False
    safe_stop: bool = True
    models: DomainModels | None = None
    speaker: str | os.PathLike | None = None
    corrector: str | None = None
    _parts: dict = field(default_factory=dict, init=False, repr=False)

    def _part(self, name: str):
        if name not in self._parts:
            if self.models is None:
                self.models = DomainModels.default()
            if name == "recogniser":
                self._parts[name] = Recogniser(self.models, search=self.search,
                                               strict=self.strict, mllr=self.speaker)  # fmt: skip
            elif name == "corrector":
                self._parts[name] = load_corrector(self._corrector_name())
            elif name == "nlu":
                from apprentice.dialogue.nlu import NLU

                self._parts[name] = NLU()
            else:
                nlu = self._part("nlu")
                self._parts[name] = Snapper(
                    self.models.sentences(), accepts=lambda t: nlu.parse(t).source == "rules"
                )
        return self._parts[name]

    def _corrector_name(self) -> str:
        if self.corrector:
            return self.corrector
        if self.speaker is not None and self.search == "grammar":
            return self.search + ENROLLED
        return self.search

    def post_process(self, nbest: list[str]) -> tuple[str, str, bool]:
        """Correct and snap an n-best list (texts, best first).

        Returns
        -------
        corrected : str
        final : str
        snapped : bool
        """
        if not nbest:
            return "", "", False
        corrected = self._part("corrector").correct(nbest).text if self.correct else nbest[0]
        if not self.snap:
            return corrected, corrected, False
        s = self._part("snapper").snap(corrected)
        if self.safe_stop:
            stop = self._stop_order(nbest[:STOP_WINDOW])
            if stop is not None and not self._is_stop(s.text):
                log.info("heard a stop order among the best hypotheses (%r): stopping", stop)
                return corrected, stop, s.snapped
        return corrected, s.text, s.snapped

    def _is_stop(self, text: str) -> bool:
        return self._part("nlu").parse(text).intent == "stop"

    def _stop_order(self, hypotheses: list[str]) -> str | None:
        """The first hypothesis that is a bare stop order, if any. Of a grammar search only
        the sentences the grammar accepts count: its n-best list also holds paths that stop
        inside the grammar, and "stop the" is the start of "stop the learning", not an order."""
        if self.search == "grammar" and self.models is not None:  # (post_process loaded them)
            hypotheses = [h for h in hypotheses if h in self.models.accepted]
        bare = (h for h in hypotheses if h and set(h.split()) <= STOP_WORDS)
        return next((h for h in bare if self._is_stop(h)), None)

    def understand(self, samples: np.ndarray, rate: int) -> Understanding:
        """Recognise, correct, snap and parse one utterance, shape (n,) or (n, channels)."""
        return self._finish(self._part("recogniser").recognise(samples, rate))

    def understand_file(self, path: str | os.PathLike) -> Understanding:
        """As :meth:`understand`, for an audio file."""
        return self._finish(self._part("recogniser").recognise_file(path))

    def _finish(self, rec: Recognition) -> Understanding:
        corrected, text, snapped = self.post_process([h.text for h in rec.nbest])
        frame = self._part("nlu").parse(text).to_dict() if text else None
        return Understanding(rec, corrected, text, snapped, frame)
