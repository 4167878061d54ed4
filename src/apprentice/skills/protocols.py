"""What the skill server needs from the robot side: a controller, its result, a demo source.

These are structural types (:class:`typing.Protocol`): a robot controller implements them by having
the methods, without importing this module, so the robot package stays below the skill server.
A type checker verifies each implementation where the composition root hands it to the server
(``apprentice.app``); at run time the server checks that the methods exist.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

    from apprentice.messages import TaskParameters
    from apprentice.robot.demonstration import Demonstration
    from apprentice.robot.task_model import TaskModel

__all__ = ["DemonstrationSource", "ExecutionReport", "RobotController"]


class ExecutionReport(Protocol):
    """What one :meth:`RobotController.produce` reports to the skill server."""

    @property
    def completed(self) -> bool:
        """False if a stop or a fault ended the execution early."""
        ...

    @property
    def glue_used_ml(self) -> float:
        """Glue laid by the execution, ml (0 without a glue head)."""
        ...

    def summary(self) -> dict[str, Any]:
        """Key figures as plain JSON-friendly values (for events, logs and the dialogue), with
        at least ``samples``, ``planned_samples``, ``phase_start`` and ``phase_end``."""
        ...


@runtime_checkable
class RobotController(Protocol):
    """What the skill server needs from a robot controller (Learn, Adapt, Produce).

    ``apprentice.robot.controller.LAPController`` implements it on the simulated iiwa;
    :class:`~apprentice.skills.playback.RecordedDemonstrationController` without a robot.
    """

    def learn(self, demonstration: Demonstration, phi: float) -> TaskModel:
        """A DMP+ model of a full demonstration (smallest kernel count with MSE < ``phi``);
        a pose DMP+ of path and nozzle pointing if the demonstration tilts the nozzle."""
        ...

    def adapt(self, model: TaskModel, partial_demonstration: Demonstration) -> TaskModel:
        """``model`` with the stretch that ``partial_demonstration`` re-teaches replaced."""
        ...

    def produce(
        self, model: TaskModel, params: TaskParameters, start_phase: float = ...
    ) -> ExecutionReport:
        """Execute ``model`` with the task's glue parameters from phase ``start_phase`` of the
        path (0, the default: all of it; a stopped execution's ``phase_end``, in its summary:
        the rest of it, without laying glue again where it was laid); blocks until done or
        stopped."""
        ...

    def stop(self, reason: str = ...) -> None:
        """Stop the robot now, saying why (callable from any thread while :meth:`produce` runs)."""
        ...

    def status(self) -> Mapping[str, Any] | DataclassInstance:
        """The controller's state: a mapping, or a dataclass, with at least a ``state``
        (``"idle"``, ``"executing"``, ``"stopped"``, ...) and a ``progress`` in [0, 1]."""
        ...


@runtime_checkable
class DemonstrationSource(Protocol):
    """Where demonstrations come from: kinaesthetic teaching, or recordings."""

    def record(self, label: str) -> Demonstration:
        """One demonstration; ``label`` is ``"<figurine>"`` for a whole outline or
        ``"<figurine>/<part>"`` for a partial one. Raises KeyError if there is none."""
        ...
