"""The skill server: the one door from the dialogue to the robot and to the knowledge base.

The dialogue manager asks for *skills* -- teach, adapt, execute with parameters, stop, load a
learned task, status -- and knows nothing of how a robot does them. The skill server carries them
out over two interfaces:

* a :class:`RobotController` (the LAP controller: Learn, Adapt, Produce), whose ``produce``
  returns an :class:`ExecutionReport`. The robot side
  implements it with the simulated iiwa (``apprentice.robot.controller.LAPController``); until a
  robot is attached, :class:`RecordedDemonstrationController` drives the real ``dmpplus`` library
  on recorded demonstrations and *plays* the planned path on a clock, so that execution takes
  time and can be stopped half-way;
* a :class:`DemonstrationSource`, where demonstrations come from: kinaesthetic teaching on the
  robot, or :class:`RecordedDemonstrations` (CSV files, or paths synthesised from the figurines'
  geometry).

and over the knowledge base's public API (:class:`apprentice.knowledge.KnowledgeBase`, its SHACL
:class:`~apprentice.knowledge.validation.Validator` and :func:`~apprentice.knowledge.recommend.
recommend`): every task learned is stored there with the path of its model file, so it survives a
restart; every execution is validated first.

Each skill reports its progress as :class:`~apprentice.messages.SkillEvent` on
``topics.SKILL_EVENTS`` when the server is given a bus, and returns a :class:`SkillOutcome`.

The package's modules, one job each:

``protocols``  :class:`RobotController`, :class:`ExecutionReport`, :class:`DemonstrationSource`
``server``     :class:`SkillServer`, :class:`SkillOutcome`, :func:`task_name`
``playback``   :class:`RecordedDemonstrationController` and its :class:`PlaybackResult`
``recorded``   :class:`RecordedDemonstrations`, :class:`TracedDemonstrations`
``remote``     the server's methods over the bus: :class:`SkillService`, :class:`RemoteSkills`
``actions``    executions as the action ``skills/execute``
"""

from apprentice.robot.learning import DEFAULT_PHI
from apprentice.skills.playback import PlaybackResult, RecordedDemonstrationController
from apprentice.skills.protocols import DemonstrationSource, ExecutionReport, RobotController
from apprentice.skills.recorded import (
    RecordedDemonstrations,
    TracedDemonstrations,
    workpiece_outline,
)
from apprentice.skills.remote import RemoteSkills, Skills, SkillService
from apprentice.skills.server import SkillOutcome, SkillServer, task_name

__all__ = [
    "DEFAULT_PHI",
    "DemonstrationSource",
    "ExecutionReport",
    "PlaybackResult",
    "RecordedDemonstrationController",
    "RecordedDemonstrations",
    "RemoteSkills",
    "RobotController",
    "SkillOutcome",
    "SkillServer",
    "SkillService",
    "Skills",
    "TracedDemonstrations",
    "task_name",
    "workpiece_outline",
]
