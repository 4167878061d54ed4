"""Pictures: MuJoCo offscreen rendering (OSMesa), the matplotlib fallback, GIF animations."""

from __future__ import annotations

import itertools

import imageio.v3 as iio
import numpy as np
import pytest

from apprentice.robot.execution import ExecutionResult
from apprentice.robot.glue import deposit
from apprentice.robot.kinematics import REST_POSTURE, Kinematics
from apprentice.robot.render import SceneRenderer


def _glue_square():
    xy = np.array([[-60.0, -60], [60, -60], [60, 60], [-60, 60], [-60, -60]])
    dense = np.vstack([np.linspace(a, b, 40) for a, b in itertools.pairwise(xy)])
    path = np.column_stack([dense, np.full(len(dense), 3.0)])
    return path, deposit(path, np.ones(len(path), dtype=bool), "continuous")


def _yellow(image: np.ndarray) -> int:
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return int(((r > 180) & (g > 150) & (b < 90)).sum())


@pytest.mark.parametrize("backend", ["mujoco", "matplotlib"])
def test_glue_shows_from_the_top(backend):
    _, glue = _glue_square()
    with SceneRenderer(width=320, height=240, backend=backend) as renderer:
        bare = renderer.render(REST_POSTURE, camera="top", show_robot=False)
        glued = renderer.render(REST_POSTURE, glue=glue, camera="top", show_robot=False)
        assert renderer.backend == backend
    assert glued.shape == (240, 320, 3) and glued.dtype == np.uint8
    assert _yellow(bare) == 0
    assert _yellow(glued) > 50


def test_overview_png_and_robot_visibility(tmp_path):
    with SceneRenderer(width=160, height=120, backend="mujoco") as renderer:
        path = renderer.save(tmp_path / "cell.png", REST_POSTURE, shadows=False)
        with_arm = renderer.render(REST_POSTURE, camera="top", shadows=False)
        without = renderer.render(REST_POSTURE, camera="top", show_robot=False, shadows=False)
    image = iio.imread(path)
    assert image.shape == (120, 160, 3) and image.std() > 10
    assert np.abs(with_arm.astype(int) - without).mean() > 5  # the arm hides part of the plate


def test_animation_gif(tmp_path):
    path_mm, glue = _glue_square()
    kin = Kinematics()
    joints, _ = kin.solve_path(path_mm[::8], REST_POSTURE)
    executed = path_mm[::8]
    result = ExecutionResult(
        t=np.arange(len(joints)) * 0.02,
        planned=executed,
        executed=executed,
        joints=joints,
        valve_open=np.ones(len(joints), dtype=bool),
        glue=glue,
        tau=1.0,
        speed_mm_s=50.0,
        completed=True,
    )
    with SceneRenderer(width=96, height=72, backend="mujoco") as renderer:
        gif = renderer.animate(result, tmp_path / "run.gif", max_frames=6)
    frames = iio.imread(gif, index=None)
    assert frames.shape[0] == 6
    # the glue grows: later frames show more of it
    assert _yellow(frames[-1]) >= _yellow(frames[1])


def test_bad_backend():
    with pytest.raises(ValueError, match="backend must be"):
        SceneRenderer(backend="vulkan")
