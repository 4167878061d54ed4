"""Where the glue valve opens: along the requested part of a figurine, on the planned path."""

from __future__ import annotations

import numpy as np

from apprentice.messages import TaskParameters
from apprentice.robot.figurines import FIGURINES, PARTS, figurine
from apprentice.robot.teaching import distance_to_polyline

__all__ = ["VALVE_DISTANCE_MM", "valve_open"]

#: Distance from the figurine outline beyond which the glue valve stays shut, mm.
VALVE_DISTANCE_MM = 10.0


def valve_open(planned: np.ndarray, params: TaskParameters) -> np.ndarray:
    """Whether the valve is open at each planned point.

    Open where the planned point's nearest figurine segment belongs to the chosen part (and lies
    within :data:`VALVE_DISTANCE_MM`); everywhere for the whole outline or an unknown figurine.

    Parameters
    ----------
    planned : array, shape (n, 3)
        Planned tip positions, workpiece frame, mm.
    params : TaskParameters
        ``part`` (default the outline) and ``figurine``.

    Returns
    -------
    array of bool, shape (n,)

    Raises
    ------
    ValueError
        If the part is unknown.
    """
    part = params.part or "outline"
    if part == "outline" or params.figurine not in FIGURINES:
        return np.ones(len(planned), dtype=bool)
    shape = figurine(params.figurine)
    wanted = PARTS.get(part)
    if wanted is None:
        raise ValueError(f"unknown part {part!r}; known parts: {sorted(PARTS)}")
    distance = np.array(
        [
            distance_to_polyline(planned[:, :2], shape.points[seg.start : seg.stop + 1])
            for seg in shape.segments
        ]
    )
    nearest = np.argmin(distance, axis=0)
    in_part = np.isin(nearest, [i for i, seg in enumerate(shape.segments) if seg.name in wanted])
    return in_part & (distance.min(axis=0) < VALVE_DISTANCE_MM)
