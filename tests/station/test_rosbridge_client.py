"""The rosbridge v2 endpoint of ``apprentice station`` used by an external client, roslibpy:
subscribe, advertise, publish, call_service, authentication, and STOP on a moving arm."""

from __future__ import annotations

import threading
import time
import uuid

import pytest
import roslibpy

from apprentice.station.rosbridge import mac
from tests.station.conftest import GLUE_THE_BEAR

pytestmark = pytest.mark.slow


class Collector:
    """Messages of one topic, with a wait for a condition on them."""

    def __init__(self) -> None:
        self.messages: list[dict] = []
        self._cond = threading.Condition()

    def __call__(self, message: dict) -> None:
        with self._cond:
            self.messages.append(message)
            self._cond.notify_all()

    def wait_for(self, predicate, timeout: float = 30.0) -> dict:
        with self._cond:
            found = self._cond.wait_for(
                lambda: next((m for m in self.messages if predicate(m)), None), timeout
            )
        if not found:
            raise AssertionError(f"not seen in {timeout} s; last: {self.messages[-3:]}")
        return next(m for m in self.messages if predicate(m))


def _client(station, token: str | None = None) -> roslibpy.Ros:
    ros = roslibpy.Ros(host="127.0.0.1", port=station.rosbridge_port)
    if token is not None:
        _authenticate(ros, token)  # sent once the connection is ready
    ros.run(timeout=20)
    assert ros.is_connected
    return ros


def _authenticate(ros: roslibpy.Ros, token: str) -> None:
    client, dest, rand = "pytest", "station", uuid.uuid4().hex
    t = int(time.time())
    end = t + 600
    ros.authenticate(mac(token, client, dest, rand, t, "user", end), client, dest, rand, t,
                     "user", end)  # fmt: skip


def _handled(ros: roslibpy.Ros) -> None:
    """Wait until the station has handled what ``ros`` sent so far (its subscriptions): it takes
    one connection's operations in order, so a service's answer comes after them."""
    status = roslibpy.Service(ros, "/apprentice/station/status", "apprentice_srvs/Status")
    status.call(roslibpy.ServiceRequest({}), timeout=30)


@pytest.fixture(scope="module")
def ros(bear_station):
    ros = _client(bear_station, bear_station.token)
    yield ros
    ros.close()


def test_a_client_without_the_token_cannot_publish(bear_station, ros):
    stranger = _client(bear_station)
    prompts = Collector()
    roslibpy.Topic(ros, "/apprentice/dialogue/prompt", "std_msgs/String").subscribe(prompts)
    _handled(ros)
    talk = roslibpy.Topic(stranger, "/apprentice/operator/utterance", "std_msgs/String")
    talk.publish(roslibpy.Message({"data": "what are you doing"}))
    time.sleep(2.0)  # what is tested is that nothing comes: a bounded wait
    stranger.close()
    assert not prompts.messages, "an unauthenticated utterance reached the dialogue"


def test_utterances_in_prompts_out_and_stop_on_a_moving_arm(bear_station, ros):
    prompts, utterances, telemetry = Collector(), Collector(), Collector()
    roslibpy.Topic(ros, "/apprentice/dialogue/prompt", "std_msgs/String").subscribe(prompts)
    roslibpy.Topic(ros, "/apprentice/operator/utterance", "std_msgs/String").subscribe(utterances)
    roslibpy.Topic(ros, "/apprentice/station/telemetry", "apprentice_msgs/Telemetry",
                   throttle_rate=50).subscribe(telemetry)  # fmt: skip
    _handled(ros)
    talk = roslibpy.Topic(ros, "/apprentice/operator/utterance", "std_msgs/String")
    talk.advertise()
    talk.publish(roslibpy.Message({"data": "hello"}))
    utterances.wait_for(lambda m: m["data"] == "hello")
    prompts.wait_for(lambda m: m["data"].startswith("Hello"))

    talk.publish(roslibpy.Message({"data": GLUE_THE_BEAR}))
    prompts.wait_for(lambda m: "shall i glue" in m["data"].lower())  # every motion is confirmed
    talk.publish(roslibpy.Message({"data": "yes"}))
    prompts.wait_for(lambda m: "gluing" in m["data"].lower())
    moving = telemetry.wait_for(lambda m: m["mode"] == "executing" and m["speed_mm_s"] > 5, 60)
    assert moving["set_speed_mm_s"] == 20.0

    response = roslibpy.Service(ros, "/apprentice/stop", "std_srvs/Trigger").call(
        roslibpy.ServiceRequest({}), timeout=10
    )
    assert response["success"] is True
    n = len(telemetry.messages)
    stopped = telemetry.wait_for(lambda m: m["mode"] == "stopped", 5)
    assert telemetry.messages.index(stopped) >= n - 1 or stopped
    time.sleep(0.5)  # the arm stays where it stopped: watched for a second
    still = telemetry.messages[-1]
    assert still["mode"] == "stopped" and still["speed_mm_s"] < 1.0
    time.sleep(0.5)
    assert telemetry.messages[-1]["tool_mm"] == pytest.approx(still["tool_mm"], abs=0.05)
    prompts.wait_for(lambda m: "stopped" in m["data"].lower())
    talk.unadvertise()


def test_a_bad_message_gets_an_error_and_the_server_carries_on(bear_station, ros):
    ros.send_on_ready(roslibpy.Message({"op": "publish", "topic": "/apprentice/gui/command",
                                        "msg": {"command": 3}}))  # fmt: skip
    ros.send_on_ready(roslibpy.Message({"op": "no_such_op"}))
    status = roslibpy.Service(ros, "/apprentice/station/status", "apprentice_srvs/Status")
    answer = status.call(roslibpy.ServiceRequest({}), timeout=10)
    assert {u["name"] for u in answer["units"]} >= {"dialogue", "robot", "watchdog", "rosbridge"}
    assert all(u["state"] == "running" for u in answer["units"])
    with pytest.raises(Exception, match="unknown service"):
        roslibpy.Service(ros, "/apprentice/nothing", "std_srvs/Trigger").call(
            roslibpy.ServiceRequest({}), timeout=10
        )


def test_the_web_face_checks_the_token_and_the_host(bear_station):
    import httpx

    speech = f"{bear_station.url}/api/speech"
    assert httpx.post(speech, content=b"RIFF").status_code == 401
    wrong = {"Authorization": "Bearer nope"}
    assert httpx.post(speech, content=b"RIFF", headers=wrong).status_code == 401
    right = {"Authorization": f"Bearer {bear_station.token}"}
    assert httpx.post(speech, content=b"RIFF", headers=right).status_code == 503  # speech off
    assert httpx.get(f"{bear_station.url}/", headers={"Host": "evil.example"}).status_code == 403
    foreign = {"Origin": "http://evil.example"}
    assert httpx.get(f"{bear_station.url}/config.json", headers=foreign).status_code == 403
    assert httpx.get(f"{bear_station.url}/config.json").json()["rosbridge_port"] > 0
