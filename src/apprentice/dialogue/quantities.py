"""The numbers an operator may give, and the range each one must lie in to be used at all.

A number heard in an utterance keeps its sign, its magnitude and its unit; if it cannot be a
value of its slot (infinite, not a number, zero, negative, or outside :data:`QUANTITIES`' range)
it is *refused*: the NLU leaves it out of the frame's slots and records it in
:attr:`~apprentice.dialogue.frame.Frame.refused` as a :class:`Refusal`, and the dialogue manager
says what it heard and what the range is ("I heard minus 20 millimetres per second; a speed must
be between 1 and 100 millimetres per second."). These ranges are the plausible ones for any
gluing cell; the knowledge base narrows them by glue type and material.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["QUANTITIES", "Quantity", "Refusal", "admissible", "spoken_number"]


@dataclass(frozen=True)
class Quantity:
    """A numeric slot and its admissible range.

    Attributes
    ----------
    noun : str
        What the value is, in words ("a speed").
    unit : str
        Its unit, in words ("millimetres per second").
    low, high : float
        The closed range a value must lie in.
    """

    noun: str
    unit: str
    low: float
    high: float

    def admits(self, value: float) -> bool:
        """Whether ``value`` is finite and within ``[low, high]``."""
        return math.isfinite(value) and self.low <= value <= self.high


#: slot -> its admissible range (``number``: a bare number, which answers one of the others or
#: names a figurine)
QUANTITIES: dict[str, Quantity] = {
    "speed_mm_s": Quantity("a speed", "millimetres per second", 1.0, 100.0),
    "point_spacing_mm": Quantity("the distance between glue points", "millimetres", 1.0, 100.0),
    "number": Quantity("a number", "", 1.0, 100.0),
}

_UNIT_WORDS = {
    "mm/s": "millimetres per second",
    "cm/s": "centimetres per second",
    "m/s": "metres per second",
    "in/s": "inches per second",
    "mm/min": "millimetres per minute",
    "mm": "millimetres",
    "cm": "centimetres",
}


def admissible(slot: str, value: Any) -> bool:
    """Whether ``value`` can be the value of ``slot`` (always true for a non-numeric slot)."""
    quantity = QUANTITIES.get(slot)
    if quantity is None:
        return True
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return quantity.admits(float(value))


def spoken_number(value: float | None) -> str:
    """A number as it is said back ("minus 20", "0.001"); too large to say: "a huge number"."""
    if value is None or not math.isfinite(value) or abs(value) >= 1e9:
        sign = "minus " if value is not None and value < 0 else ""
        return f"{sign}a number far too large"
    text = f"{abs(value):.6g}" if abs(value) >= 1e-4 or value == 0 else f"{abs(value):.1e}"
    return ("minus " if value < 0 else "") + text


@dataclass(frozen=True)
class Refusal:
    """A number that was heard but cannot be used.

    Attributes
    ----------
    slot : str
        The slot it was for (a key of :data:`QUANTITIES`).
    value : float or None
        The number as said, in its own unit (None when it is not a finite float).
    unit : str or None
        The unit token it was said with (``"cm/s"``), if any.
    """

    slot: str
    value: float | None
    unit: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (the frame carries it so)."""
        return {"slot": self.slot, "value": self.value, "unit": self.unit}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Refusal:
        """Inverse of :meth:`to_dict`."""
        return cls(str(data["slot"]), data.get("value"), data.get("unit"))

    def heard(self) -> str:
        """What was heard, in words ("minus 20 millimetres per second")."""
        unit = _UNIT_WORDS.get(self.unit or "", "")
        return f"{spoken_number(self.value)} {unit}".strip()

    def sentence(self, slot: str | None = None) -> str:
        """The explanation, for ``slot`` (a bare number's meaning) or the refusal's own slot."""
        quantity = QUANTITIES[slot or self.slot]
        unit = f" {quantity.unit}" if quantity.unit else ""
        return (
            f"I heard {self.heard()}; {quantity.noun} must be between "
            f"{quantity.low:g} and {quantity.high:g}{unit}."
        )
