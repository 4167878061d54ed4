"""The skill server's methods from another process's bus (``skills/call``, Zenoh loopback)."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from apprentice.bus import Bus
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import TaskParameters, ValidationReport
from apprentice.skills import (
    RecordedDemonstrationController,
    RecordedDemonstrations,
    RemoteSkills,
    SkillOutcome,
    SkillServer,
    SkillService,
)
from apprentice.skills.remote import SKILL_CALL, SkillCall, decode, encode
from apprentice.zenoh_transport import ZenohTransport
from tests.knowledge.netutil import free_port

PARAMS = TaskParameters(
    figurine="figurine_one", part="head", speed_mm_s=15.0, glue_type="point", point_spacing_mm=5.0
)


def test_a_remote_dialogue_drives_the_skill_server_as_if_it_were_here(tmp_path):
    kb = KnowledgeBase.in_memory()
    demos = RecordedDemonstrations.synthetic()
    endpoint = f"tcp/127.0.0.1:{free_port()}"

    async def main():
        async with Bus(ZenohTransport(listen=[endpoint])) as bus:
            server = SkillServer(
                RecordedDemonstrationController(), kb, demos, tmp_path / "models", bus=bus
            )
            async with SkillService(bus, server) as service:
                remote = await asyncio.to_thread(RemoteSkills, bus, [endpoint], timeout=30)
                try:
                    return await asyncio.to_thread(_drive, remote), await service.answer(
                        SkillCall(method="kb")
                    )
                finally:
                    remote.close()

    (recorded, taught, figurines, report, executed, last, stops), refused = asyncio.run(
        asyncio.wait_for(main(), 60)
    )
    local = demos.record("figurine_one/head")
    assert np.array_equal(recorded.details["demonstration"].position, local.position)
    assert taught.ok and taught.details["n_kernels"] > 0
    assert kb.get_learned_task("glue_figurine_one") is not None  # written where the server is
    assert figurines == {f["name"]: sorted(f["parts"]) for f in kb.figurines()}
    assert isinstance(report, ValidationReport) and report.ok
    assert executed.ok and executed.details["completed"]
    assert isinstance(last, SkillOutcome) and last.skill == "execute" and last.ok
    assert stops == 1
    assert refused.error == "the skill server has no method 'kb'"  # only the whitelist


def _drive(remote: RemoteSkills) -> tuple:
    recorded = remote.record("figurine_one/head")
    taught = remote.teach("glue_figurine_one", recorded.details["demonstration"], PARAMS)
    figurines = remote.figurines()
    report = remote.validate(PARAMS)
    executed = remote.execute("glue_figurine_one", PARAMS, remote.stops)
    last = remote.last_outcome("execute")
    remote.stop("test")
    with pytest.raises(KeyError, match="not a learned task"):
        remote.derive("glue_x", "glue_nothing", PARAMS)
    return recorded, taught, figurines, report, executed, last, remote.stops


def test_values_cross_as_json_and_come_back_equal():
    demos = RecordedDemonstrations.synthetic()
    demo = demos.record("figurine_one")
    outcome = SkillOutcome(False, "execute", "t", "no", ValidationReport(ok=True), {"d": demo})
    back = decode(encode([PARAMS, outcome, np.float64(2.5), (1, 2)]))
    assert back[0] == PARAMS and back[2] == 2.5 and back[3] == [1, 2]
    assert back[1].report == outcome.report and back[1].message == "no"
    assert np.array_equal(back[1].details["d"].t, demo.t)
    with pytest.raises(ValueError, match="does not cross"):
        decode({"$message": "apprentice.messages.StopRequest", "data": {}})


def test_a_bad_call_is_a_reply_not_a_failure():
    kb = KnowledgeBase.in_memory()

    async def main():
        async with Bus() as bus:
            server = SkillServer(
                RecordedDemonstrationController(), kb, RecordedDemonstrations.synthetic(), "m"
            )
            async with SkillService(bus, server):
                bad = await bus.call(SKILL_CALL, SkillCall(method="is_learned", args=[1, 2, 3]))
                good = await bus.call(SKILL_CALL, SkillCall(method="count_learned"))
                return bad, good

    bad, good = asyncio.run(main())
    assert bad.error.startswith("TypeError") and good.result == 0 and not good.error


def test_a_demonstration_with_its_pointing_round_trips_through_json():
    import json

    from apprentice.robot.demonstration import Demonstration

    rng = np.random.default_rng(3)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    demo = Demonstration(
        t=np.linspace(0, 1, 20),
        position=rng.normal(size=(20, 3)),
        joints=rng.normal(size=(20, 7)),
        label="figurine_one/head",
        orientation=q,
    )
    back = Demonstration.from_dict(json.loads(json.dumps(demo.to_dict())))
    for field in ("t", "position", "joints", "orientation"):
        assert np.array_equal(getattr(back, field), getattr(demo, field)), field
    assert back.label == demo.label
    with pytest.raises(ValueError, match="not a demonstration"):
        Demonstration.from_dict({"t": [0, 1]})
