"""The NLU on the bus: operator utterances in, frames out."""

from __future__ import annotations

from apprentice.bus import Bus, Unit
from apprentice.dialogue.frame import FRAME_TOPIC
from apprentice.dialogue.nlu import NLU
from apprentice.messages import Utterance, topics

__all__ = ["NLUUnit"]


class NLUUnit(Unit):
    """Parses every :class:`~apprentice.messages.Utterance` on ``topics.UTTERANCE`` and
    publishes its :class:`~apprentice.dialogue.frame.Frame` on ``FRAME_TOPIC`` (a stop order as
    an urgent frame). A recogniser's confidence below 1 is carried into the frame's.

    Parameters
    ----------
    bus : Bus
    nlu : NLU, optional
        The parser (a default one is built, and its classifier trained, at start).
    """

    def __init__(self, bus: Bus, nlu: NLU | None = None, name: str = "nlu"):
        super().__init__(bus, name=name)
        self.nlu = nlu
        self.subscription = None

    async def on_start(self) -> None:
        if self.nlu is None:
            self.nlu = NLU()
        self.subscription = self.subscribe(topics.UTTERANCE, self._on_utterance)

    @property
    def pending(self) -> int:
        """Utterances waiting to be parsed."""
        return self.subscription.pending if self.subscription is not None else 0

    def _on_utterance(self, utterance: Utterance) -> None:
        frame = self.nlu.parse(utterance.text)
        if utterance.confidence < 1.0:
            frame = frame.model_copy(update={"confidence": frame.confidence * utterance.confidence})
        self.log.debug("%r -> %s %s", utterance.text, frame.intent, frame.slots)
        self.bus.publish(FRAME_TOPIC, frame)
