"""The NLU on the bus: operator utterances in, frames out."""

from __future__ import annotations

from apprentice.bus import Bus, Subscription, Unit
from apprentice.dialogue.frame import FRAME_TOPIC
from apprentice.dialogue.nlu import NLU
from apprentice.dialogue.vocabulary import Vocabulary
from apprentice.messages import Utterance, Workpieces, topics

__all__ = ["NLUUnit"]


class NLUUnit(Unit):
    """Parses every :class:`~apprentice.messages.Utterance` on ``topics.UTTERANCE`` and
    publishes its :class:`~apprentice.dialogue.frame.Frame` on ``FRAME_TOPIC`` (a stop order as
    an urgent frame). A recogniser's confidence below 1 is carried into the frame's. Each
    :class:`~apprentice.messages.Workpieces` on ``topics.WORKPIECES`` reloads the NLU's
    vocabulary, so that a workpiece added to the knowledge base is understood from then on.
    An NLU that :attr:`~apprentice.dialogue.nlu.NLU.waits` on a translation engine parses in a
    worker thread (one utterance at a time, in order), so that the bus loop goes on meanwhile.

    Parameters
    ----------
    bus : Bus
    nlu : NLU, optional
        The parser (a default one is built, and its classifier trained, at start).
    vocabulary : Vocabulary, optional
        The vocabulary to start with (the NLU's own if not given).
    """

    def __init__(
        self,
        bus: Bus,
        nlu: NLU | None = None,
        name: str = "nlu",
        vocabulary: Vocabulary | None = None,
    ):
        super().__init__(bus, name=name)
        self._nlu = nlu
        self.vocabulary = vocabulary
        self.subscription: Subscription | None = None
        self._parsing = 0

    @property
    def nlu(self) -> NLU:
        """The parser (made when the unit starts, or first needed, if none was given)."""
        if self._nlu is None:
            self._nlu = NLU()
        return self._nlu

    async def on_start(self) -> None:
        await self.to_thread(self._prepare)  # the grammar is compiled off the loop
        self.subscription = self.subscribe(topics.UTTERANCE, self._on_utterance)
        self.subscribe(topics.WORKPIECES, self._on_workpieces, inline=True)

    def _prepare(self) -> None:
        """Make the parser (if none was given) and load the vocabulary into it."""
        if self.vocabulary is not None:
            self.nlu.reload(self.vocabulary)
        else:
            _ = self.nlu

    def _on_workpieces(self, message: Workpieces) -> None:
        self.vocabulary = Vocabulary.from_workpieces(message.workpieces)
        self.nlu.reload(self.vocabulary)
        self.log.info("vocabulary reloaded: %d workpieces", len(message.workpieces))

    @property
    def pending(self) -> int:
        """Utterances waiting to be parsed, or being parsed in the worker thread."""
        waiting = self.subscription.pending if self.subscription is not None else 0
        return waiting + self._parsing

    async def _on_utterance(self, utterance: Utterance) -> None:
        if self.nlu.waits:
            self._parsing += 1
            try:
                frame = await self.to_thread(self.nlu.parse, utterance.text)
            finally:
                self._parsing -= 1
        else:
            frame = self.nlu.parse(utterance.text)
        if utterance.confidence < 1.0:
            frame = frame.model_copy(update={"confidence": frame.confidence * utterance.confidence})
        self.log.debug("%r -> %s %s", utterance.text, frame.intent, frame.slots)
        self.bus.publish(FRAME_TOPIC, frame)
