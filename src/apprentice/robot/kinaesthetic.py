"""Kinaesthetic teaching as a demonstration source for the skill server.

:class:`KinaestheticDemonstrations` implements :class:`apprentice.skills.DemonstrationSource`:
``record("figurine_one")`` has the (virtual) operator guide the compliant arm once around the
figurine's whole outline, ``record("figurine_one/head")`` along its head only; the recording is
the robot's own measurement at 50 Hz (see :mod:`apprentice.robot.teaching`), taken through
:meth:`LAPController.teach`, so every cycle is safety-checked and published like an execution.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

from apprentice.robot.controller import LAPController
from apprentice.robot.demonstration import Demonstration
from apprentice.robot.figurines import FIGURINES, PARTS, figurine
from apprentice.robot.teaching import VirtualOperator

__all__ = ["KinaestheticDemonstrations"]

logger = logging.getLogger(__name__)


class KinaestheticDemonstrations:
    """Demonstrations guided by a virtual operator on the simulated arm.

    Parameters
    ----------
    controller : LAPController
        The controller of the simulated arm.
    heads_from : mapping of str to str, optional
        ``{"figurine_one": "figurine_two"}``: when asked for ``"figurine_one/head"``, the
        operator traces the rabbit's head instead (re-teaching a learned task with a new head).
    mean_speed : float
        The operator's mean tool speed, mm/s.
    tremor_mm : float
        Amplitude of the hand's tremor, mm.
    seed : int
        Seed of the tremor (each recording adds its count to it, so no two are the same).

    Attributes
    ----------
    recorded : list of Demonstration
        Every demonstration recorded so far, in order.
    """

    def __init__(
        self,
        controller: LAPController,
        heads_from: Mapping[str, str] | None = None,
        mean_speed: float = 40.0,
        tremor_mm: float = 0.25,
        seed: int = 0,
    ) -> None:
        self.controller = controller
        self.heads_from = dict(heads_from or {})
        self.mean_speed = float(mean_speed)
        self.tremor_mm = float(tremor_mm)
        self.seed = int(seed)
        self.recorded: list[Demonstration] = []

    def operator_for(self, label: str) -> VirtualOperator:
        """The virtual operator who demonstrates ``label`` (``"F"`` or ``"F/part"``).

        Raises
        ------
        KeyError
            If the figurine or the part is unknown, or the part is not one stroke (``"body"``).
        """
        name, _, part = label.partition("/")
        part = part or "outline"
        if name not in FIGURINES or part not in PARTS:
            raise KeyError(
                f"cannot demonstrate {label!r}: figurines are {sorted(FIGURINES)}, "
                f"parts {sorted(PARTS)}"
            )
        shape = figurine(self.heads_from.get(name, name) if part == "head" else name)
        try:
            path = shape.path_3d(part)
        except ValueError as exc:
            raise KeyError(f"cannot demonstrate {label!r}: {exc}") from None
        if part == "outline":  # the hand pauses at the corners between the segments
            strokes = tuple(seg.s_stop for seg in shape.segments[:-1])
        else:
            strokes = ()
        return VirtualOperator(
            path,
            strokes=strokes,
            mean_speed=self.mean_speed,
            tremor_mm=self.tremor_mm,
            seed=self.seed + len(self.recorded),
        )

    def record(self, label: str) -> Demonstration:
        """Guide the arm along ``label`` and return the robot's recording.

        Raises
        ------
        KeyError
            If there is nothing to demonstrate under ``label``.
        apprentice.robot.controller.RobotFault
            If a fault or a stop request ends the session.
        """
        operator = self.operator_for(label)
        demo = self.controller.teach(operator, label=label)
        self.recorded.append(demo)
        logger.info("recorded %r kinaesthetically: %r", label, demo)
        return demo
