"""The re-learned stretch the workpiece view marks after a re-teach."""

from __future__ import annotations

import numpy as np

import dmpplus
from apprentice.robot.teaching import distance_to_polyline
from apprentice.skills import RecordedDemonstrationController, RecordedDemonstrations
from apprentice.station.telemetry import Telemetry, path_points


def test_the_marked_stretch_is_where_the_new_path_left_the_old_one():
    demos = RecordedDemonstrations.synthetic(heads_from={"figurine_one": "figurine_two"})
    bear = demos.record("figurine_one")
    partial = demos.record("figurine_one/head")  # the rabbit's longer ears
    controller = RecordedDemonstrationController()
    old = controller.learn(bear, phi=0.05)
    new = controller.adapt(old, partial)
    previous, path = old.rollout(), new.rollout()
    a, b = Telemetry._relearned_span(previous, new, partial)
    assert 0 < a < b <= len(path)
    # outside the stretch the new path runs along the old one ...
    outside = np.concatenate([path[: max(a - 5, 0)], path[b + 5 :]])
    assert distance_to_polyline(outside, previous).max() < 1.0
    # ... inside it, it is the new head, far from the old one in places
    assert distance_to_polyline(path[a:b], previous).max() > 5.0
    assert np.linalg.norm(path[a] - partial.position[0]) < 10.0
    assert np.linalg.norm(path[b - 1] - partial.position[-1]) < 10.0
    assert isinstance(new, dmpplus.DMPPlus)


def test_paths_are_thinned_and_keep_their_ends():
    path = np.column_stack([np.linspace(0, 100, 1001), np.zeros(1001), np.zeros(1001)])
    points = path_points(path, limit=100)
    assert len(points) <= 102
    assert points[0] == (0.0, 0.0) and points[-1] == (100.0, 0.0)
