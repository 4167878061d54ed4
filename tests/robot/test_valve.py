"""Where the glue valve opens: along the asked part of any workpiece's outline, never more."""

from __future__ import annotations

import numpy as np
import pytest

from apprentice.messages import TaskParameters
from apprentice.robot.figurines import Figurine, describe, figurine
from apprentice.robot.valve import valve_open


def _params(figurine_name: str, part: str) -> TaskParameters:
    return TaskParameters(
        figurine=figurine_name, part=part, speed_mm_s=20.0, glue_type="continuous"
    )


@pytest.mark.parametrize("part", ["head", "body"])
def test_a_workpiece_given_as_data_opens_where_its_shipped_twin_does(part):
    bear = figurine("figurine_one")
    owl = Figurine.from_description("owl", describe(bear))  # the bear's shape, stored as data
    planned = bear.path_3d("outline")
    shipped = valve_open(planned, _params("figurine_one", part), bear)
    as_data = valve_open(planned, _params("owl", part), owl)
    # the same but where two segments meet (a point equally near both; the outline read back
    # from its description is sampled anew)
    assert (as_data != shipped).sum() <= 2
    assert 0 < shipped.mean() < 1  # some of the path, not all of it


def test_the_head_is_the_heads_share_of_the_outline():
    bear = figurine("figurine_one")
    planned = bear.path_3d("outline")
    open_ = valve_open(planned, _params("figurine_one", "head"), bear)
    lengths = bear.part_lengths()
    share = np.linalg.norm(np.diff(planned[:, :2], axis=0), axis=1)[open_[1:]].sum()
    assert share == pytest.approx(lengths["head"], rel=0.05)


def test_a_part_of_a_workpiece_without_an_outline_is_refused():
    planned = figurine("figurine_one").path_3d("outline")
    with pytest.raises(ValueError, match="cannot glue the head of cat: its outline is not known"):
        valve_open(planned, _params("cat", "head"))
    assert valve_open(planned, _params("cat", "outline")).all()  # the whole path is the path
