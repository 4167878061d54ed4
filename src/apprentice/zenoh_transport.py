"""The bus across processes and machines, over Zenoh (the engine of ROS 2's rmw_zenoh).

:class:`ZenohTransport` is a :class:`~apprentice.bus.Transport`: units do not change. Within the
process it delivers exactly as :class:`~apprentice.bus.InProcessTransport` (same objects, inline
handlers in the publisher's thread); in addition every message published here goes to the other
processes of the network, and every message they publish on a topic subscribed here is delivered
here. Services are Zenoh queryables: a call to a service no unit of this process serves is a Zenoh
query to whichever process serves it.

On the wire (:mod:`apprentice.wire`): topic ``T`` is key ``apprentice/topic/T``, service ``S`` key
``apprentice/service/S``; payloads are the messages' JSON with the encoding
``application/json;<schema>``. A receiver checks the schema against the type the topic is
registered with (:data:`~apprentice.messages.TOPIC_TYPES`) and validates the JSON with it; a
message that fails either is logged, counted in :attr:`ZenohTransport.rejected` and dropped --
one bad message never stops a unit.

Messages of one topic arrive in the order they were published; messages of two topics may
interleave either way. Urgent messages (a stop, an alarm) go out at Zenoh's real-time priority
without batching; every
message is sent with congestion control *block*, so a slow link delays the robot state stream
instead of silently losing states.

Each process declares a liveliness token ``apprentice/process/<name>`` while it is connected.

Example (two buses in one process, talking over a loopback TCP port)::

    async with Bus(ZenohTransport(listen=["tcp/127.0.0.1:7447"])) as a, \\
               Bus(ZenohTransport(connect=["tcp/127.0.0.1:7447"])) as b:
        inbox = b.subscribe(topics.PROMPT)
        await b.transport.wait_for_subscribers(...)  # not needed with a short sleep
        a.publish(topics.PROMPT, Prompt(text="hello"))
        print((await inbox.get()).message.text)
"""

from __future__ import annotations

import asyncio
import inspect
import json
import logging
import os
import threading
from collections.abc import Callable, Coroutine, Sequence
from typing import Any, TypeVar

import zenoh

from apprentice import wire
from apprentice.bus import Bus, Handler, InProcessTransport, ServiceError, Sink
from apprentice.messages import SERVICE_TYPES, TOPIC_TYPES, Message, registered_type

__all__ = ["BlockingClient", "ZenohTransport", "zenoh_config"]

log = logging.getLogger(__name__)


def zenoh_config(
    listen: Sequence[str] = (), connect: Sequence[str] = (), *, mode: str = "peer"
) -> zenoh.Config:
    """A Zenoh configuration made of :func:`apprentice.wire.zenoh_settings`."""
    config = zenoh.Config()
    for key, value in wire.zenoh_settings(listen, connect, mode=mode):
        config.insert_json5(key, value)
    return config


T = TypeVar("T")


class ZenohTransport(InProcessTransport):
    """Topics and services of the bus over a Zenoh network.

    Parameters
    ----------
    listen : sequence of str
        Endpoints to accept connections on (``"tcp/127.0.0.1:7447"``).
    connect : sequence of str
        Endpoints of processes to connect to.
    name : str, optional
        Name of this process on the network (its liveliness token); ``"<pid>"`` by default.
    namespace : str
        First chunk of every key (:data:`apprentice.wire.DEFAULT_NAMESPACE`).
    service_timeout_s : float
        How long a remote service call waits for its reply, s.

    Attributes
    ----------
    rejected : int
        Messages and requests received that failed their schema check or validation.
    """

    def __init__(
        self,
        listen: Sequence[str] = (),
        connect: Sequence[str] = (),
        *,
        name: str | None = None,
        namespace: str = wire.DEFAULT_NAMESPACE,
        service_timeout_s: float = 10.0,
    ) -> None:
        super().__init__()
        self.listen = list(listen)
        self.connect = list(connect)
        self.name = name or str(os.getpid())
        self.namespace = namespace
        self.service_timeout_s = float(service_timeout_s)
        self.rejected = 0
        self.session: zenoh.Session | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._lock = threading.Lock()
        self._publishers: dict[tuple[str, bool, str], zenoh.Publisher] = {}
        self._subscribers: dict[str, zenoh.Subscriber] = {}
        self._queryables: dict[str, zenoh.Queryable] = {}
        self._token: zenoh.LivelinessToken | None = None

    def __repr__(self) -> str:
        return f"<ZenohTransport {self.name} listen={self.listen} connect={self.connect}>"

    # -- lifecycle

    async def start(self) -> None:
        """Open the Zenoh session; declare what was attached or advertised before."""
        self._loop = asyncio.get_running_loop()
        self.session = zenoh.open(zenoh_config(self.listen, self.connect))
        self._token = self.session.liveliness().declare_token(
            wire.process_key(self.name, self.namespace)
        )
        for topic in list(self._sinks):
            if self._sinks[topic]:
                self._declare_subscriber(topic)
        for service in list(self._services):
            self._declare_queryable(service)
        log.info(
            "zenoh session %s open (listen %s, connect %s)", self.name, self.listen, self.connect
        )

    async def stop(self) -> None:
        """Close the session (the other processes see this process's token go)."""
        session, self.session = self.session, None
        if session is None:
            return
        with self._lock:
            self._publishers.clear()
            self._subscribers.clear()
            self._queryables.clear()
        self._token = None
        session.close()
        log.info("zenoh session %s closed", self.name)

    def _open_session(self) -> zenoh.Session:
        if self.session is None:
            raise RuntimeError("the transport is not started")
        return self.session

    async def wait_for_subscriber(self, topic: str, timeout: float = 10.0) -> None:
        """Wait until another process subscribes to ``topic``.

        Raises
        ------
        TimeoutError
            If none does within ``timeout`` seconds.
        """
        key = wire.topic_key(topic, self.namespace)
        await self._wait_matching(
            lambda session: session.declare_publisher(
                key, allowed_destination=zenoh.Locality.REMOTE
            ),
            f"a subscriber of {topic!r}",
            timeout,
        )

    async def wait_for_service(self, service: str, timeout: float = 10.0) -> None:
        """Wait until another process serves ``service``.

        Raises
        ------
        TimeoutError
            If none does within ``timeout`` seconds.
        """
        key = wire.service_key(service, self.namespace)
        await self._wait_matching(
            lambda session: session.declare_querier(key, allowed_destination=zenoh.Locality.REMOTE),
            f"a server of {service!r}",
            timeout,
        )

    async def _wait_matching(
        self,
        declare: Callable[[zenoh.Session], zenoh.Publisher | zenoh.Querier],
        what: str,
        timeout: float,
    ) -> None:
        probe = declare(self._open_session())
        try:
            async with asyncio.timeout(timeout):
                # eclipse-zenoh 1.10's stubs say bool; it is a MatchingStatus
                while not probe.matching_status.matching:  # type: ignore[attr-defined]
                    await asyncio.sleep(0.01)
        except TimeoutError:
            raise TimeoutError(f"no process offered {what} within {timeout} s") from None
        finally:
            probe.undeclare()

    # -- topics

    def publish(self, topic: str, message: Message) -> None:
        super().publish(topic, message)
        if self.session is None:
            return
        try:
            self._publisher(topic, message).put(message.to_json())
        except Exception:
            log.exception("could not send a %s message on %s", type(message).__name__, topic)

    def _publisher(self, topic: str, message: Message) -> zenoh.Publisher:
        urgent = bool(getattr(message, "urgent", False))
        key = (topic, urgent, message.schema_name())
        with self._lock:
            publisher = self._publishers.get(key)
            if publisher is None:
                publisher = self._open_session().declare_publisher(
                    wire.topic_key(topic, self.namespace),
                    encoding=zenoh.Encoding(wire.encoding_of(message.schema_name())),
                    congestion_control=zenoh.CongestionControl.BLOCK,
                    priority=zenoh.Priority.REAL_TIME if urgent else zenoh.Priority.DATA,
                    express=urgent,
                    allowed_destination=zenoh.Locality.REMOTE,
                )
                self._publishers[key] = publisher
        return publisher

    def attach(self, topic: str, sink: Sink) -> None:
        super().attach(topic, sink)
        if self.session is not None and topic not in self._subscribers:
            self._declare_subscriber(topic)

    def detach(self, topic: str, sink: Sink) -> None:
        super().detach(topic, sink)
        if not self._sinks.get(topic):
            with self._lock:
                subscriber = self._subscribers.pop(topic, None)
            if subscriber is not None and self.session is not None:
                subscriber.undeclare()

    def _declare_subscriber(self, topic: str) -> None:
        key = wire.topic_key(topic, self.namespace)

        def on_sample(sample: zenoh.Sample, _topic: str = topic) -> None:
            message = self._decode(sample.payload, sample.encoding, TOPIC_TYPES.get(_topic), _topic)
            if message is not None:
                super(ZenohTransport, self).publish(_topic, message)

        subscriber = self._open_session().declare_subscriber(
            key, on_sample, allowed_origin=zenoh.Locality.REMOTE
        )
        with self._lock:
            self._subscribers[topic] = subscriber

    def _decode(
        self, payload: zenoh.ZBytes, encoding: Any, declared: type[Message] | None, where: str
    ) -> Message | None:
        """The message of a payload, or None (logged, counted) if it fails its checks."""
        schema = wire.schema_of(str(encoding))
        expected = declared or (registered_type(schema) if schema else None)
        try:
            if expected is None:
                raise ValueError(f"schema {schema!r} is not a registered message type")
            if schema != expected.schema_name():
                raise ValueError(f"carries {expected.schema_name()}, got schema {schema!r}")
            return expected.from_json(payload.to_bytes())
        except Exception as exc:
            self.rejected += 1
            first_line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            log.error("%s: dropped a message from the network: %s", where, first_line)
            return None

    # -- services

    def advertise(self, service: str, handler: Handler) -> None:
        super().advertise(service, handler)
        if self.session is not None:
            self._declare_queryable(service)

    def unadvertise(self, service: str) -> None:
        super().unadvertise(service)
        with self._lock:
            queryable = self._queryables.pop(service, None)
        if queryable is not None and self.session is not None:
            queryable.undeclare()

    def _declare_queryable(self, service: str) -> None:
        request_type, _ = SERVICE_TYPES.get(service, (None, None))

        def on_query(query: zenoh.Query) -> None:
            if query.payload is None:
                _reply_error(query, f"a request to {service!r} carried no message")
                return
            request = self._decode(query.payload, query.encoding, request_type, service)
            if request is None:
                _reply_error(query, f"the request to {service!r} failed its schema check")
                return
            self._answer(service, query, request)

        queryable = self._open_session().declare_queryable(
            wire.service_key(service, self.namespace),
            on_query,
            allowed_origin=zenoh.Locality.REMOTE,
        )
        with self._lock:
            self._queryables[service] = queryable

    def _answer(self, service: str, query: zenoh.Query, request: Message) -> None:
        """Run the local handler on a remote request and reply (later, if it is async)."""
        try:
            result = self._services[service](request)
        except Exception as exc:
            _reply_error(query, f"{service!r} failed: {exc!r}")
            return
        if not inspect.isawaitable(result):
            _reply(query, result)
            return
        if self._loop is None or self._loop.is_closed():
            if inspect.iscoroutine(result):
                result.close()
            _reply_error(query, f"{service!r} is async but the bus is not running")
            return

        async def finish() -> Message:
            return await result

        def done(future) -> None:
            if future.cancelled():
                _reply_error(query, f"{service!r} was cancelled")
            elif future.exception() is not None:
                _reply_error(query, f"{service!r} failed: {future.exception()!r}")
            else:
                _reply(query, future.result())

        asyncio.run_coroutine_threadsafe(finish(), self._loop).add_done_callback(done)

    def resolve(self, service: str) -> Handler:
        """The local handler of ``service``, or a proxy that queries the network for it."""
        try:
            return super().resolve(service)
        except ServiceError:
            if self.session is None:
                raise
        return lambda request: self._remote_call(service, request)

    async def _remote_call(self, service: str, request: Message) -> Message:
        if self.session is None:
            raise ServiceError(f"no unit serves {service!r}: the transport is closed")
        loop = asyncio.get_running_loop()
        future: asyncio.Future = loop.create_future()
        replies: list[zenoh.Reply] = []

        def settle() -> None:
            if future.done():
                return
            if not replies:
                future.set_exception(ServiceError(f"no unit serves {service!r}"))
                return
            reply = replies[0]
            if reply.ok is None:
                error = reply.err
                payload = error.payload.to_bytes() if error is not None else b"no reply"
                text = payload.decode(errors="replace")
                try:
                    text = json.loads(text)["error"]
                except (ValueError, KeyError, TypeError):
                    pass
                future.set_exception(ServiceError(text))
                return
            response_type = SERVICE_TYPES.get(service, (None, None))[1]
            message = self._decode(reply.ok.payload, reply.ok.encoding, response_type, service)
            if message is None:
                future.set_exception(ServiceError(f"{service!r} sent a malformed response"))
            else:
                future.set_result(message)

        def on_drop() -> None:
            if not loop.is_closed():
                loop.call_soon_threadsafe(settle)

        self.session.get(
            wire.service_key(service, self.namespace),
            zenoh.handlers.Callback(replies.append, on_drop),
            payload=request.to_json(),
            encoding=zenoh.Encoding(wire.encoding_of(request.schema_name())),
            target=zenoh.QueryTarget.BEST_MATCHING,
            timeout=self.service_timeout_s,
            priority=zenoh.Priority.REAL_TIME
            if getattr(request, "urgent", False)
            else zenoh.Priority.DATA,
            express=bool(getattr(request, "urgent", False)),
            allowed_destination=zenoh.Locality.REMOTE,
        )
        return await future


def _reply(query: zenoh.Query, response: Any) -> None:
    if not isinstance(response, Message):
        _reply_error(query, f"the service answered {type(response).__name__}, not a Message")
        return
    try:
        query.reply(
            query.key_expr,
            response.to_json(),
            encoding=zenoh.Encoding(wire.encoding_of(response.schema_name())),
        )
    finally:
        query.drop()


def _reply_error(query: zenoh.Query, text: str) -> None:
    log.error("service request failed: %s", text)
    try:
        query.reply_err(
            json.dumps({"error": text}),
            encoding=zenoh.Encoding(wire.encoding_of(wire.ERROR_SCHEMA)),
        )
    finally:
        query.drop()


class BlockingClient:
    """Service calls to other processes for synchronous code: a bus on a thread of its own.

    A caller that is not a coroutine (a knowledge-base backend, a proxy of the skill server)
    cannot await a call, and must not block the loop of the bus it would share; this client
    opens a Zenoh session of its own, on an event loop in a daemon thread, and blocks its
    caller -- any thread, that of another loop included -- until the answer.

    Parameters
    ----------
    connect : sequence of str
        Zenoh endpoints of the system.
    name : str
        This client's name on the network.
    timeout : float
        Default time a call waits for its answer, s.

    Raises
    ------
    ServiceError, TimeoutError
        From :meth:`call`, as :meth:`Bus.call <apprentice.bus.Bus.call>` raises them.
    """

    def __init__(self, connect: Sequence[str], name: str, timeout: float = 10.0) -> None:
        self.timeout = float(timeout)
        self.transport = ZenohTransport(connect=connect, name=name, service_timeout_s=timeout)
        self.bus = Bus(self.transport)
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name=name, daemon=True)
        self._thread.start()
        try:
            self.run(self.bus.start())
        except BaseException:
            self.close()
            raise

    def run(self, coro: Coroutine[Any, Any, T], timeout: float | None = None) -> T:
        """Run ``coro`` on the client's loop; its value (waits ``timeout`` + 5 s at most)."""
        future = asyncio.run_coroutine_threadsafe(coro, self._loop)
        return future.result((self.timeout if timeout is None else timeout) + 5)

    def wait_for_service(self, service: str, timeout: float) -> None:
        """Block until another process serves ``service`` (TimeoutError after ``timeout``)."""
        self.run(self.transport.wait_for_service(service, timeout=timeout), timeout)

    def call(self, service: str, request: Message, timeout: float | None = None) -> Any:
        """Call ``service`` with ``request`` and block until the answer."""
        wait = self.timeout if timeout is None else timeout
        return self.run(self.bus.call(service, request, timeout=wait), wait)

    def close(self) -> None:
        """Close the session and end the thread (idempotent)."""
        if self._loop.is_closed():
            return
        if self.transport.session is not None:
            self.run(self.bus.stop())
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)
        self._loop.close()
