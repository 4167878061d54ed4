"""The robot side of the apprentice: a simulated KUKA LBR iiwa 14, kinaesthetic teaching and the
LAP (Learn, Adapt, Produce) controller.

Submodules (import them directly; only :mod:`.demonstration` is light enough to re-export here, the
rest load MuJoCo):

``demonstration``  recorded tool paths, CSV and ROS bag files
``figurines``      the two figurine outlines of the gluing task
``model``          the MuJoCo scene built from the shipped iiwa URDF
``interface``      the small robot interface (joint states in, targets out)
``simulation``     the simulated arm behind that interface
``kinematics``     forward kinematics and damped least-squares inverse kinematics
``teaching``       kinaesthetic teaching by a virtual operator
``safety``         the per-cycle joint-limit, speed and safety-circuit checks
``glue``           glue laid along an executed path
``controller``     the LAP controller
``render``         offscreen pictures and animations
``demo``           ``apprentice demo``: the gluing demonstration end to end
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported, and every MuJoCo import of the
# project goes through this package: default to OSMesa (software, no display needed) unless the
# user chose a backend (MUJOCO_GL=egl for a GPU, glfw for a window).
os.environ.setdefault("MUJOCO_GL", "osmesa")

from apprentice.robot.demonstration import Demonstration

__all__ = ["Demonstration"]
