"""The robot side of the apprentice: a simulated KUKA LBR iiwa 14, kinaesthetic teaching and the
LAP (Learn, Adapt, Produce) controller.

Submodules (import them directly; only :mod:`.demonstration` is light enough to re-export here, the
rest load MuJoCo):

``demonstration``  recorded tool paths, CSV and ROS bag files
``figurines``      the two figurine outlines of the gluing task
``model``          the MuJoCo scene built from the shipped iiwa URDF
``simulation``     the simulated arm behind :class:`~apprentice.robot.interface.RobotInterface`
``kinematics``     forward kinematics and damped least-squares inverse kinematics
``teaching``       kinaesthetic teaching by a virtual operator
``controller``     the LAP controller and its watchdog
``render``         offscreen pictures and animations
``demo``           ``apprentice demo``: the gluing demonstration end to end
"""

from apprentice.robot.demonstration import Demonstration

__all__ = ["Demonstration"]
