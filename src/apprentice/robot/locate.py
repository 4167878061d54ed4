"""Where on a learned path a partial demonstration belongs (the Adapt step's first half).

Light on purpose (numpy and dmpplus only, no MuJoCo), so that the skill server's playback
controller can use the LAP controller's own rule without loading the simulation.
"""

from __future__ import annotations

import numpy as np

from apprentice.robot.demonstration import Demonstration
from apprentice.robot.task_model import TaskModel, default_times, tool_path

#: Distance within which a partial demonstration's end points must lie from the learned path, mm.
LOCATE_TOLERANCE_MM = 10.0


def locate(model: TaskModel, partial: Demonstration) -> tuple[float, float, float]:
    """Where on the learned path a partial demonstration belongs.

    The learned trajectory is rolled out at its demonstration's times; the segment starts at the
    sample nearest to the partial demonstration's first point and ends at the sample nearest to its
    last point after that start.

    Returns
    -------
    t_start, t_end : float
        Times on the learned trajectory, s.
    gap_mm : float
        The larger of the two end-point distances, mm.

    Raises
    ------
    ValueError
        If an end point is farther than :data:`LOCATE_TOLERANCE_MM` from the learned path.
    """
    y = tool_path(model)
    t = default_times(model)
    d_start = np.linalg.norm(y - partial.position[0], axis=1)
    i0 = int(np.argmin(d_start))
    d_end = np.linalg.norm(y[i0 + 1 :] - partial.position[-1], axis=1)
    if len(d_end) == 0:
        raise ValueError("the partial demonstration starts at the end of the learned path")
    i1 = i0 + 1 + int(np.argmin(d_end))
    gap = max(float(d_start[i0]), float(d_end[i1 - i0 - 1]))
    if gap > LOCATE_TOLERANCE_MM:
        raise ValueError(
            f"partial demonstration {partial.label!r} does not start and end on the learned path: "
            f"its end points are {d_start[i0]:.1f} and {d_end[i1 - i0 - 1]:.1f} mm away "
            f"(tolerance {LOCATE_TOLERANCE_MM} mm)"
        )
    return float(t[i0]), float(t[i1]), gap
