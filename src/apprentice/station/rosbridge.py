"""A rosbridge v2 server: the bus's topics and services as JSON over WebSocket.

Any rosbridge client (roslibjs in the station's pages, roslibpy, a ROS GUI) talks to the
apprentice through it with the protocol's operations: ``advertise``, ``unadvertise``,
``publish``, ``subscribe``, ``unsubscribe``, ``call_service`` and ``auth``; the server answers
with ``publish``, ``service_response`` and ``status`` messages (rosbridge protocol v2.0,
``ROSBRIDGE_PROTOCOL.md`` of the rosbridge_suite).

Topics are :class:`TopicBridge` entries: a ROS name and type and the bus topic behind them, with
the two conversions. :func:`default_topics` exposes every bus topic of
:data:`apprentice.messages.TOPIC_TYPES` as ``/apprentice/<topic>`` carrying the message's own
JSON (type ``apprentice_msgs/<Class>``), except the operator's utterances
(``/apprentice/operator/utterance``) and the robot's prompts (``/apprentice/dialogue/prompt``),
which are ``std_msgs/String`` as the issue's interface asks. A topic with no bus topic behind it
is relayed between the clients only.

Writes (``publish``, and the services not declared ``public``) need an authenticated
connection: an ``auth`` message whose ``mac`` is the rosauth digest made with the station's
token (:func:`mac`). Connections are accepted only from the allowed Origins, and only with a
Host header naming the loopback or the bound address. One bad message gets an error ``status``
naming what was wrong; it never closes the connection or the server.
"""

from __future__ import annotations

import asyncio
import functools
import hashlib
import hmac
import json
import logging
import time
from collections.abc import Awaitable, Callable, Iterable
from dataclasses import dataclass
from typing import Any, ClassVar

import websockets
from pydantic import ValidationError
from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.http11 import Request, Response

from apprentice.bus import Bus, Unit
from apprentice.messages import TOPIC_TYPES, Message, Utterance, topics

__all__ = [
    "PREFIX",
    "RosbridgeServer",
    "Service",
    "TopicBridge",
    "default_topics",
    "mac",
    "ros_name",
]

log = logging.getLogger(__name__)

#: Namespace of the bus's topics and services on the ROS side.
PREFIX = "/apprentice/"
#: Longest message accepted from a client, bytes (a WAV is posted over HTTP, not here).
MAX_MESSAGE_BYTES = 1 << 20


def ros_name(bus_name: str) -> str:
    """``"operator/utterance"`` -> ``"/apprentice/operator/utterance"``."""
    return PREFIX + bus_name


def mac(token: str, client: str, dest: str, rand: str, t: int, level: str, end: int) -> str:
    """The rosauth digest: SHA-512 of ``token + client + dest + rand + t + level + end`` (hex).

    A client proves it knows the token without sending it; ``end`` (seconds since the epoch)
    bounds the life of the proof.
    """
    text = f"{token}{client}{dest}{rand}{int(t)}{level}{int(end)}"
    return hashlib.sha512(text.encode()).hexdigest()


@dataclass(frozen=True)
class TopicBridge:
    """One topic as rosbridge clients see it.

    Attributes
    ----------
    name : str
        The ROS name (``/apprentice/dialogue/prompt``).
    type : str
        The ROS message type (``std_msgs/String``).
    bus_topic : str or None
        The bus topic behind it; None for a topic relayed between clients only.
    to_ros : callable
        Bus message -> JSON-ready dict.
    from_ros : callable or None
        Dict from a client -> bus message; None when clients may not publish on it.
    """

    name: str
    type: str
    bus_topic: str | None
    to_ros: Callable[[Message], dict]
    from_ros: Callable[[dict], Message] | None = None


@dataclass(frozen=True)
class Service:
    """A service clients may call.

    Attributes
    ----------
    name, type : str
        ROS name and service type (``std_srvs/Trigger``).
    handler : callable
        ``handler(args: dict) -> dict`` (sync or async): the response's ``values``. An
        exception is the failed response's message.
    public : bool
        Callable without authentication (reads, and the stop: stopping is never refused).
    """

    name: str
    type: str
    handler: Callable[[dict], dict | Awaitable[dict]]
    public: bool = False


def _json_of(message: Message) -> dict:
    return message.model_dump(mode="json")


def _model_of(cls: type[Message]) -> Callable[[dict], Message]:
    return cls.model_validate


def _utterance(msg: dict) -> Utterance:
    return Utterance(text=_string_data(msg), source="gui")


def _text(message: Message) -> dict[str, str]:
    """A prompt or an utterance as a std_msgs/String."""
    return {"data": str(getattr(message, "text", ""))}


def _string_data(msg: dict) -> str:
    data = msg.get("data") if isinstance(msg, dict) else None
    if not isinstance(data, str) or not data.strip():
        raise ValueError("a std_msgs/String needs a non-empty string field 'data'")
    return data.strip()


def _name(value: Any, field: str) -> str:
    """A topic's or service's name from a client's message."""
    if not isinstance(value, str) or not value:
        raise _Failure(f"'{field}' must be a non-empty string")
    return value


def default_topics(writable: Iterable[str] = ()) -> list[TopicBridge]:
    """Every registered bus topic on the ROS side.

    Parameters
    ----------
    writable : iterable of str
        Bus topics (besides the operator's utterance) that clients may publish on, e.g. the
        GUI's buttons.
    """
    writable = set(writable)
    bridges = [
        TopicBridge(
            ros_name(topics.UTTERANCE),
            "std_msgs/String",
            topics.UTTERANCE,
            _text,
            _utterance,
        ),
        TopicBridge(ros_name(topics.PROMPT), "std_msgs/String", topics.PROMPT, _text),
    ]
    for topic, cls in sorted(TOPIC_TYPES.items()):
        if topic in (topics.UTTERANCE, topics.PROMPT):
            continue
        bridges.append(
            TopicBridge(
                ros_name(topic),
                f"apprentice_msgs/{cls.__name__}",
                topic,
                _json_of,
                _model_of(cls) if topic in writable else None,
            )
        )
    return bridges


class _Failure(Exception):
    """A client's message that cannot be served: the status message says why."""


class _Client:
    """One WebSocket connection: its subscriptions, advertisements and authentication."""

    def __init__(self, server: RosbridgeServer, ws: ServerConnection) -> None:
        self.server = server
        self.ws = ws
        self.authenticated = server.token is None
        self.subscriptions: dict[str, Any] = {}  # ROS topic -> bus Subscription or None (relay)
        self.throttle: dict[str, float] = {}
        self.last_sent: dict[str, float] = {}
        self.advertised: set[str] = set()
        self.outbox: asyncio.Queue[str] = asyncio.Queue(maxsize=1000)

    def send(self, payload: dict) -> None:
        """Queue a message for the client; the oldest is dropped if it does not keep up."""
        text = json.dumps(payload, separators=(",", ":"))
        if self.outbox.full():
            self.outbox.get_nowait()
        self.outbox.put_nowait(text)

    def status(self, level: str, text: str, op_id: Any = None) -> None:
        message = {"op": "status", "level": level, "msg": text}
        if op_id is not None:
            message["id"] = op_id
        self.send(message)

    def forward(self, bridge: TopicBridge, message: Message) -> None:
        """Send a bus message to the client, at most once per ``throttle_rate``."""
        now = time.monotonic()
        gap = self.throttle.get(bridge.name, 0.0)
        if gap and now - self.last_sent.get(bridge.name, -1e9) < gap:
            return
        self.last_sent[bridge.name] = now
        try:
            msg = bridge.to_ros(message)
        except Exception:
            log.exception("cannot convert a %s message for %s", type(message).__name__, bridge.name)
            return
        self.send({"op": "publish", "topic": bridge.name, "msg": msg})

    def close(self) -> None:
        for sub in self.subscriptions.values():
            if sub is not None:
                sub.close()
        self.subscriptions.clear()


class RosbridgeServer(Unit):
    """The rosbridge v2 endpoint of the bus, on ``ws://host:port``.

    Parameters
    ----------
    bus : Bus
    topics : iterable of TopicBridge
        The topics offered (:func:`default_topics` and the station's own).
    services : iterable of Service
    host : str
        Address to bind (the loopback unless told otherwise).
    port : int
        0 picks a free port (:attr:`port` tells which).
    token : str or None
        The secret of :func:`mac`; None lets every connection write (tests of the protocol).
    allowed_origins : iterable of str or None
        Origin headers accepted (a browser always sends one); a client without Origin (roslibpy,
        a ROS node) is accepted. None accepts any origin.

    Attributes
    ----------
    port : int
        The bound port, once started.
    clients : int
        Connections open now.
    """

    def __init__(
        self,
        bus: Bus,
        topics: Iterable[TopicBridge],
        services: Iterable[Service] = (),
        *,
        host: str = "127.0.0.1",
        port: int = 9090,
        token: str | None = None,
        allowed_origins: Iterable[str] | None = None,
        name: str = "rosbridge",
    ) -> None:
        super().__init__(bus, name=name)
        self.host = host
        self.port = int(port)
        self.token = token
        self.allowed_origins = None if allowed_origins is None else set(allowed_origins)
        self.topics = {b.name: b for b in topics}
        self.services = {s.name: s for s in services}
        self._clients: set[_Client] = set()
        self._server: Server | None = None

    @property
    def clients(self) -> int:
        return len(self._clients)

    def add_service(self, service: Service) -> None:
        """Offer another service (before or after the start)."""
        self.services[service.name] = service

    async def on_start(self) -> None:
        try:
            self._server = await serve(
                self._serve,
                self.host,
                self.port,
                process_request=self._check_request,
                max_size=MAX_MESSAGE_BYTES,
            )
        except OSError as exc:
            raise OSError(
                f"cannot serve rosbridge on {self.host}:{self.port}: {exc.strerror}"
            ) from None
        self.port = next(iter(self._server.sockets)).getsockname()[1]
        self.log.info("rosbridge v2 on ws://%s:%d", self.host, self.port)

    async def on_stop(self) -> None:
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None

    # ------------------------------------------------------------------ connections
    def _check_request(self, connection: ServerConnection, request: Request) -> Response | None:
        origin = request.headers.get("Origin")
        if origin is not None and self.allowed_origins is not None:
            if origin not in self.allowed_origins:
                self.log.warning("refused a connection from origin %s", origin)
                return connection.respond(403, f"origin {origin} is not allowed\n")
        host = (request.headers.get("Host") or "").rsplit(":", 1)[0].strip("[]")
        if host not in allowed_hosts(self.host):
            self.log.warning("refused a connection for host %r", host)
            return connection.respond(403, f"host {host!r} is not served here\n")
        return None

    async def _serve(self, ws: ServerConnection) -> None:
        client = _Client(self, ws)
        self._clients.add(client)
        sender = asyncio.ensure_future(self._send_loop(client))
        try:
            async for raw in ws:
                self._handle(client, raw)
        except websockets.ConnectionClosed:
            pass
        finally:
            sender.cancel()
            client.close()
            self._clients.discard(client)

    async def _send_loop(self, client: _Client) -> None:
        try:
            while True:
                await client.ws.send(await client.outbox.get())
        except (websockets.ConnectionClosed, asyncio.CancelledError):
            return

    def _handle(self, client: _Client, raw: str | bytes) -> None:
        op_id = None
        try:
            try:
                message = json.loads(raw)
            except (ValueError, UnicodeDecodeError) as exc:
                raise _Failure(f"not JSON: {exc}") from None
            if not isinstance(message, dict):
                raise _Failure("a rosbridge message is a JSON object")
            op_id = message.get("id")
            op = message.get("op")
            handler = self._ops.get(op) if isinstance(op, str) else None
            if handler is None:
                raise _Failure(f"unknown op {op!r}; this server knows {sorted(self._ops)}")
            handler(self, client, message)
        except _Failure as exc:
            client.status("error", str(exc), op_id)
        except Exception as exc:  # one bad message never ends the connection
            log.exception("rosbridge: failed on a client's message")
            client.status("error", f"internal error: {exc}", op_id)

    # ------------------------------------------------------------------ operations
    def _op_auth(self, client: _Client, m: dict) -> None:
        if self.token is None:
            client.authenticated = True
            return
        try:
            expected = mac(
                self.token, m["client"], m["dest"], m["rand"], m["t"], m["level"], m["end"]
            )
            fresh = float(m["end"]) > time.time()
        except (KeyError, TypeError, ValueError):
            raise _Failure("auth needs mac, client, dest, rand, t, level and end") from None
        if not (fresh and hmac.compare_digest(expected, str(m.get("mac", "")))):
            raise _Failure("authentication failed (wrong token, or the proof has expired)")
        client.authenticated = True

    def _require_auth(self, client: _Client, what: str) -> None:
        if not client.authenticated:
            raise _Failure(f"{what} needs authentication: send an 'auth' message first")

    def _topic(self, name: Any) -> TopicBridge | None:
        return self.topics.get(_name(name, "topic"))

    def _op_advertise(self, client: _Client, m: dict) -> None:
        self._require_auth(client, "advertise")
        bridge = self._topic(m.get("topic"))
        if bridge is not None and m.get("type") not in (None, bridge.type):
            raise _Failure(f"{bridge.name} carries {bridge.type}, not {m.get('type')}")
        client.advertised.add(m["topic"])

    def _op_unadvertise(self, client: _Client, m: dict) -> None:
        client.advertised.discard(_name(m.get("topic"), "topic"))

    def _op_publish(self, client: _Client, m: dict) -> None:
        self._require_auth(client, "publish")
        name = _name(m.get("topic"), "topic")
        bridge = self._topic(name)
        msg = m.get("msg")
        if not isinstance(msg, dict):
            raise _Failure("'msg' must be a JSON object")
        if bridge is None:  # a topic of the clients' own: relay it
            for other in list(self._clients):
                if name in other.subscriptions:
                    other.send({"op": "publish", "topic": name, "msg": msg})
            return
        if bridge.from_ros is None:
            raise _Failure(f"{bridge.name} is published by the apprentice only")
        try:
            message = bridge.from_ros(msg)
        except (ValidationError, ValueError, TypeError) as exc:
            raise _Failure(f"bad {bridge.type} on {bridge.name}: {_first_error(exc)}") from None
        assert bridge.bus_topic is not None  # a bridge with from_ros has a bus topic
        self.bus.publish(bridge.bus_topic, message)

    def _op_subscribe(self, client: _Client, m: dict) -> None:
        name = _name(m.get("topic"), "topic")
        bridge = self._topic(name)
        rate = m.get("throttle_rate", 0) or 0
        if not isinstance(rate, int | float) or rate < 0:
            raise _Failure("'throttle_rate' must be a number of milliseconds >= 0")
        client.throttle[name] = rate / 1000.0
        if name in client.subscriptions:
            return
        if bridge is None or bridge.bus_topic is None:
            client.subscriptions[name] = None
            return
        client.subscriptions[name] = self.bus.subscribe(
            bridge.bus_topic,
            functools.partial(client.forward, bridge),
            inline=True,
            name=f"rosbridge->{name}",
        )

    def _op_unsubscribe(self, client: _Client, m: dict) -> None:
        sub = client.subscriptions.pop(_name(m.get("topic"), "topic"), None)
        if sub is not None:
            sub.close()

    def _op_call_service(self, client: _Client, m: dict) -> None:
        name = m.get("service")
        try:
            service = self.services.get(_name(name, "service"))
            if service is None:
                raise _Failure(f"unknown service {name!r}; services: {sorted(self.services)}")
            if not service.public:
                self._require_auth(client, f"calling {name}")
            args = m.get("args") or {}
            if isinstance(args, list):  # rosbridge allows positional arguments; ours have none
                args = {}
            if not isinstance(args, dict):
                raise _Failure("'args' must be a JSON object")
        except _Failure as exc:  # the caller waits for a response: it gets a failed one
            response = {"op": "service_response", "service": name, "values": str(exc)}
            if m.get("id") is not None:
                response["id"] = m["id"]
            client.send({**response, "result": False})
            raise
        self.spawn(self._call(client, service, args, m.get("id")), name=f"call {name}")

    async def _call(self, client: _Client, service: Service, args: dict, op_id: Any) -> None:
        response: dict[str, Any] = {"op": "service_response", "service": service.name}
        if op_id is not None:
            response["id"] = op_id
        try:
            values = service.handler(args)
            if asyncio.iscoroutine(values) or isinstance(values, asyncio.Future):
                values = await values
            response.update(values=values, result=True)
        except Exception as exc:
            self.log.info("%s failed: %s", service.name, exc)
            response.update(values=str(exc), result=False)
        client.send(response)

    _ops: ClassVar[dict[str, Callable[[RosbridgeServer, _Client, dict], None]]] = {
        "auth": _op_auth,
        "advertise": _op_advertise,
        "unadvertise": _op_unadvertise,
        "publish": _op_publish,
        "subscribe": _op_subscribe,
        "unsubscribe": _op_unsubscribe,
        "call_service": _op_call_service,
    }


def allowed_hosts(bound: str) -> set[str]:
    """Host names a request may name for a server bound to ``bound`` (DNS rebinding guard)."""
    hosts = {"127.0.0.1", "localhost", "::1"}
    if bound not in ("0.0.0.0", "::", ""):
        hosts.add(bound)
    else:  # bound to every address: the operator chose to serve the network
        import socket

        hosts.add(socket.gethostname())
        try:
            hosts.update(socket.gethostbyname_ex(socket.gethostname())[2])
        except OSError:
            pass
    return hosts


def _first_error(exc: Exception) -> str:
    if isinstance(exc, ValidationError):
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err.get("loc", ())) or "message"
        return f"{where}: {err.get('msg')}"
    return str(exc)
