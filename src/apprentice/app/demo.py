"""The gluing demonstration end to end (``apprentice demo --out DIR``).

A scripted operator talks to the real dialogue system (NLU, dialogue manager, knowledge base,
skill server; :class:`apprentice.app.session.Session`) in text. The skill server drives the
LAP controller of the simulated iiwa, and demonstrations are taught kinaesthetically by a virtual
operator (:class:`~apprentice.robot.kinaesthetic.KinaestheticDemonstrations`); the robot and the
system's watchdog are on the same bus. The script:

1. greets, chooses the bear, sets the parameters (outline, continuous bead, the recommended
   speed);
2. teaches the bear kinaesthetically, has it learned, glues it;
3. switches to the rabbit -- whose task starts from the bear's learned model, since the two
   differ only in the head -- re-teaches only the head, has it inserted, glues the rabbit;
4. finishes.

Then it writes ``DIR/report.md`` with the figures (PNG) and an animation (GIF): the figurine
outlines, demonstrations against learned and executed paths, insertion against batch learning,
glue on the workpiece, the transcript and the timing (:mod:`apprentice.app.demo_report`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from apprentice.app.session import Session, SessionConfig
from apprentice.robot.controller import LAPController
from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
from apprentice.robot.learning import load_model
from apprentice.robot.simulation import SimulatedIiwa
from apprentice.robot.task_model import TaskModel
from apprentice.skills import task_name
from apprentice.watchdog import WatchdogConfig

__all__ = ["PART_ONE", "PART_TWO", "DemoRun", "run_dialogue"]

logger = logging.getLogger(__name__)

#: What the operator says about the first figurine.
PART_ONE: tuple[str, ...] = (
    "hello",
    "let's glue the bear",
    "the outline",
    "a continuous bead",
    "what speed do you recommend?",
    "yes",
    "yes",
    "I'm done",
    "yes",
    "yes",
)
#: ... and about the second: its task starts as a copy of the bear's, then its head is re-taught.
PART_TWO: tuple[str, ...] = (
    "the rabbit is the bear with another head",
    "I'm done",
    "yes",
    "glue the whole outline",
    "yes",
    "that's all",
)
FIRST, SECOND = "figurine_one", "figurine_two"
#: The watchdog's heartbeat timeout in the demo, s. The default 0.1 s suits a real arm's 50 Hz
#: link; here the arm is simulated in the same process, and on a loaded machine the operating
#: system may pause the whole process for longer than that without anything being wrong.
HEARTBEAT_TIMEOUT_S = 0.5


@dataclass
class DemoRun:
    """What the scripted session did, for the report.

    Attributes
    ----------
    controller : LAPController
        With its ``executions``.
    source : KinaestheticDemonstrations
        With its ``recorded`` demonstrations.
    transcript : list of (str, str)
        ``("operator" | "robot" | "note", text)`` in order.
    models : dict of str to dmpplus.DMPPlus or dmpplus.CartesianDMPPlus
        ``"figurine_one"``: the bear's learned model; ``"figurine_two"``: the rabbit's after Adapt.
    timings : list of (str, float)
        Wall seconds per operator line (what each reply took, robot work included).
    alarms : list of str
        Alarms the watchdog raised (none in a clean run).
    learned_tasks : list of str
        The learned tasks in the knowledge base at the end, with their model files.
    heartbeat_timeout_s : float
        The watchdog's heartbeat timeout, s.
    late_checks : int
        How many times the watchdog's liveness check ran late (the event loop was busy).
    max_check_delay_s : float
        The longest of those delays, s.
    """

    controller: LAPController
    source: KinaestheticDemonstrations
    transcript: list[tuple[str, str]] = field(default_factory=list)
    models: dict[str, TaskModel] = field(default_factory=dict)
    timings: list[tuple[str, float]] = field(default_factory=list)
    alarms: list[str] = field(default_factory=list)
    learned_tasks: list[str] = field(default_factory=list)
    heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S
    late_checks: int = 0
    max_check_delay_s: float = 0.0


async def run_dialogue(out: Path, seed: int = 0) -> DemoRun:
    """Run the scripted session; learned models and the knowledge base go under ``out``."""
    controller = LAPController(SimulatedIiwa())
    source = KinaestheticDemonstrations(controller, seed=seed)
    config = SessionConfig(
        store=out / "knowledge",
        models_dir=out / "models",
        demonstrations=source,
        controller=controller,
        seed=seed,
        watchdog=WatchdogConfig(heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S),
    )
    result = DemoRun(controller=controller, source=source)
    async with Session(config) as session:
        watchdog = session.watchdog
        if watchdog is None:  # the session watches an arm with a LAPController
            raise RuntimeError("the session started no watchdog for the simulated arm")
        with tqdm(
            total=len(PART_ONE) + len(PART_TWO), desc="scripted dialogue", unit="line"
        ) as progress:
            for lines in (PART_ONE, PART_TWO):
                for line in lines:
                    start = time.perf_counter()
                    await session.say(line)
                    result.timings.append((line, time.perf_counter() - start))
                    progress.update()
        for task, name in ((task_name(FIRST), FIRST), (task_name(SECOND), SECOND)):
            learned = session.skills.kb.get_learned_task(task)
            if learned is not None:
                result.models[name] = load_model(learned.model_path)
                result.learned_tasks.append(f"{task}: {learned.model_path}")
        result.alarms = [f"{a.kind}: {a.message}" for a in watchdog.alarms]
        result.late_checks = watchdog.late_checks
        result.max_check_delay_s = watchdog.max_check_delay_s
        result.transcript = list(session.transcript)
    return result
