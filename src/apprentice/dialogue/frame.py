"""The NLU frame: what the operator wants (intent) and the values they gave (slots)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from apprentice.messages import Message, register_topic

__all__ = ["FRAME_TOPIC", "GUI_TOPIC", "Frame", "GuiCommand"]

FRAME_TOPIC = "dialogue/frame"
"""Topic carrying :class:`Frame` from the NLU to the dialogue manager."""
GUI_TOPIC = "gui/command"
"""Topic carrying :class:`GuiCommand` from the operator GUI to the dialogue manager."""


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
    refused : list of dict
        Numbers heard that cannot be used (infinite, zero, negative, out of range), each
        :meth:`apprentice.dialogue.quantities.Refusal.to_dict`; they are not among ``slots``.
    """

    intent: str
    slots: dict[str, Any] = Field(default_factory=dict)
    text: str = ""
    source: Literal["rules", "classifier", "none"] = "rules"
    confidence: float = Field(default=1.0, ge=0.0, le=1.0)
    rule: str | None = None
    urgent: bool = False
    refused: list[dict[str, Any]] = Field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """``{"intent": ..., "slots": {...}}``: the frame as ``apprentice nlu`` prints it (with
        ``"refused": [...]`` when a number was refused)."""
        out: dict[str, Any] = {"intent": self.intent, "slots": dict(self.slots)}
        if self.refused:
            out["refused"] = [dict(r) for r in self.refused]
        return out


class GuiCommand(Message):
    """A button pressed on the operator GUI.

    Attributes
    ----------
    command : str
        The intent the button stands for (``"stop"``, ``"execute"``, ``"teach_start"``,
        ``"affirm"``, ...), so a button and the spoken command go the same way.
    slots : dict
        Values chosen in the GUI (``{"figurine": "figurine_two"}``).
    urgent : bool
        True for the stop button.
    """

    command: str
    slots: dict[str, Any] = Field(default_factory=dict)
    urgent: bool = False


register_topic(FRAME_TOPIC, Frame)
register_topic(GUI_TOPIC, GuiCommand)
