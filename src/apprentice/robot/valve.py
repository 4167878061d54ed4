"""Where the glue valve opens: along the requested part of a figurine, on the planned path."""

from __future__ import annotations

import numpy as np

from apprentice.messages import TaskParameters
from apprentice.robot.figurines import Figurine
from apprentice.robot.teaching import distance_to_polyline

__all__ = ["VALVE_DISTANCE_MM", "valve_open"]

#: Distance from the figurine outline beyond which the glue valve stays shut, mm.
VALVE_DISTANCE_MM = 10.0


def valve_open(
    planned: np.ndarray, params: TaskParameters, shape: Figurine | None = None
) -> np.ndarray:
    """Whether the valve is open at each planned point.

    Open where the planned point's nearest segment of the workpiece's outline belongs to the
    chosen part (and lies within :data:`VALVE_DISTANCE_MM`); everywhere for the whole outline.

    Parameters
    ----------
    planned : array, shape (n, 3)
        Planned tip positions, workpiece frame, mm.
    params : TaskParameters
        ``part`` (default the outline) and ``figurine``.
    shape : Figurine, optional
        The workpiece's outline, with its parts; needed for any part but the whole outline.

    Returns
    -------
    array of bool, shape (n,)

    Raises
    ------
    ValueError
        If the part is unknown, or no outline is given to tell where it lies (the valve never
        opens along more than was asked).
    """
    part = params.part or "outline"
    if part == "outline":
        return np.ones(len(planned), dtype=bool)
    if shape is None:
        raise ValueError(
            f"cannot glue the {part} of {params.figurine}: its outline is not known to the robot"
        )
    wanted = shape.parts.get(part)
    if wanted is None:
        raise ValueError(f"unknown part {part!r}; known parts: {sorted(shape.parts)}")
    distance = np.array(
        [
            distance_to_polyline(planned[:, :2], shape.points[seg.start : seg.stop + 1])
            for seg in shape.segments
        ]
    )
    nearest = np.argmin(distance, axis=0)
    in_part = np.isin(nearest, [i for i, seg in enumerate(shape.segments) if seg.name in wanted])
    return in_part & (distance.min(axis=0) < VALVE_DISTANCE_MM)
