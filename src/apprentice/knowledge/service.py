"""The knowledge base reached over the bus: one process owns the store, the others ask it.

The embedded store is locked by the process that opens it. In a system of several processes
(``apprentice serve``) the knowledge unit's process owns it and serves :data:`QUERY_SERVICE`
with :class:`KnowledgeService`; every other process -- and ``apprentice kb --connect ENDPOINT``
while a session runs -- reads it through :class:`BusBackend`, a
:class:`~apprentice.knowledge.backends.Backend` whose queries are requests on that service, so
the whole :class:`~apprentice.knowledge.store.KnowledgeBase` API (tasks, learned tasks,
validation, recommendation, SPARQL) works unchanged on top of it.

The service is read-only: SPARQL updates over the bus are refused, because the bus carries no
credentials (the REST face, ``apprentice kb serve``, is the place for an authenticated writer).
Changes to the knowledge base are made by the units of the owning process (the skill server).
"""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Sequence
from typing import Any

from pydantic import Field

from apprentice.bus import Bus, ServiceError, Unit
from apprentice.knowledge.backends import Backend, QueryLimits, SparqlError, StoreUnavailable
from apprentice.knowledge.guard import check_sparql
from apprentice.knowledge.store import KnowledgeBase
from apprentice.messages import Message, register_service

__all__ = ["QUERY_SERVICE", "BusBackend", "KnowledgeService", "SparqlAnswer", "SparqlQuery"]

QUERY_SERVICE = "knowledge/query"
"""A SPARQL query to the knowledge base of the process that owns it."""


class SparqlQuery(Message):
    """Request on :data:`QUERY_SERVICE`: a SPARQL query and the prefixes it may use."""

    sparql: str
    prefixes: dict[str, str] = Field(default_factory=dict)


class SparqlAnswer(Message):
    """Reply on :data:`QUERY_SERVICE`.

    Attributes
    ----------
    results : str
        SPARQL JSON results (SELECT, ASK) or N-Triples (CONSTRUCT, DESCRIBE), as text.
    kind : {"json", "ntriples", "error"}
    error : str
        Why the query was rejected, when ``kind`` is ``"error"``.
    """

    results: str = ""
    kind: str = "json"
    error: str = ""


register_service(QUERY_SERVICE, SparqlQuery, SparqlAnswer)


class KnowledgeService(Unit):
    """Serves :data:`QUERY_SERVICE` from the knowledge base this process owns.

    Parameters
    ----------
    bus : Bus
    kb : KnowledgeBase
        The open knowledge base (the unit does not close it).
    """

    def __init__(self, bus: Bus, kb: KnowledgeBase, name: str = "knowledge") -> None:
        super().__init__(bus, name=name)
        self.kb = kb

    async def on_start(self) -> None:
        self.advertise(QUERY_SERVICE, self.answer)

    def answer(self, request: SparqlQuery) -> SparqlAnswer:
        """Run one query; a rejected query is an answer of kind ``"error"``, not a failure.

        Queries come from other processes, so they pass the REST face's checks
        (:func:`~apprentice.knowledge.guard.check_sparql`: no SERVICE or LOAD, nothing nested
        deep enough to crash the parser) and run within :class:`QueryLimits`.
        """
        try:
            check_sparql(request.sparql)
            result = self.kb.backend.query(
                request.sparql, request.prefixes or None, limits=QueryLimits()
            )
        except SparqlError as exc:
            return SparqlAnswer(kind="error", error=str(exc))
        if isinstance(result, str):
            return SparqlAnswer(results=result, kind="ntriples")
        return SparqlAnswer(results=json.dumps(result))


class BusBackend(Backend):
    """A read-only backend whose queries go to the process that owns the knowledge base.

    Parameters
    ----------
    connect : sequence of str
        Zenoh endpoints of the system (``tcp/127.0.0.1:7447``).
    timeout : float
        How long to wait for the owner to appear, and for each answer, s.

    Raises
    ------
    StoreUnavailable
        If no process serves the knowledge base within ``timeout``.
    """

    def __init__(self, connect: Sequence[str], *, timeout: float = 10.0) -> None:
        from apprentice.zenoh_transport import ZenohTransport

        self.location = f"the knowledge unit at {', '.join(connect)}"
        self.timeout = float(timeout)
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="kb-bus", daemon=True)
        self._thread.start()
        self._bus = Bus(ZenohTransport(connect=connect, name=f"kb-client-{id(self):x}"))
        try:
            self._run(self._open())
        except Exception as exc:
            self.close()
            raise StoreUnavailable(f"{self.location} did not answer: {exc}") from exc

    async def _open(self) -> None:
        await self._bus.start()
        await self._bus.transport.wait_for_service(QUERY_SERVICE, timeout=self.timeout)

    def _run(self, coro) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(self.timeout + 5)

    def query(
        self,
        sparql: str,
        prefixes: dict[str, str] | None = None,
        limits: QueryLimits | None = None,
    ) -> dict[str, Any] | str:
        """See :meth:`Backend.query`; the owning process applies its own limits."""
        try:
            answer = self._run(
                self._bus.call(
                    QUERY_SERVICE,
                    SparqlQuery(sparql=sparql, prefixes=prefixes or {}),
                    timeout=self.timeout,
                )
            )
        except (ServiceError, TimeoutError) as exc:
            raise StoreUnavailable(f"{self.location}: {exc}") from exc
        if answer.kind == "error":
            raise SparqlError(answer.error)
        return answer.results if answer.kind == "ntriples" else json.loads(answer.results)

    def update(self, sparql: str, prefixes: dict[str, str] | None = None) -> None:
        raise StoreUnavailable(
            f"{self.location} is read-only over the bus: changes are made by the units that own "
            "the knowledge base (or through the authenticated REST face)"
        )

    def close(self) -> None:
        if self._loop.is_closed():
            return
        if self._bus.transport.session is not None:
            self._run(self._bus.stop())
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)
        self._loop.close()
