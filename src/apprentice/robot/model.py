"""The MuJoCo scene: the KUKA LBR iiwa 14 from the shipped URDF, a table, a workpiece fixture and a
glue nozzle at the flange.

The URDF in ``data/kuka_iiwa/model.urdf`` is never edited. At load time its text gets a
``<mujoco><compiler meshdir=... discardvisual="false"/></mujoco>`` element right after the
``<robot>`` tag (so that MuJoCo finds the meshes and keeps the visual geometry), is parsed into an
:class:`mujoco.MjSpec`, and the rest of the cell is added to that spec programmatically:

* the physics step (2 ms, implicit-fast integrator) and gravity,
* a table with the robot base on it, a fixture block and the workpiece plate on top,
* the glue head: a holder and a nozzle on link 7's flange, with the site ``nozzle_tip`` at the tip
  (its z axis points out of the nozzle),
* the site ``workpiece`` at the centre of the plate's top surface: the workpiece frame, in which
  all tool positions of the project are given (in millimetres),
* one torque motor per joint (``ctrlrange`` = the URDF effort limit), driven by the joint impedance
  controller of :mod:`apprentice.robot.simulation`,
* cameras ``overview`` (the cell from the front right), ``closeup`` (the workpiece and the glue
  head) and ``top`` (straight down on the workpiece, its +y up in the image), and lights.

The arm's collision meshes are kept but put in geom group 3 and excluded from contact: nothing in
the gluing task touches, and leaving 16 mesh pairs to the collision detector would only slow the
simulation down.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from apprentice.robot.demonstration import JOINT_NAMES

__all__ = [
    "DATA_DIR",
    "NOZZLE_SITE",
    "TIMESTEP",
    "WORKPIECE_SITE",
    "SceneLayout",
    "build_model",
    "build_spec",
    "load_iiwa_spec",
]

logger = logging.getLogger(__name__)

#: The project's copy of the iiwa model (URDF, meshes, SOURCE.md).
DATA_DIR = Path(__file__).resolve().parents[3] / "data" / "kuka_iiwa"
#: Physics time step, s.
TIMESTEP = 0.002
NOZZLE_SITE = "nozzle_tip"
WORKPIECE_SITE = "workpiece"
FLANGE_BODY = "lbr_iiwa_link_7"
#: Geom groups: the cell (table, fixture, workpiece) 0, the robot and its glue head 1, the
#: collision meshes 3 (not drawn).
ROBOT_GROUP = 1
HIDDEN_GROUP = 3
#: Flange surface in link 7's frame, m (iiwa 14: 0.126 m from the axis of joint 6, 0.081 of them
#: before link 7's origin).
FLANGE_OFFSET = 0.045


@dataclass(frozen=True)
class SceneLayout:
    """Where things stand in the cell (world frame = robot base frame, metres).

    Attributes
    ----------
    workpiece_origin : tuple of float, shape (3,)
        Centre of the workpiece plate's top surface: the origin of the workpiece frame, whose axes
        are parallel to the base frame's.
    workpiece_size : tuple of float, shape (2,)
        Plate extent in x and y, m.
    plate_thickness : float
        Plate thickness, m.
    nozzle_length : float
        From the flange to the nozzle tip, m.
    table_height : float
        Table top above the floor, m (the robot base stands on the table, at z = 0).
    """

    workpiece_origin: tuple[float, float, float] = (0.60, 0.0, 0.06)
    workpiece_size: tuple[float, float] = (0.30, 0.34)
    plate_thickness: float = 0.01
    nozzle_length: float = 0.11
    table_height: float = 0.75


def _look_at(position, target) -> list[float]:
    """``xyaxes`` of a camera at ``position`` looking at ``target`` with the world's z up."""
    forward = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return [*x, *np.cross(x, forward)]


def _urdf_with_compiler(urdf: Path) -> str:
    """The URDF text with the ``<mujoco><compiler .../></mujoco>`` element MuJoCo needs.

    The mesh file names in the URDF are ``meshes/link_N.obj`` (relative to the URDF's folder), so
    ``meshdir`` is the URDF's folder.
    """
    text = urdf.read_text()
    match = re.search(r"<robot\b[^>]*>", text)
    if match is None:
        raise ValueError(f"{urdf}: no <robot> element")
    element = (
        f'<mujoco><compiler meshdir="{urdf.parent.resolve()}" discardvisual="false"/></mujoco>'
    )
    return text[: match.end()] + element + text[match.end() :]


def load_iiwa_spec(urdf: str | Path | None = None) -> mujoco.MjSpec:
    """Parse the iiwa URDF into an editable MuJoCo spec, meshes and visual geometry included.

    Parameters
    ----------
    urdf : path-like, optional
        The URDF file; default ``data/kuka_iiwa/model.urdf``.

    Raises
    ------
    FileNotFoundError
        If the URDF (or, when compiled, a mesh) is missing.
    """
    urdf = DATA_DIR / "model.urdf" if urdf is None else Path(urdf)
    if not urdf.is_file():
        raise FileNotFoundError(f"iiwa URDF not found at {urdf} (see data/kuka_iiwa/SOURCE.md)")
    spec = mujoco.MjSpec.from_string(_urdf_with_compiler(urdf))
    names = [j.name for j in spec.joints]
    if tuple(names) != JOINT_NAMES:
        raise ValueError(f"{urdf}: expected joints {JOINT_NAMES}, found {names}")
    return spec


def build_spec(
    layout: SceneLayout = SceneLayout(), urdf: str | Path | None = None
) -> mujoco.MjSpec:
    """The whole gluing cell as a MuJoCo spec (see the module docstring for its parts).

    Parameters
    ----------
    layout : SceneLayout
        Positions and sizes in the cell.
    urdf : path-like, optional
        The iiwa URDF; default the shipped one.
    """
    spec = load_iiwa_spec(urdf)
    spec.modelname = "iiwa14_gluing_cell"
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960

    for geom in spec.geoms:  # the URDF's geoms: visual in group 1, collision meshes in group 0
        if geom.contype or geom.conaffinity:
            geom.contype = geom.conaffinity = 0
            geom.group = HIDDEN_GROUP
        else:
            geom.group = ROBOT_GROUP
    for joint in spec.joints:
        joint.armature = 0.05  # rotor inertia behind the gear (the URDF has none)

    world = spec.worldbody
    world.add_light(pos=[0.5, -0.8, 2.2], dir=[-0.1, 0.4, -1.0], diffuse=[0.7, 0.7, 0.7])
    world.add_light(pos=[-0.6, 0.6, 2.5], dir=[0.3, -0.3, -1.0], diffuse=[0.4, 0.4, 0.4])
    spec.add_texture(
        name="floor_grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.75, 0.77, 0.8],
        rgb2=[0.68, 0.7, 0.73],
        width=256,
        height=256,
    )
    spec.add_material(name="floor", texrepeat=[8, 8], textures=["", "floor_grid"])
    h = layout.table_height
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.05],
        pos=[0, 0, -h],
        material="floor",
    )
    table_half = np.array([0.55, 0.45, 0.02])
    table_centre = np.array([0.35, 0.0, -table_half[2]])
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=table_half,
        pos=table_centre,
        rgba=[0.55, 0.42, 0.3, 1],
    )
    for sx in (-1, 1):
        for sy in (-1, 1):
            leg = table_centre[:2] + np.array([sx, sy]) * (table_half[:2] - 0.04)
            world.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.03, 0.03, (h - 0.04) / 2],
                pos=[leg[0], leg[1], -0.04 - (h - 0.04) / 2],
                rgba=[0.3, 0.3, 0.32, 1],
            )

    origin = np.asarray(layout.workpiece_origin, dtype=float)
    half = np.asarray(layout.workpiece_size) / 2
    plate_z = origin[2] - layout.plate_thickness / 2
    fixture_top = origin[2] - layout.plate_thickness
    world.add_geom(
        name="fixture",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half[0] * 0.8, half[1] * 0.8, fixture_top / 2],
        pos=[origin[0], origin[1], fixture_top / 2],
        rgba=[0.35, 0.37, 0.4, 1],
    )
    world.add_geom(
        name="workpiece_plate",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half[0], half[1], layout.plate_thickness / 2],
        pos=[origin[0], origin[1], plate_z],
        rgba=[0.93, 0.9, 0.82, 1],
    )
    world.add_site(name=WORKPIECE_SITE, pos=origin, size=[0.005, 0.005, 0.005], group=4)
    eye = np.array([1.25, -0.85, 0.8])
    target = origin + np.array([-0.15, 0.0, 0.18])
    world.add_camera(name="overview", pos=eye, xyaxes=_look_at(eye, target))
    near = origin + np.array([0.42, -0.5, 0.42])
    world.add_camera(
        name="closeup", pos=near, xyaxes=_look_at(near, origin + np.array([0, 0, 0.06]))
    )
    world.add_camera(
        name="top", pos=origin + np.array([0, 0, 0.55]), xyaxes=[1, 0, 0, 0, 1, 0], fovy=40
    )

    flange = spec.body(FLANGE_BODY)
    nozzle = flange.add_body(name="glue_head", pos=[0, 0, FLANGE_OFFSET])
    holder_len = 0.04
    nozzle.add_geom(
        name="glue_holder",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.035, holder_len / 2, 0],
        pos=[0, 0, holder_len / 2],
        rgba=[0.85, 0.85, 0.85, 1],
        mass=0.4,
        group=ROBOT_GROUP,
    )
    nozzle.add_geom(
        name="glue_nozzle",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, holder_len, 0, 0, layout.nozzle_length - 0.004],
        size=[0.006, 0, 0],
        rgba=[0.95, 0.75, 0.1, 1],
        mass=0.05,
        group=ROBOT_GROUP,
    )
    nozzle.add_site(name=NOZZLE_SITE, pos=[0, 0, layout.nozzle_length], size=[0.003, 0, 0], group=4)

    for joint in spec.joints:
        effort = 300.0  # the URDF's <limit effort="300"> for every joint
        actuator = spec.add_actuator(name=joint.name.replace("joint", "motor"), target=joint.name)
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_motor()
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = [-effort, effort]
    return spec


@cache
def _cached_model(layout: SceneLayout, urdf: str | None) -> mujoco.MjModel:
    model = build_spec(layout, urdf).compile()
    logger.debug("compiled the gluing cell: %d bodies, %d geoms", model.nbody, model.ngeom)
    return model


def build_model(
    layout: SceneLayout = SceneLayout(), urdf: str | Path | None = None
) -> mujoco.MjModel:
    """The compiled gluing cell (compiled once per layout and URDF, then shared).

    The returned model must be treated as read-only; every user gets its own ``MjData``.
    """
    return _cached_model(layout, None if urdf is None else str(urdf))
