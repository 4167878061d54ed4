"""A learned task executed as an action: feedback while it runs, cancel stops it, the result."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.actions import ActionClient, new_goal_id
from apprentice.bus import Bus, ServiceError
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import TaskParameters
from apprentice.skills import RecordedDemonstrationController, RecordedDemonstrations, SkillServer
from apprentice.skills.actions import EXECUTE_SKILL, ExecuteSkillGoal, SkillActions

PARAMS = TaskParameters(
    figurine="figurine_one", part="head", speed_mm_s=15.0, glue_type="point", point_spacing_mm=5.0
)


@pytest.fixture
def server(tmp_path):
    demos = RecordedDemonstrations.synthetic()
    kb = KnowledgeBase.open(tmp_path / "kb")
    # played at a tenth of real time: the head takes about a second
    skills = SkillServer(
        RecordedDemonstrationController(time_scale=0.1), kb, demos, tmp_path / "models"
    )
    assert skills.teach("glue_figurine_one", demos.record("figurine_one/head"), PARAMS).ok
    yield skills
    kb.close()


def _goal(task: str = "glue_figurine_one") -> ExecuteSkillGoal:
    return ExecuteSkillGoal(goal_id=new_goal_id(), task=task, params=PARAMS)


def test_a_task_runs_as_an_action_with_feedback_and_can_be_cancelled(server):
    async def main():
        async with Bus() as bus:
            async with (
                SkillActions(bus, server),
                ActionClient(bus, EXECUTE_SKILL, ExecuteSkillGoal) as client,
            ):
                seen: list[float] = []
                done = await client.send(_goal())
                done.on_feedback = lambda f: seen.append(f.progress)
                finished = await done.result()
                cancelled = await client.send(_goal())
                async with asyncio.timeout(30):
                    # the controller's status shows the last goal's progress until this one
                    # begins: wait for this one's own
                    while (
                        cancelled.feedback is None
                        or cancelled.feedback.state != "executing"
                        or cancelled.feedback.progress < 0.2
                    ):
                        await asyncio.sleep(0.01)
                assert await cancelled.cancel("test")
                stopped = await cancelled.result()
                unknown = await (await client.send(_goal("glue_nothing"))).result()
                busy = await client.send(_goal())
                with pytest.raises(ServiceError, match="another goal"):
                    await client.send(_goal())
                await busy.result()
                return finished, seen, stopped, unknown

    finished, seen, stopped, unknown = asyncio.run(asyncio.wait_for(main(), 120))
    assert finished.status == "succeeded" and finished.details["completed"]
    assert any(0 < p < 1 for p in seen) and seen == sorted(seen)
    assert stopped.status == "canceled"
    assert 0 < stopped.details["samples"] < stopped.details["planned_samples"]
    assert unknown.status == "aborted" and "glue_nothing" in unknown.message
