"""dmpplus: Dynamic Movement Primitives Plus with linear decay, and their surgery.

Three formulations share one transformation system and one Euler discretisation:

- :class:`DMPPlus` with ``decay="linear"`` (Wu et al.), the default, whose learned primitives
  can be joined (:func:`join`) and partly re-taught (:func:`insert`);
- :class:`DMPPlus` with ``decay="exponential"`` (the earlier DMP+);
- :class:`ClassicDMP`, the original DMP (Ijspeert et al. 2013);

and, on the linear phase, :class:`QuaternionDMPPlus` for orientations (unit quaternions) and
:class:`CartesianDMPPlus` for poses (position and orientation), which join and insert too.

Depends on numpy and scipy only.
"""

__version__ = "1.0.0"

from ._base import MovementPrimitive, mse
from .classic import ClassicDMP
from .dmp_plus import DMPPlus
from .exceptions import NotFittedError
from .orientation import CartesianDMPPlus, PoseIntegrator, QuaternionDMPPlus
from .selection import select_n_kernels
from .serialization import load
from .surgery import insert, insert_phase, join, scale_left, scale_right
from .transformation import Trajectory

__all__ = [
    "CartesianDMPPlus",
    "ClassicDMP",
    "DMPPlus",
    "MovementPrimitive",
    "NotFittedError",
    "PoseIntegrator",
    "QuaternionDMPPlus",
    "Trajectory",
    "__version__",
    "insert",
    "insert_phase",
    "join",
    "load",
    "mse",
    "scale_left",
    "scale_right",
    "select_n_kernels",
]
