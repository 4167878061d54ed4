"""The NLU frame: what the operator wants (intent) and the values they gave (slots)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from apprentice.messages import Message, register_topic

__all__ = ["FRAME_TOPIC", "Frame"]

FRAME_TOPIC = "dialogue/frame"
"""Topic carrying :class:`Frame` from the NLU to the dialogue manager."""


class Frame(Message):
    """One understood operator utterance.

    Attributes
    ----------
    intent : str
        One of :data:`apprentice.dialogue.nlu.grammar.INTENTS` or ``"unknown"``.
    slots : dict
        Slot name -> value, e.g. ``{"part": "head", "speed_mm_s": 30.0}``; see
        :mod:`apprentice.dialogue.nlu.entities` for the slot vocabulary.
    text : str
        The utterance as given.
    source : {"rules", "classifier", "none"}
        Which stage produced the intent (the grammar, the statistical fallback, or neither).
    confidence : float
        1 for a grammar match; the classifier's posterior otherwise.
    rule : str or None
        Name of the grammar rule that matched, when the grammar decided.
    urgent : bool
        True for a stop order, so the bus hands it to the dialogue manager before anything else.
    """

    intent: str
    slots: dict[str, Any] = Field(default_factory=dict)
    text: str = ""
    source: Literal["rules", "classifier", "none"] = "rules"
    confidence: float = Field(default=1.0, ge=0.0, le=1.0)
    rule: str | None = None
    urgent: bool = False

    def to_dict(self) -> dict[str, Any]:
        """``{"intent": ..., "slots": {...}}``: the frame as ``apprentice nlu`` prints it."""
        return {"intent": self.intent, "slots": dict(self.slots)}


register_topic(FRAME_TOPIC, Frame)
