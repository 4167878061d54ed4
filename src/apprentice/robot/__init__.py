"""The robot side of the apprentice: a simulated KUKA LBR iiwa 14, kinaesthetic teaching and the
LAP (Learn, Adapt, Produce) controller.

Submodules (import them directly; only :mod:`.demonstration` is re-exported here: many of the
others load MuJoCo):

``demonstration``  recorded tool paths, CSV and ROS bag files
``figurines``      the two figurine outlines of the gluing task
``model``          the MuJoCo scene built from the shipped iiwa URDF
``interface``      the small robot interface (joint states in, targets out)
``simulation``     the simulated arm behind that interface
``kinematics``     forward kinematics and damped least-squares inverse kinematics
``teaching``       kinaesthetic teaching by a virtual operator
``safety``         the per-cycle joint-limit, speed and safety-circuit checks
``glue``           glue laid along an executed path
``profiles``       the minimum-jerk profile of every point-to-point move
``locate``         where a partial demonstration belongs on a learned path
``learning``       Learn and Adapt (MuJoCo-free; ``DEFAULT_PHI``)
``planning``       Produce's rollout on the control grid
``feasibility``    reach and speed checks of a plan
``valve``          where the glue valve opens
``approach``       the move to a path's start
``loop``           the per-cycle control loop with its safety and stop checks
``state``          the published ``RobotState``
``execution``      ``ExecutionResult``, what one Produce did
``controller``     the LAP controller, which puts those together
``kinaesthetic``   kinaesthetic demonstrations as a demonstration source
``unit``           the robot on the bus
``render``         offscreen pictures and animations
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported, and every MuJoCo import of the
# project goes through this package: default to OSMesa (software, no display needed) unless the
# user chose a backend (MUJOCO_GL=egl for a GPU, glfw for a window).
os.environ.setdefault("MUJOCO_GL", "osmesa")

from apprentice.robot.demonstration import Demonstration

__all__ = ["Demonstration"]
