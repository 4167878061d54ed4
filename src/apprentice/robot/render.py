"""Pictures of the cell: offscreen MuJoCo rendering to PNG, a matplotlib fallback, and animations.

MuJoCo renders offscreen through OSMesa (software; Debian's ``libosmesa6``) or EGL (GPU). The
backend is chosen by ``MUJOCO_GL`` when MuJoCo is first imported; :mod:`apprentice.robot` sets it
to ``osmesa`` when it is not set. If no GL context can be made (no library, a broken driver), the
:class:`SceneRenderer` falls back to matplotlib: the arm as a chain of its joint positions over
the table and the workpiece, in the same camera views. Either way glue on the workpiece is drawn:
continuous beads as yellow capsules, glue dots as spheres.
"""

from __future__ import annotations

import itertools
import logging
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from apprentice.robot.execution import ExecutionResult
from apprentice.robot.glue import BEAD_WIDTH_MM, GlueDeposit, deposit
from apprentice.robot.kinematics import Kinematics
from apprentice.robot.model import ROBOT_GROUP, build_model

__all__ = ["SceneRenderer", "save_png"]

logger = logging.getLogger(__name__)

GLUE_RGBA = np.array([1.0, 0.85, 0.05, 1.0], dtype=np.float32)
OUTLINE_RGBA = np.array([0.35, 0.35, 0.4, 1.0], dtype=np.float32)
_EYE3 = np.eye(3).flatten()
_GLUE_LIFT_MM = 0.8  # draw the glue just above the plate
_MAX_SEGMENTS = 400  # per polyline
Camera = Literal["overview", "closeup", "top"]
#: how pictures are drawn: MuJoCo offscreen, matplotlib, or MuJoCo if it can
Backend = Literal["auto", "mujoco", "matplotlib"]


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB image (shape (height, width, 3), uint8) as PNG, atomically."""
    import imageio.v3 as iio

    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    iio.imwrite(tmp, image, extension=".png")
    tmp.replace(path)
    return path


class SceneRenderer:
    """Renders the cell at given joint angles, with glue on the workpiece.

    Parameters
    ----------
    model : mujoco.MjModel, optional
        The cell; default :func:`~apprentice.robot.model.build_model`.
    width, height : int
        Image size, pixels.
    backend : {"auto", "mujoco", "matplotlib"}
        ``"auto"`` tries MuJoCo's renderer and falls back to matplotlib.
    fast : bool
        Draw for speed, the live camera's choice: no multisampling of the offscreen buffer
        (the model's ``offsamples``, 4, halves the cost of a frame with OSMesa: about 15 against
        55 ms of CPU at 640 x 480, for slightly jagged edges) and primitives of 8 slices and 4
        stacks instead of 28 and 16 (a bead of 400 capsules then costs 9 instead of 70 ms; a
        3 mm bead looks the same).

    Attributes
    ----------
    backend : str
        The backend in use (``"mujoco"`` or ``"matplotlib"``).
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        width: int = 640,
        height: int = 480,
        backend: Backend = "auto",
        fast: bool = False,
    ) -> None:
        self.model = build_model() if model is None else model
        if fast:  # before the GL context is made: it holds the buffers and the primitives
            quality = self.model.vis.quality
            quality.offsamples, quality.numslices, quality.numstacks = 0, 8, 4
        self.data = mujoco.MjData(self.model)
        self.kinematics = Kinematics(self.model)
        self.width, self.height = int(width), int(height)
        self._renderer = None
        if backend not in ("auto", "mujoco", "matplotlib"):
            raise ValueError(f"backend must be 'auto', 'mujoco' or 'matplotlib', got {backend!r}")
        if backend != "matplotlib":
            try:
                self._renderer = mujoco.Renderer(self.model, self.height, self.width, max_geom=4000)
            except Exception as exc:  # no GL library, no display, broken driver ...
                if backend == "mujoco":
                    raise RuntimeError(f"MuJoCo cannot render offscreen here: {exc}") from exc
                logger.warning("MuJoCo offscreen rendering unavailable (%s); using matplotlib", exc)
        self.backend = "mujoco" if self._renderer is not None else "matplotlib"

    def close(self) -> None:
        """Free the GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ frames
    def render(
        self,
        q: np.ndarray,
        glue: GlueDeposit | None = None,
        camera: Camera = "overview",
        show_robot: bool = True,
        shadows: bool = True,
        outline: np.ndarray | None = None,
    ) -> np.ndarray:
        """One picture of the cell.

        Parameters
        ----------
        q : array, shape (7,)
            Joint angles, rad.
        glue : GlueDeposit, optional
            Glue to draw on the workpiece.
        camera : {"overview", "closeup", "top"}
        show_robot : bool
            Draw the arm (hide it to see the whole workpiece from the top).
        shadows : bool
            Cast shadows (with OSMesa they cost ten times the rest of a frame).
        outline : array, shape (n, 2), optional
            A polyline printed on the workpiece (the figurine's outline), mm.

        Returns
        -------
        array, shape (height, width, 3), uint8
        """
        self.data.qpos[:7] = np.asarray(q, dtype=float)
        mujoco.mj_forward(self.model, self.data)
        if self._renderer is None:
            return self._render_matplotlib(glue, camera, show_robot, outline)
        option = mujoco.MjvOption()
        option.geomgroup[ROBOT_GROUP] = int(show_robot)
        self._renderer.update_scene(self.data, camera=camera, scene_option=option)
        scene = self._renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        # the cell has no skybox texture and no reflective surface: the passes draw nothing
        scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        if outline is not None:
            self._add_polyline(scene, np.asarray(outline), 0.4, OUTLINE_RGBA, lift_mm=0.1)
        if glue is not None:
            radius = BEAD_WIDTH_MM / 2
            for bead in glue.beads:
                self._add_polyline(scene, bead, radius, GLUE_RGBA, lift_mm=_GLUE_LIFT_MM)
            for p in self._surface_points(glue.dots, _GLUE_LIFT_MM):
                self._add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [1.6 * radius / 1000, 0, 0], p)
        return self._renderer.render().copy()

    def _surface_points(self, xy: np.ndarray, lift_mm: float) -> np.ndarray:
        xyz = np.column_stack([xy, np.full(len(xy), lift_mm)])
        return self.kinematics.to_base(xyz)

    def _add_geom(self, scene, kind, size, pos, rgba=GLUE_RGBA) -> mujoco.MjvGeom | None:
        if scene.ngeom >= scene.maxgeom:
            return None
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, kind, np.asarray(size, dtype=float), pos, _EYE3, rgba)
        scene.ngeom += 1
        return geom

    def _add_polyline(self, scene, xy: np.ndarray, radius_mm: float, rgba, lift_mm: float) -> None:
        """Capsules along a polyline on the workpiece (at most ``_MAX_SEGMENTS`` of them)."""
        if len(xy) < 2:
            return
        stride = max(1, int(np.ceil(len(xy) / _MAX_SEGMENTS)))
        pts = self._surface_points(np.vstack([xy[:-1:stride], xy[-1:]]), lift_mm)
        for a, b in itertools.pairwise(pts):
            geom = self._add_geom(
                scene, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), rgba
            )
            if geom is None:
                return
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius_mm / 1000, a, b)

    # ------------------------------------------------------------------ matplotlib fallback
    def _render_matplotlib(
        self,
        glue: GlueDeposit | None,
        camera: Camera,
        show_robot: bool,
        outline: np.ndarray | None,
    ) -> np.ndarray:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100
        fig = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot(projection="3d")
        wp = self.kinematics.workpiece_origin
        plate = self.model.geom("workpiece_plate")
        hx, hy = plate.size[:2]
        corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]]) + wp[:2]
        ax.plot(corners[:, 0], corners[:, 1], np.full(5, wp[2]), color="0.4")
        table = self.model.geom("table")
        tx, ty = table.size[:2]
        tc = table.pos
        t_corners = np.array([[-tx, -ty], [tx, -ty], [tx, ty], [-tx, ty], [-tx, -ty]]) + tc[:2]
        ax.plot(t_corners[:, 0], t_corners[:, 1], np.zeros(5), color="saddlebrown")
        if show_robot:
            # link 0 is fused into the world body (the base at the origin)
            links = [self.data.body(f"lbr_iiwa_link_{i}").xpos for i in range(1, 8)]
            chain = np.array([np.zeros(3), *links, self.data.site("nozzle_tip").xpos])
            ax.plot(*chain.T, "-o", color="tab:blue", lw=4, ms=5)
        if outline is not None:
            ax.plot(*self._surface_points(np.asarray(outline), 0.1).T, color="0.35", lw=0.6)
        if glue is not None:
            for bead in glue.beads:
                ax.plot(*self._surface_points(bead, _GLUE_LIFT_MM).T, color="gold", lw=2)
            if len(glue.dots):
                ax.scatter(*self._surface_points(glue.dots, _GLUE_LIFT_MM).T, color="gold", s=8)
        if camera == "top":
            ax.view_init(elev=90, azim=-90)
            ax.set_xlim(wp[0] - hx, wp[0] + hx)
            ax.set_ylim(wp[1] - hy, wp[1] + hy)
            ax.set_zlim(wp[2] - 0.01, wp[2] + 0.01)
            ax.set_box_aspect((hx, hy, 0.01))
        else:
            ax.view_init(elev=25, azim=-35)
            ax.set_xlim(-0.2, 0.9)
            ax.set_ylim(-0.45, 0.45)
            ax.set_zlim(0, 1.0)
            ax.set_box_aspect((1.1, 0.9, 1.0))
        ax.set_axis_off()
        fig.tight_layout(pad=0)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path, q: np.ndarray, **kwargs) -> Path:
        """Render (arguments as :meth:`render`) and write a PNG."""
        return save_png(self.render(q, **kwargs), path)

    def animate(
        self,
        result: ExecutionResult,
        path: str | Path,
        fps: int = 10,
        max_frames: int = 60,
        camera: Camera = "closeup",
        outline: np.ndarray | None = None,
    ) -> Path:
        """An animated GIF of an execution, the glue growing behind the nozzle.

        Parameters
        ----------
        result : ExecutionResult
            The execution (measured joints, tip path and valve state per control cycle).
        path : path-like
            The ``.gif`` to write (atomically).
        fps, max_frames : int
            Frame rate and most frames (the execution is subsampled to fit).
        camera : {"overview", "closeup", "top"}
        outline : array, shape (n, 2), optional
            The figurine outline printed on the workpiece, mm.
        """
        import imageio.v3 as iio

        n = len(result.joints)
        if n == 0:
            raise ValueError("the execution has no samples to animate")
        frames = []
        for k in np.unique(np.linspace(0, n - 1, min(max_frames, n)).round().astype(int)):
            glue = deposit(
                result.executed[: k + 1],
                result.valve_open[: k + 1],
                result.glue.glue_type,
                result.glue.spacing_mm,
            )
            frames.append(
                self.render(
                    result.joints[k], glue=glue, camera=camera, shadows=False, outline=outline
                )
            )
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp")
        iio.imwrite(tmp, np.stack(frames), extension=".gif", duration=1000 / fps, loop=0)
        tmp.replace(path)
        logger.info("wrote %d-frame animation %s (%s)", len(frames), path, self.backend)
        return path
