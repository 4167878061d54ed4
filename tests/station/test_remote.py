"""``apprentice station --connect``: the station joins a system whose units run in other
processes (``apprentice serve``: the arm and watchdog in one, knowledge base, skills and
dialogue in another), over Zenoh (slow: real processes)."""

from __future__ import annotations

import asyncio
import io
import json

import numpy as np
import pytest
from websockets.asyncio.client import connect

from apprentice.app.station import Station, StationOptions
from tests.app.processes import Process
from tests.knowledge.netutil import free_port
from tests.station.conftest import GLUE_THE_BEAR, learned_bear_home

pytestmark = pytest.mark.slow


async def _until(predicate, timeout: float, what: str):
    """The first value of ``predicate()`` that is neither None nor False (``what`` failed if
    none comes within ``timeout`` s)."""
    try:
        return await asyncio.wait_for(_poll(predicate), timeout)
    except TimeoutError:
        raise AssertionError(
            f"{what if isinstance(what, str) else what()} (in {timeout} s)"
        ) from None


async def _poll(predicate):
    while (found := predicate()) is None or found is False:
        await asyncio.sleep(0.05)
    return found


class _Client:
    """A rosbridge client as the pages are one: subscribe, publish, call a service."""

    def __init__(self, ws) -> None:
        self.ws = ws
        self.messages: dict[str, list[dict]] = {}
        self.responses: dict[str, dict] = {}
        self._reader = asyncio.ensure_future(self._read())

    async def _read(self) -> None:
        async for raw in self.ws:
            m = json.loads(raw)
            if m["op"] == "publish":
                self.messages.setdefault(m["topic"], []).append(m["msg"])
            elif m["op"] == "service_response":
                self.responses[m["id"]] = m

    async def send(self, **message) -> None:
        await self.ws.send(json.dumps(message))

    async def call(self, service: str, timeout: float = 30.0) -> dict:
        await self.send(op="call_service", id=service, service=service, args={})
        return await _until(lambda: self.responses.pop(service, None), timeout, service)

    def last(self, topic: str) -> dict | None:
        got = self.messages.get(topic)
        return got[-1] if got else None

    def said(self, fragment: str) -> bool:
        prompts = self.messages.get("/apprentice/dialogue/prompt", [])
        return any(fragment in p["data"].lower() for p in prompts)


def test_the_station_joins_a_system_running_in_another_process(tmp_path):
    from PIL import Image

    store = learned_bear_home(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    home = {"APPRENTICE_HOME": str(tmp_path)}
    robot = Process(["serve", "--units", "robot,watchdog", "--listen", endpoint], env=home)
    system = Process(
        ["serve", "--units", "knowledge,skills,dialogue", "--connect", endpoint, "--store",
         str(store), "--models", str(tmp_path / "models")],
        env=home,
    )  # fmt: skip

    async def scenario():
        options = StationOptions(port=0, rosbridge_port=0, home=tmp_path, speech=False,
                                 camera=True, fps=10, connect=[endpoint], auth=False)  # fmt: skip
        async with Station(options) as station:
            assert station.session is None and station.camera is not None
            await _until(station.telemetry.joints, 60, "no robot state came over the bus")
            first = await asyncio.to_thread(station.camera.snapshot, 60.0)
            assert first is not None, station.camera.failed
            assert Image.open(io.BytesIO(first)).size == (640, 480)
            async with connect(station.rosbridge_url) as ws:
                client = _Client(ws)
                for topic in ("/apprentice/dialogue/prompt", "/apprentice/station/telemetry"):
                    await client.send(op="subscribe", topic=topic)
                tasks = await client.call("/apprentice/station/tasks")
                assert "glue_figurine_one" in tasks["values"]["learned"]
                assert len(tasks["values"]["outlines"]["figurine_one"]) > 50
                status = (await client.call("/apprentice/station/status"))["values"]
                units = {u["name"]: u["state"] for u in status["units"]}
                assert units["robot"] == "running" and units["camera"] == "running"
                assert status["topics"]["robot/state"] > 10  # the 50 Hz stream, over Zenoh

                utterance = "/apprentice/operator/utterance"
                await client.send(op="publish", topic=utterance, msg={"data": GLUE_THE_BEAR})
                await _until(lambda: client.said("shall i glue"), 60, "no confirmation asked")
                await client.send(op="publish", topic=utterance, msg={"data": "yes"})
                moving = "/apprentice/station/telemetry"
                await _until(
                    lambda: (m := client.last(moving)) and m["mode"] == "executing"
                    and m["speed_mm_s"] > 5, 90,
                    lambda: f"the arm did not move: {client.last(moving)}, {client.messages}",
                )  # fmt: skip
                # the camera renders the arm as the other process measures it, glue and all
                q0 = station.telemetry.joints()
                await _until(station.telemetry.glue, 30, "no glue laid")
                await asyncio.sleep(1.0)
                assert np.abs(station.telemetry.joints() - q0).max() > 1e-3
                frame = await asyncio.to_thread(station.camera.snapshot, 10.0)
                assert frame is not None and frame != first

                stop = await client.call("/apprentice/stop", timeout=10)
                assert stop["result"] is True, stop
                await _until(lambda: client.last(moving)["mode"] == "stopped", 10, "not stopped")
                await asyncio.sleep(0.5)
                still = station.telemetry.tool_mm()
                await asyncio.sleep(0.5)
                assert np.abs(station.telemetry.tool_mm() - still).max() < 0.05
                await _until(lambda: client.said("stopped"), 10, "the operator was not told")

    try:
        robot.wait_for("ready")
        system.wait_for("ready")
        asyncio.run(scenario())
    finally:
        system.stop()
        robot.stop()
    executions = [line for line in robot.lines if "produced" in line]
    assert len(executions) == 1, robot.output  # the robot's process glued, and was stopped
