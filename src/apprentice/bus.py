"""The message bus: named topics (publish/subscribe) and services (request/response).

Units of the apprentice talk only through a :class:`Bus`. The bus gives modules one small API and
hands the carrying of messages to a :class:`Transport`. The embedded default,
:class:`InProcessTransport`, delivers within one process; :class:`apprentice.zenoh_transport.
ZenohTransport` carries the same topics and services between processes and machines (messages as
JSON tagged with their type, :meth:`apprentice.messages.Message.to_json`, checked against
:data:`apprentice.messages.TOPIC_TYPES`) without any module changing.

Delivery model
--------------
Each :class:`Subscription` owns a queue ordered by **priority** and, within one priority, by
arrival. A message whose ``urgent`` field is true jumps to :attr:`Priority.URGENT` whatever the
subscription's priority for its topic, so a stop order or a safety alarm is always the next
thing a consumer sees.
A subscription is consumed in one of three ways:

* with a handler (sync or async function of the message): a worker task on the loop calls it for
  each message, in priority order. A handler that raises is logged and counted
  (:attr:`Subscription.errors`); the worker and the bus carry on.
* inline (``inline=True``, sync handler): the handler runs inside :meth:`Bus.publish`, in the
  publisher's thread and call stack, whichever thread that is -- for checks that must act within
  the same control cycle (the watchdog). What "inline" guarantees: for a message published **in
  this process**, the handler has returned when ``publish`` returns. For a message that comes
  from **another process**, it runs in the transport's receiving thread as soon as the message
  arrives -- nothing more can be promised across a network, so a check that must be synchronous
  with a control cycle lives in the process of the robot (``apprentice serve --units
  robot,watchdog``). An inline handler must be quick and thread-safe.
* without a handler: an *inbox* the owner pulls from (``await sub.get()``, ``async for``), possibly
  merging several topics with different priorities (the dialogue manager).
  :meth:`Subscription.discard` drops pending messages below a priority, for pre-emption.

Example
-------
>>> import asyncio
>>> from apprentice.messages import Prompt
>>> async def main():
...     async with Bus() as bus:
...         inbox = bus.subscribe({"a": Priority.NORMAL, "b": Priority.HIGH})
...         bus.publish("a", Prompt(text="first"))
...         bus.publish("b", Prompt(text="second"))
...         return [(await inbox.get()).message.text for _ in range(2)]
>>> asyncio.run(main())
['second', 'first']
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextvars
import inspect
import logging
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Awaitable, Callable, Iterable, Mapping
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, NamedTuple, TypeVar

from apprentice.messages import SERVICE_TYPES, TOPIC_TYPES, Message

__all__ = [
    "Bus",
    "Delivery",
    "InProcessTransport",
    "Priority",
    "ServiceError",
    "Subscription",
    "SubscriptionClosed",
    "Transport",
    "Unit",
]

log = logging.getLogger(__name__)

Handler = Callable[[Any], Any]
"""A subscriber or service handler: a function of the message, sync or async. Its argument is
the topic's (or the service's request) type, a :class:`Message` subclass, which the bus checks
when a message is published; so a handler is typed with the message type it takes."""

T = TypeVar("T")

Sink = Callable[[str, Message], None]
"""What a transport calls to hand a message of a topic to the local side."""


class Priority(IntEnum):
    """Delivery priorities; higher is served first. Any int works, these are the usual ones."""

    LOW = -10
    NORMAL = 0
    HIGH = 10
    URGENT = 100
    """Given to every message whose ``urgent`` field is true."""


class Delivery(NamedTuple):
    """One message taken from a subscription: topic, message, and the priority it was queued at."""

    topic: str
    message: Message
    priority: int


class SubscriptionClosed(Exception):
    """Raised by :meth:`Subscription.get` once the subscription is closed and drained."""


class ServiceError(RuntimeError):
    """A service call failed: no such service, or the handler raised (the cause is chained)."""


# --------------------------------------------------------------------------- subscriptions


class Subscription:
    """A priority queue of messages from one or more topics, fed by the bus.

    Create it with :meth:`Bus.subscribe`, not directly.

    Attributes
    ----------
    topics : dict of str to int
        Each subscribed topic and the priority its messages are queued at.
    maxsize : int
        Bound on pending messages (0: unbounded). When full, the oldest message of the lowest
        pending priority is dropped (a slow consumer of 50 Hz robot states keeps the newest ones),
        or the newcomer if it is less urgent than everything pending; an urgent message is never
        dropped, the queue grows past its bound for it instead.
    dropped : int
        Messages dropped because the queue was full.
    errors : int
        Exceptions raised by the handler (each one logged).
    """

    def __init__(
        self,
        bus: Bus,
        topics: dict[str, int],
        handler: Handler | None,
        *,
        inline: bool,
        maxsize: int,
        name: str,
    ) -> None:
        self._bus = bus
        self.topics = topics
        self.handler = handler
        self.inline = inline
        self.maxsize = maxsize
        self.name = name
        self.dropped = 0
        self.errors = 0
        self._queues: dict[int, deque[Delivery]] = {}
        self._count = 0
        self._waiters: deque[asyncio.Future[None]] = deque()
        self._closed = False
        self._worker: asyncio.Task[None] | None = None

    def __repr__(self) -> str:
        return f"<Subscription {self.name} topics={sorted(self.topics)} pending={self._count}>"

    @property
    def pending(self) -> int:
        """Number of messages waiting to be consumed."""
        return self._count

    @property
    def closed(self) -> bool:
        """True once :meth:`close` was called."""
        return self._closed

    # -- feeding (the transport calls this, on the loop thread)

    def deliver(self, topic: str, message: Message) -> None:
        """Run the inline handler on ``message`` of ``topic``, or queue it. Never raises.

        Safe from any thread: an inline handler runs at once in the calling thread; a message
        for the queue is handed to the bus loop when it arrives from another thread.
        """
        if self._closed:
            return
        if self.inline:
            self._call_inline(message, topic)
            return
        loop = self._bus._loop
        if loop is not None and threading.get_ident() != self._bus._thread:
            try:
                loop.call_soon_threadsafe(self._enqueue, topic, message)
            except RuntimeError:  # the loop has closed under a publishing thread
                log.warning("%s: bus loop closed; dropped a message on %s", self.name, topic)
            return
        self._enqueue(topic, message)

    def _enqueue(self, topic: str, message: Message) -> None:
        if self._closed:
            return
        priority = int(Priority.URGENT if getattr(message, "urgent", False) else self.topics[topic])
        if self.maxsize and self._count >= self.maxsize and not self._make_room(priority):
            return
        self._queues.setdefault(priority, deque()).append(Delivery(topic, message, priority))
        self._count += 1
        self._wake_one()

    def _make_room(self, priority: int) -> bool:
        """Drop one message to stay within ``maxsize``; False if the newcomer is the one dropped.

        The victim is the oldest message of the lowest pending priority, unless the newcomer is
        less urgent than everything pending (then it is dropped itself). Urgent messages are
        never dropped: with only urgent ones pending, the queue grows past its bound.
        """
        lowest = min(p for p, q in self._queues.items() if q)
        if priority < lowest:
            victim_is_newcomer = True
        elif lowest >= Priority.URGENT:
            return True
        else:
            self._queues[lowest].popleft()
            self._count -= 1
            victim_is_newcomer = False
        self.dropped += 1
        if self.dropped == 1 or self.dropped % 1000 == 0:
            log.warning("%s: queue full, dropped %d message(s) so far", self.name, self.dropped)
        return not victim_is_newcomer

    def _call_inline(self, message: Message, topic: str) -> None:
        assert self.handler is not None  # only a subscription with a handler runs inline
        try:
            result = self.handler(message)
            if inspect.isawaitable(result):
                raise TypeError("an inline handler must be a plain function, not a coroutine")
        except Exception:
            self.errors += 1
            log.exception("%s: inline handler failed on %s message", self.name, topic)

    def _wake_one(self) -> None:
        while self._waiters:
            waiter = self._waiters.popleft()
            if not waiter.done():
                waiter.set_result(None)
                return

    # -- consuming

    def get_nowait(self) -> Delivery:
        """The most urgent pending message, oldest first within a priority.

        Raises
        ------
        asyncio.QueueEmpty
            If nothing is pending.
        """
        for priority in sorted(self._queues, reverse=True):
            queue = self._queues[priority]
            if queue:
                self._count -= 1
                return queue.popleft()
        raise asyncio.QueueEmpty

    async def get(self) -> Delivery:
        """Wait for and return the most urgent pending message.

        Raises
        ------
        SubscriptionClosed
            When the subscription is closed and nothing is pending.
        """
        while not self._count:
            if self._closed:
                raise SubscriptionClosed(self.name)
            waiter = asyncio.get_running_loop().create_future()
            self._waiters.append(waiter)
            try:
                await waiter
            except asyncio.CancelledError:
                if waiter.done() and not waiter.cancelled():
                    self._wake_one()  # pass the wake-up we consumed on to the next getter
                raise
        return self.get_nowait()

    def __aiter__(self) -> Subscription:
        return self

    async def __anext__(self) -> Delivery:
        try:
            return await self.get()
        except SubscriptionClosed:
            raise StopAsyncIteration from None

    def discard(self, below: int = Priority.URGENT) -> int:
        """Drop every pending message queued at a priority lower than ``below``.

        The dialogue manager calls this when a stop pre-empts the conversation, so that stale
        requests queued before the stop are not acted on after it.

        Returns
        -------
        int
            How many messages were dropped.
        """
        n = 0
        for priority, queue in self._queues.items():
            if priority < below:
                n += len(queue)
                queue.clear()
        self._count -= n
        return n

    def close(self) -> None:
        """Stop receiving; a waiting :meth:`get` raises :class:`SubscriptionClosed`."""
        if self._closed:
            return
        self._closed = True
        self._bus._detach(self)
        for waiter in self._waiters:
            if not waiter.done():
                waiter.set_result(None)
        self._waiters.clear()
        if self._worker is not None and not self._worker.done():
            self._worker.cancel()

    # -- the worker of handler subscriptions

    async def _run_handler(self) -> None:
        assert self.handler is not None  # only a subscription with a handler has a worker
        while True:
            try:
                delivery = await self.get()
            except SubscriptionClosed:
                return
            try:
                result = self.handler(delivery.message)
                if inspect.isawaitable(result):
                    await result
            except asyncio.CancelledError:
                raise
            except Exception:
                self.errors += 1
                log.exception("%s: handler failed on %s message", self.name, delivery.topic)


# --------------------------------------------------------------------------- transports


class Transport(ABC):
    """What carries messages between publishers and subscribers, and requests to services.

    The bus calls these methods; modules never do. A transport delivers a published message to
    every *sink* attached to its topic, in the publisher's thread (local subscriptions are sinks;
    a network transport also sends it to the other processes, and calls the sinks for messages
    arriving from them, in its receiving thread).
    """

    async def start(self) -> None:  # noqa: B027  (optional hook)
        """Open connections (nothing for the in-process transport)."""

    async def stop(self) -> None:  # noqa: B027
        """Close connections."""

    @abstractmethod
    def publish(self, topic: str, message: Message) -> None:
        """Carry ``message`` to every sink attached to ``topic``. Must not raise on a bad sink."""

    @abstractmethod
    def attach(self, topic: str, sink: Sink) -> None:
        """Call ``sink(topic, message)`` for every message later published on ``topic``."""

    @abstractmethod
    def detach(self, topic: str, sink: Sink) -> None:
        """Undo :meth:`attach`."""

    @abstractmethod
    def advertise(self, service: str, handler: Handler) -> None:
        """Serve requests on ``service`` with ``handler``.

        Raises
        ------
        ValueError
            If the service is already served.
        """

    @abstractmethod
    def unadvertise(self, service: str) -> None:
        """Stop serving ``service``."""

    async def wait_for_service(self, service: str, timeout: float = 10.0) -> None:
        """Wait until a unit serves ``service`` (in one process: until one advertises it; a
        network transport waits for another process to).

        Raises
        ------
        TimeoutError
            If none does within ``timeout`` seconds.
        """
        try:
            async with asyncio.timeout(timeout):
                while True:
                    try:
                        self.resolve(service)
                        return
                    except ServiceError:
                        await asyncio.sleep(0.01)
        except TimeoutError:
            raise TimeoutError(f"no unit offered {service!r} within {timeout} s") from None

    @abstractmethod
    def resolve(self, service: str) -> Handler:
        """The callable that answers requests on ``service`` (for a remote service, a proxy).

        Raises
        ------
        ServiceError
            If nobody serves it.
        """


class InProcessTransport(Transport):
    """Delivery within one process: published messages go straight to the attached sinks.

    Parameters
    ----------
    serialise : bool
        If true, every message, request and response makes a JSON round trip on the way, as it
        would over a process boundary. Slower; it proves in tests that the messages are wire-safe.
    """

    def __init__(self, *, serialise: bool = False) -> None:
        self.serialise = serialise
        self._sinks: dict[str, list[Sink]] = {}
        self._services: dict[str, Handler] = {}

    def publish(self, topic: str, message: Message) -> None:
        if self.serialise:
            message = _roundtrip(message, TOPIC_TYPES.get(topic))
        for sink in list(self._sinks.get(topic, ())):
            try:
                sink(topic, message)
            except Exception:
                log.exception("sink for %s failed", topic)

    def attach(self, topic: str, sink: Sink) -> None:
        self._sinks.setdefault(topic, []).append(sink)

    def detach(self, topic: str, sink: Sink) -> None:
        sinks = self._sinks.get(topic, [])
        if sink in sinks:
            sinks.remove(sink)

    def advertise(self, service: str, handler: Handler) -> None:
        if service in self._services:
            raise ValueError(f"service {service!r} is already advertised")
        if not self.serialise:
            self._services[service] = handler
            return
        types = SERVICE_TYPES.get(service, (None, None))

        def wire(request: Message, _h: Handler = handler) -> Any:
            request = _roundtrip(request, types[0])
            result = _h(request)
            if inspect.isawaitable(result):
                return _roundtrip_async(result, types[1])
            return _roundtrip(result, types[1])

        self._services[service] = wire

    def unadvertise(self, service: str) -> None:
        self._services.pop(service, None)

    def resolve(self, service: str) -> Handler:
        try:
            return self._services[service]
        except KeyError:
            raise ServiceError(f"no unit serves {service!r}") from None


def _roundtrip(message: Message, declared: type[Message] | None) -> Message:
    return (declared or type(message)).from_json(message.to_json())


async def _roundtrip_async(result: Awaitable[Message], declared: type[Message] | None) -> Message:
    return _roundtrip(await result, declared)


# --------------------------------------------------------------------------- the bus


class Bus:
    """Topics and services for the units of one process.

    Parameters
    ----------
    transport : Transport, optional
        What carries the messages; :class:`InProcessTransport` by default.

    Notes
    -----
    The bus belongs to the asyncio loop it is started on (:meth:`start`, or ``async with``).
    :meth:`publish` may be called from any thread, so a simulation stepping in its own thread
    can publish: inline handlers run in the publishing thread, and a message for a queued
    subscription is handed to the loop (``call_soon_threadsafe``).
    """

    def __init__(self, transport: Transport | None = None) -> None:
        self.transport = transport or InProcessTransport()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: int | None = None
        self._subscriptions: list[Subscription] = []
        self._counter = 0

    async def start(self) -> None:
        """Bind the bus to the running loop and start the transport."""
        self._loop = asyncio.get_running_loop()
        self._thread = threading.get_ident()
        await self.transport.start()

    async def stop(self) -> None:
        """Close every subscription and stop the transport."""
        for sub in list(self._subscriptions):
            sub.close()
        await self.transport.stop()
        self._loop = self._thread = None

    async def __aenter__(self) -> Bus:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    # -- topics

    def subscribe(
        self,
        topics: str | Iterable[str] | Mapping[str, int],
        handler: Handler | None = None,
        *,
        priority: int = Priority.NORMAL,
        inline: bool = False,
        maxsize: int = 0,
        name: str | None = None,
    ) -> Subscription:
        """Receive the messages of one or more topics.

        Parameters
        ----------
        topics : str, iterable of str, or mapping of str to int
            The topic(s). A mapping gives each topic its own priority.
        handler : callable, optional
            Called with each message (sync or async). Without one, the subscription is an inbox
            to pull from with :meth:`Subscription.get`.
        priority : int
            Priority of the topics not given one by a mapping.
        inline : bool
            Run the (sync) handler inside :meth:`publish` instead of on a worker task.
        maxsize : int
            Bound on pending messages, 0 for none (see :class:`Subscription`).
        name : str, optional
            Name used in log messages.

        Returns
        -------
        Subscription

        Raises
        ------
        ValueError
            If no topic is given, or ``inline`` without a handler.
        RuntimeError
            If a handler subscription is made with no running event loop (its worker needs one).
        """
        if isinstance(topics, str):
            table = {topics: int(priority)}
        elif isinstance(topics, Mapping):
            table = {str(t): int(p) for t, p in topics.items()}
        else:
            table = {str(t): int(priority) for t in topics}
        if not table:
            raise ValueError("subscribe: topics is empty")
        if inline and handler is None:
            raise ValueError("subscribe: inline=True needs a handler")
        if maxsize < 0:
            raise ValueError(f"subscribe: maxsize must be >= 0, got {maxsize}")
        self._counter += 1
        sub = Subscription(
            self,
            table,
            handler,
            inline=inline,
            maxsize=maxsize,
            name=name or f"sub{self._counter}:{','.join(table)}",
        )
        if handler is not None and not inline:
            try:
                loop = asyncio.get_running_loop()
            except RuntimeError:
                raise RuntimeError(
                    f"subscribe({sorted(table)}): a handler subscription needs a running event "
                    "loop; subscribe from Unit.on_start or another coroutine"
                ) from None
            sub._worker = loop.create_task(sub._run_handler(), name=sub.name)
        for topic in table:
            self.transport.attach(topic, sub.deliver)
        self._subscriptions.append(sub)
        return sub

    def _detach(self, sub: Subscription) -> None:
        for topic in sub.topics:
            self.transport.detach(topic, sub.deliver)
        if sub in self._subscriptions:
            self._subscriptions.remove(sub)

    def publish(self, topic: str, message: Message) -> None:
        """Publish ``message`` on ``topic``. Returns at once; never blocks on subscribers.

        Raises
        ------
        TypeError
            If ``message`` is not a :class:`Message`, or not of the type registered for ``topic``
            in :data:`apprentice.messages.TOPIC_TYPES`.
        """
        _check_type(message, TOPIC_TYPES.get(topic), f"topic {topic!r}")
        self.transport.publish(topic, message)

    # -- services

    def advertise(self, service: str, handler: Handler) -> None:
        """Serve ``service``: ``handler(request)`` (sync or async) returns the response message.

        A sync handler lets :meth:`call_nowait` act before it returns (a stop within the cycle).
        """
        self.transport.advertise(service, handler)

    def unadvertise(self, service: str) -> None:
        """Stop serving ``service``."""
        self.transport.unadvertise(service)

    async def call(self, service: str, request: Message, *, timeout: float | None = None) -> Any:
        """Send ``request`` to ``service`` and wait for the response.

        Raises
        ------
        ServiceError
            If nobody serves the service or its handler raised.
        TimeoutError
            If ``timeout`` seconds pass first.
        """
        future = self.call_nowait(service, request)
        if isinstance(future, concurrent.futures.Future):
            future = asyncio.wrap_future(future)
        return await asyncio.wait_for(future, timeout)

    def call_nowait(
        self, service: str, request: Message
    ) -> asyncio.Future[Any] | concurrent.futures.Future[Any]:
        """Send ``request`` to ``service`` without waiting; return a future of the response.

        A **sync** handler runs before this returns, in the caller's thread (the returned future
        is already done), which is what a 50 Hz safety check needs. An async handler is started
        as a task on the bus loop.
        The future holds a :class:`ServiceError` if the service is unknown or the handler raised.

        Returns
        -------
        asyncio.Future or concurrent.futures.Future
            An asyncio future when called on the bus loop, a concurrent one otherwise (from another
            thread, or with no loop running); both have ``done()`` and ``result()``.

        Raises
        ------
        TypeError
            If ``request`` is not of the type registered for ``service``.
        """
        request_type = SERVICE_TYPES.get(service, (None, None))[0]
        _check_type(request, request_type, f"service {service!r}")
        on_loop = self._on_loop()
        future: asyncio.Future[Any] | concurrent.futures.Future[Any]
        future = (
            asyncio.get_running_loop().create_future() if on_loop else concurrent.futures.Future()
        )
        try:
            result = self.transport.resolve(service)(request)
        except Exception as exc:
            future.set_exception(_service_error(service, exc))
            return future
        if not inspect.isawaitable(result):
            future.set_result(result)
            return future
        if on_loop:
            task = asyncio.ensure_future(result)
            task.add_done_callback(lambda t: _settle(future, t, service))
            return future
        loop = self._loop
        if loop is None or not loop.is_running():
            if inspect.iscoroutine(result):
                result.close()
            future.set_exception(ServiceError(f"{service!r} is async but the bus is not running"))
            return future
        return asyncio.run_coroutine_threadsafe(_await_service(result, service), loop)

    def _on_loop(self) -> bool:
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            return False
        return loop is self._loop or self._loop is None


def _check_type(message: Any, expected: type[Message] | None, where: str) -> None:
    if not isinstance(message, Message):
        raise TypeError(f"{where}: expected a Message, got {type(message).__name__}")
    if expected is not None and not isinstance(message, expected):
        raise TypeError(f"{where} carries {expected.__name__}, got {type(message).__name__}")


def _service_error(service: str, exc: BaseException) -> ServiceError:
    if isinstance(exc, ServiceError):
        return exc
    err = ServiceError(f"{service!r} failed: {exc!r}")
    err.__cause__ = exc
    return err


def _settle(
    future: asyncio.Future[Any] | concurrent.futures.Future[Any],
    task: asyncio.Future[Any],
    service: str,
) -> None:
    if future.done():
        return
    if task.cancelled():
        future.cancel()
    elif (exc := task.exception()) is not None:
        future.set_exception(_service_error(service, exc))
    else:
        future.set_result(task.result())


async def _await_service(result: Awaitable[Any], service: str) -> Any:
    try:
        return await result
    except Exception as exc:
        raise _service_error(service, exc) from exc


# --------------------------------------------------------------------------- units


#: Late ticks of one timer within this many seconds are logged as one summary line.
LATE_SUMMARY_S = 5.0
#: How long :meth:`Unit.stop` waits for the unit's worker threads to return, s.
THREAD_JOIN_S = 30.0
#: Most worker threads of one unit at a time (:meth:`Unit.to_thread`; made as needed): more
#: than the default executor's on a small machine, so that a long call (an execution served
#: over ``skills/call``) never leaves a stop waiting for a thread.
UNIT_WORKERS = 16


@dataclass
class _LateSpell:
    """Late ticks of one timer since ``since`` (``time.monotonic()``), after the first."""

    since: float
    count: int = 0
    skipped: int = 0
    worst_s: float = 0.0
    level: int = logging.DEBUG

    def add(self, late_s: float, skipped: int, level: int) -> None:
        self.count += 1
        self.skipped += skipped
        self.worst_s = max(self.worst_s, late_s)
        self.level = max(self.level, level)


class Unit:
    """Base class of a module that lives on the bus, with an async start/stop lifecycle.

    Subclasses override :meth:`on_start` (subscribe, advertise, spawn periodic work) and, if they
    hold other resources, :meth:`on_stop`. Whatever they made through :meth:`subscribe`,
    :meth:`advertise`, :meth:`spawn` and :meth:`every` is undone by :meth:`stop` automatically,
    and blocking work started with :meth:`to_thread` has returned when :meth:`stop` returns (a
    cancelled task cannot stop a thread, so the unit waits for it: whatever the thread uses --
    a knowledge base, a controller -- may be closed after the unit's stop, not before).

    Parameters
    ----------
    bus : Bus
        The bus the unit talks on.
    name : str, optional
        Name for logs; the class name in lower case by default.

    Attributes
    ----------
    failed : str or None
        Why the unit is failing, if it is: a task of :meth:`spawn` died, or the last tick of an
        :meth:`every` raised (cleared by the next tick that does not).
    """

    def __init__(self, bus: Bus, *, name: str | None = None) -> None:
        self.bus = bus
        self.name = name or type(self).__name__.lower()
        self.log = logging.getLogger(f"apprentice.unit.{self.name}")
        self.failed: str | None = None
        self._late: dict[str, _LateSpell] = {}
        self._running = False
        self._subscriptions: list[Subscription] = []
        self._services: list[str] = []
        self._tasks: set[asyncio.Task[Any]] = set()
        self._workers: concurrent.futures.ThreadPoolExecutor | None = None
        self._threads: set[concurrent.futures.Future[Any]] = set()

    @property
    def running(self) -> bool:
        """True between :meth:`start` and :meth:`stop`."""
        return self._running

    async def start(self) -> None:
        """Start the unit (idempotent)."""
        if self._running:
            return
        self._running = True
        self.failed = None
        try:
            await self.on_start()
        except BaseException:
            await self.stop()
            raise
        self.log.debug("started")

    async def stop(self) -> None:
        """Stop the unit and release what it subscribed, advertised and spawned (idempotent)."""
        if not self._running:
            return
        self._running = False
        try:
            await self.on_stop()
        finally:
            for sub in self._subscriptions:
                sub.close()
            for service in self._services:
                self.bus.unadvertise(service)
            tasks = list(self._tasks)
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            await self._join_threads()
            self._subscriptions.clear()
            self._services.clear()
            self._tasks.clear()
            self.log.debug("stopped")

    async def _join_threads(self) -> None:
        """Wait (at most :data:`THREAD_JOIN_S`) for the threads of :meth:`to_thread` to return."""
        workers, self._workers = self._workers, None
        running = [asyncio.wrap_future(f) for f in list(self._threads) if not f.done()]
        if running:
            self.log.debug("waiting for %d worker thread(s) to return", len(running))
            _, late = await asyncio.wait(running, timeout=THREAD_JOIN_S)
            if late:
                self.log.error("%d worker thread(s) still running %.0f s after the stop",
                               len(late), THREAD_JOIN_S)  # fmt: skip
        if workers is not None:
            workers.shutdown(wait=False)

    async def __aenter__(self) -> Unit:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    async def on_start(self) -> None:
        """Hook: set the unit up. The default does nothing."""

    async def on_stop(self) -> None:
        """Hook: release resources of the unit's own. The default does nothing."""

    # -- helpers that are cleaned up on stop

    def subscribe(self, topics: Any, handler: Handler | None = None, **kwargs: Any) -> Subscription:
        """:meth:`Bus.subscribe`, closed on :meth:`stop`; the name defaults to the unit's."""
        kwargs.setdefault("name", f"{self.name}<-{topics if isinstance(topics, str) else '+'}")
        sub = self.bus.subscribe(topics, handler, **kwargs)
        self._subscriptions.append(sub)
        return sub

    def advertise(self, service: str, handler: Handler) -> None:
        """:meth:`Bus.advertise`, withdrawn on :meth:`stop`."""
        self.bus.advertise(service, handler)
        self._services.append(service)

    def spawn(self, coro: Awaitable[Any], *, name: str | None = None) -> asyncio.Task[Any]:
        """Run ``coro`` as a task cancelled on :meth:`stop`; an exception it dies of is logged."""
        task = asyncio.ensure_future(coro)
        if name:
            task.set_name(f"{self.name}:{name}")
        self._tasks.add(task)
        task.add_done_callback(self._task_done)
        return task

    async def to_thread(self, function: Callable[..., T], /, *args: Any) -> T:
        """Run blocking ``function(*args)`` in one of the unit's worker threads; await its result.

        As :func:`asyncio.to_thread` (the context variables go along), except that :meth:`stop`
        waits for the thread to return: cancelling the awaiting task does not stop a thread, and
        what the thread uses is released only after the unit's stop.
        """
        if self._workers is None:
            self._workers = concurrent.futures.ThreadPoolExecutor(
                UNIT_WORKERS, thread_name_prefix=f"unit-{self.name}"
            )
        context = contextvars.copy_context()
        future = self._workers.submit(context.run, function, *args)
        self._threads.add(future)
        future.add_done_callback(self._threads.discard)
        return await asyncio.wrap_future(future)

    def _task_done(self, task: asyncio.Task[Any]) -> None:
        self._tasks.discard(task)
        if not task.cancelled() and task.exception() is not None:
            self.failed = f"task {task.get_name()} died: {task.exception()!r}"
            self.log.error("task %s died", task.get_name(), exc_info=task.exception())

    def on_late(self, name: str, late_s: float, skipped: int) -> None:
        """The ticks of :meth:`every` ``name`` ran ``late_s`` s after they were due (the loop
        was busy with something else), and ``skipped`` of them are skipped. Logged through
        :meth:`report_late`; a unit whose timer must account for its lateness (the watchdog's)
        overrides it."""
        self.report_late(name, late_s, skipped, logging.WARNING)

    def report_late(
        self, name: str, late_s: float, skipped: int, level: int, note: str = ""
    ) -> None:
        """Log a late tick without flooding the log: the first of a quiet spell at once, the
        others of the next :data:`LATE_SUMMARY_S` seconds as one summary line (how many, the
        worst lateness, ticks skipped) at the most severe of their levels.

        The summary is written by the next late tick after the spell, or by the timer's next
        tick (:meth:`every`), whichever comes first.
        """
        now = time.monotonic()
        spell = self._late.get(name)
        if spell is not None and now - spell.since < LATE_SUMMARY_S:
            spell.add(late_s, skipped, level)
            return
        self._flush_late(name)
        self.log.log(level, "%s: ran %.3f s late, skipping %d tick(s)%s (more late ticks are "
                     "summed up every %.0f s)", name, late_s, skipped, note,
                     LATE_SUMMARY_S)  # fmt: skip
        self._late[name] = _LateSpell(now)

    def _flush_late(self, name: str, if_older_than: float = 0.0) -> None:
        spell = self._late.get(name)
        if spell is None or time.monotonic() - spell.since < if_older_than:
            return
        del self._late[name]
        if spell.count:
            self.log.log(spell.level, "%s: %d more late tick(s) in %.1f s, the worst %.3f s late, "
                         "%d tick(s) skipped", name, spell.count, time.monotonic() - spell.since,
                         spell.worst_s, spell.skipped)  # fmt: skip

    def every(
        self, period_s: float, callback: Callable[[], Any], *, name: str = "tick"
    ) -> asyncio.Task[Any]:
        """Call ``callback`` (sync or async) every ``period_s`` seconds until :meth:`stop`.

        The ticks are drift-free: tick ``k`` is due at ``start + k * period_s`` on the loop clock,
        so a slow callback does not shift the later ones; ticks missed entirely are skipped (and
        logged), not bunched. A callback that raises is logged and the ticking goes on.

        Raises
        ------
        ValueError
            If ``period_s`` is not positive.
        """
        if not period_s > 0:
            raise ValueError(f"every: period_s must be > 0, got {period_s!r}")
        return self.spawn(self._ticker(period_s, callback, name), name=name)

    async def _ticker(self, period_s: float, callback: Callable[[], Any], name: str) -> None:
        loop = asyncio.get_running_loop()
        start = loop.time()
        k = 0
        while True:
            try:
                result = callback()
                if inspect.isawaitable(result):
                    await result
                if self.failed is not None and self.failed.startswith(f"{name}: "):
                    self.failed = None  # it works again
            except Exception as exc:
                self.failed = f"{name}: {exc!r}"
                self.log.exception("%s: periodic callback failed", name)
            k += 1
            now = loop.time()
            due = start + k * period_s
            if now > due:
                skipped = int((now - due) // period_s) + 1
                self.on_late(name, now - due + period_s, skipped)
                k += skipped
                due = start + k * period_s
            elif name in self._late:
                self._flush_late(name, if_older_than=LATE_SUMMARY_S)
            await asyncio.sleep(due - now)
