"""The rosbridge v2 server on a bus, with a WebSocket client in the same process."""

from __future__ import annotations

import asyncio
import json
import time

import pytest
import websockets
from websockets.asyncio.client import connect

import apprentice.dialogue.frame  # noqa: F401  (registers gui/command)
from apprentice.bus import Bus
from apprentice.messages import Prompt, Utterance, topics
from apprentice.station.rosbridge import RosbridgeServer, Service, TopicBridge, default_topics, mac

TOKEN = "s3cret"


def _auth(token: str = TOKEN, end_in: float = 60.0, **change) -> dict:
    fields = {"client": "c", "dest": "d", "rand": "r", "t": int(time.time()), "level": "user",
              "end": int(time.time() + end_in)}  # fmt: skip
    fields["mac"] = mac(token, **fields)
    return {"op": "auth", **fields, **change}


async def _with_server(body, token=TOKEN, origins=None, services=()):
    async with Bus() as bus:
        server = RosbridgeServer(bus, default_topics(), services, port=0, token=token,
                                 allowed_origins=origins)  # fmt: skip
        async with server:
            await body(bus, server, f"ws://127.0.0.1:{server.port}")


async def _recv(ws, op: str, timeout: float = 5.0) -> dict:
    async with asyncio.timeout(timeout):
        while True:
            message = json.loads(await ws.recv())
            if message["op"] == op:
                return message


async def _handled(ws) -> None:
    """Wait until the server has handled what ``ws`` sent so far (it takes one connection's
    operations in order): the answer to a service call sent after them."""
    await ws.send(json.dumps({"op": "call_service", "id": "handled", "service": "/none"}))
    while (await _recv(ws, "service_response"))["id"] != "handled":
        pass


def test_publish_needs_a_valid_token_and_then_reaches_the_bus():
    async def body(bus, server, url):
        heard = []
        bus.subscribe(topics.UTTERANCE, heard.append, inline=True)
        async with connect(url) as ws:
            publish = {"op": "publish", "topic": "/apprentice/operator/utterance",
                       "msg": {"data": "hello"}}  # fmt: skip
            await ws.send(json.dumps(publish))
            assert "needs authentication" in (await _recv(ws, "status"))["msg"]
            await ws.send(json.dumps(_auth(token="wrong")))
            assert "authentication failed" in (await _recv(ws, "status"))["msg"]
            await ws.send(json.dumps(_auth(end_in=-1)))  # an expired proof
            assert "authentication failed" in (await _recv(ws, "status"))["msg"]
            await ws.send(json.dumps(_auth()))
            await ws.send(json.dumps(publish))
            await _handled(ws)
        assert [u.text for u in heard] == ["hello"] and heard[0].source == "gui"

    asyncio.run(_with_server(body))


def test_subscribers_get_bus_messages_as_ros_messages_throttled():
    async def body(bus, server, url):
        async with connect(url) as ws:
            await ws.send(json.dumps({"op": "subscribe", "topic": "/apprentice/dialogue/prompt"}))
            await ws.send(json.dumps({"op": "subscribe", "topic": "/apprentice/operator/utterance",
                                      "throttle_rate": 10_000}))  # fmt: skip
            await _handled(ws)
            bus.publish(topics.PROMPT, Prompt(text="Hello!"))
            for k in range(3):
                bus.publish(topics.UTTERANCE, Utterance(text=f"u{k}"))
            got = [await _recv(ws, "publish") for _ in range(2)]
            await asyncio.sleep(0.2)  # nothing more comes: a bounded watch
            with pytest.raises(TimeoutError):
                await _recv(ws, "publish", timeout=0.3)
        assert got[0] == {"op": "publish", "topic": "/apprentice/dialogue/prompt",
                          "msg": {"data": "Hello!"}}  # fmt: skip
        assert got[1]["msg"] == {"data": "u0"}  # the other two fell within the throttle

    asyncio.run(_with_server(body))


def test_bad_messages_get_an_error_status_and_the_connection_stays():
    async def body(bus, server, url):
        async with connect(url) as ws:
            await ws.send(json.dumps(_auth()))
            cases = [
                ("{not json", "not JSON"),
                ("[1, 2]", "JSON object"),
                (json.dumps({"op": "fly"}), "unknown op 'fly'"),
                (json.dumps({"op": "publish", "topic": "/apprentice/dialogue/prompt",
                             "msg": {"data": "x"}}), "published by the apprentice only"),
                (json.dumps({"op": "publish", "topic": "/apprentice/operator/utterance",
                             "msg": {"data": ""}}), "non-empty string field 'data'"),
                (json.dumps({"op": "subscribe", "topic": ""}), "non-empty string"),
                (json.dumps({"op": "subscribe", "topic": "/x", "throttle_rate": -1}), "throttle"),
            ]  # fmt: skip
            for raw, expected in cases:
                await ws.send(raw)
                assert expected in (await _recv(ws, "status"))["msg"], raw
            await ws.send(json.dumps({"op": "subscribe", "topic": "/apprentice/dialogue/prompt"}))
            await _handled(ws)
            bus.publish(topics.PROMPT, Prompt(text="still here"))
            assert (await _recv(ws, "publish"))["msg"]["data"] == "still here"

    asyncio.run(_with_server(body))


def test_services_answer_and_fail_with_a_response():
    def boom(_args):
        raise ValueError("no such thing")

    services = [Service("/s/echo", "t", lambda a: {"got": a}, public=True),
                Service("/s/boom", "t", boom, public=True),
                Service("/s/private", "t", lambda a: {})]  # fmt: skip

    async def body(bus, server, url):
        async with connect(url) as ws:
            for service, args in (("/s/echo", {"a": 1}), ("/s/boom", {}), ("/s/none", {}),
                                  ("/s/private", {})):  # fmt: skip
                await ws.send(json.dumps({"op": "call_service", "id": service,
                                          "service": service, "args": args}))  # fmt: skip
                response = await _recv(ws, "service_response")
                assert response["id"] == service
                if service == "/s/echo":
                    assert response["result"] is True and response["values"] == {"got": {"a": 1}}
                else:
                    assert response["result"] is False

    asyncio.run(_with_server(body, services=services))


def test_client_topics_are_relayed_between_clients():
    async def body(bus, server, url):
        async with connect(url) as a, connect(url) as b:
            await a.send(json.dumps(_auth()))
            await b.send(json.dumps({"op": "subscribe", "topic": "/chat"}))
            await a.send(json.dumps({"op": "advertise", "topic": "/chat", "type": "x/Y"}))
            await _handled(b)
            await a.send(json.dumps({"op": "publish", "topic": "/chat", "msg": {"n": 1}}))
            assert (await _recv(b, "publish"))["msg"] == {"n": 1}

    asyncio.run(_with_server(body))


def test_foreign_origins_and_hosts_are_refused():
    async def body(bus, server, url):
        with pytest.raises(websockets.InvalidStatus) as refused:
            async with connect(url, origin="http://evil.example"):
                pass
        assert refused.value.response.status_code == 403
        with pytest.raises(websockets.InvalidStatus):
            async with connect(url, additional_headers={"Host": "evil.example"}):
                pass
        async with connect(url, origin="http://127.0.0.1:8080") as ws:  # the station's own page
            await ws.send(json.dumps({"op": "subscribe", "topic": "/apprentice/dialogue/prompt"}))

    asyncio.run(_with_server(body, origins={"http://127.0.0.1:8080"}))


def test_every_bus_topic_is_offered():
    bridges = {b.name: b for b in default_topics(writable=["gui/command"])}
    assert bridges["/apprentice/operator/utterance"].type == "std_msgs/String"
    assert bridges["/apprentice/dialogue/prompt"].type == "std_msgs/String"
    assert bridges["/apprentice/robot/state"].type == "apprentice_msgs/RobotState"
    assert bridges["/apprentice/robot/state"].from_ros is None
    assert isinstance(bridges["/apprentice/gui/command"], TopicBridge)
    assert bridges["/apprentice/gui/command"].from_ros({"command": "stop"}).command == "stop"
