"""The knowledge base reached over the bus: one process owns the store, the others ask it.

The embedded store is locked by the process that opens it. In a system of several processes
(``apprentice serve``) the knowledge unit's process owns it and serves :data:`QUERY_SERVICE`
with :class:`KnowledgeService`; every other process -- and ``apprentice kb --connect ENDPOINT``
while a session runs -- reads it through :class:`BusBackend`, a
:class:`~apprentice.knowledge.backends.Backend` whose queries are requests on that service, so
the whole :class:`~apprentice.knowledge.store.KnowledgeBase` API (tasks, learned tasks,
validation, recommendation, SPARQL) works unchanged on top of it.

Writes travel on :data:`UPDATE_SERVICE`, and a server that writes needs authentication
whatever its address: every update is signed with the user's token as the shared secret
(:func:`apprentice.auth.sign`: HMAC-SHA256 over the service's name, a timestamp, a nonce and the
update) and the owner checks it (:class:`apprentice.auth.RequestVerifier`), so an unsigned,
tampered, stale or replayed update is refused with the reason, logged, and never applied; the
owner carries on.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence

from pydantic import Field

from apprentice.auth import AuthenticationError, RequestVerifier, Signature, sign
from apprentice.bus import Bus, ServiceError, Unit
from apprentice.knowledge.backends import (
    Backend,
    Limits,
    Prefixes,
    QueryLimits,
    Results,
    SparqlError,
    StoreUnavailable,
)
from apprentice.knowledge.guard import check_sparql
from apprentice.knowledge.store import KnowledgeBase
from apprentice.messages import Message, register_service

__all__ = [
    "QUERY_SERVICE",
    "UPDATE_SERVICE",
    "BusBackend",
    "KnowledgeService",
    "SparqlAnswer",
    "SparqlQuery",
    "SparqlUpdate",
]

log = logging.getLogger(__name__)

QUERY_SERVICE = "knowledge/query"
"""A SPARQL query to the knowledge base of the process that owns it."""

UPDATE_SERVICE = "knowledge/update"
"""A signed SPARQL update to the knowledge base of the process that owns it."""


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


class SparqlUpdate(Message):
    """Request on :data:`UPDATE_SERVICE`: a SPARQL update, signed.

    Attributes
    ----------
    sparql : str
    prefixes : dict
    timestamp_ms, nonce, mac :
        The :class:`~apprentice.auth.Signature` over :meth:`body` (empty: unsigned).
    """

    sparql: str
    prefixes: dict[str, str] = Field(default_factory=dict)
    timestamp_ms: int = 0
    nonce: str = ""
    mac: str = ""

    def body(self) -> bytes:
        """The bytes the signature covers: the update and its prefixes, canonical JSON."""
        return json.dumps(
            {"sparql": self.sparql, "prefixes": self.prefixes},
            sort_keys=True,
            separators=(",", ":"),
        ).encode()

    def signed(self, token: str) -> SparqlUpdate:
        """This update with a fresh signature under ``token``."""
        signature = sign(token, UPDATE_SERVICE, self.body())
        return self.model_copy(
            update={
                "timestamp_ms": signature.timestamp_ms,
                "nonce": signature.nonce,
                "mac": signature.mac,
            }
        )

    def signature(self) -> Signature | None:
        """The signature it carries, or None if it is unsigned."""
        return Signature(self.timestamp_ms, self.nonce, self.mac) if self.mac else None


register_service(UPDATE_SERVICE, SparqlUpdate, SparqlAnswer)


class KnowledgeService(Unit):
    """Serves :data:`QUERY_SERVICE` and :data:`UPDATE_SERVICE` from the knowledge base this
    process owns.

    Parameters
    ----------
    bus : Bus
    kb : KnowledgeBase
        The open knowledge base (the unit does not close it).
    token : str or None
        The shared secret updates must be signed with (the user's token,
        :func:`apprentice.auth.load_or_create_token`); None refuses every update.
    window_s : float
        How far a signature's time may be from this process's clock, s.

    Attributes
    ----------
    refused : int
        Updates refused for their credentials so far.
    """

    def __init__(
        self,
        bus: Bus,
        kb: KnowledgeBase,
        name: str = "knowledge",
        *,
        token: str | None = None,
        window_s: float = 30.0,
    ) -> None:
        super().__init__(bus, name=name)
        self.kb = kb
        self._verifier = RequestVerifier(token, window_s) if token else None
        self.refused = 0

    async def on_start(self) -> None:
        self.advertise(QUERY_SERVICE, self.answer)
        self.advertise(UPDATE_SERVICE, self.apply)

    def apply(self, request: SparqlUpdate) -> SparqlAnswer:
        """Apply one signed update; a refused or invalid one is an answer of kind ``"error"``.

        The signature is checked first (nothing of an unauthenticated update is parsed), then
        the text passes the REST face's checks; the update runs in one transaction and the
        knowledge base's :attr:`~KnowledgeBase.changes` note it (the state publisher re-reads).
        """
        try:
            if self._verifier is None:
                raise AuthenticationError("this knowledge unit accepts no updates (no token)")
            self._verifier.verify(UPDATE_SERVICE, request.body(), request.signature())
        except AuthenticationError as exc:
            self.refused += 1
            log.warning("refused an update over the bus: %s", exc)
            return SparqlAnswer(kind="error", error=f"refused: {exc}")
        try:
            check_sparql(request.sparql, update=True)
            self.kb.backend.update(request.sparql, request.prefixes or None)
        except SparqlError as exc:
            return SparqlAnswer(kind="error", error=str(exc))
        self.kb.changes.note(tasks=None, workpieces=True)
        log.info("applied an authenticated update over the bus (%d bytes)", len(request.sparql))
        return SparqlAnswer(kind="json", results="{}")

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
    """A backend whose queries and updates go to the process that owns the knowledge base.

    Parameters
    ----------
    connect : sequence of str
        Zenoh endpoints of the system (``tcp/127.0.0.1:7447``).
    timeout : float
        How long to wait for the owner to appear, and for each answer, s.
    token : str or None
        The user's token: updates are signed with it. Without it they go unsigned, and the
        owner refuses them.

    Raises
    ------
    StoreUnavailable
        If no process serves the knowledge base within ``timeout``.
    """

    def __init__(
        self, connect: Sequence[str], *, timeout: float = 10.0, token: str | None = None
    ) -> None:
        from apprentice.zenoh_transport import BlockingClient

        self.location = f"the knowledge unit at {', '.join(connect)}"
        self.timeout = float(timeout)
        self._token = token
        try:
            self._client = BlockingClient(connect, f"kb-client-{id(self):x}", timeout)
        except Exception as exc:
            raise StoreUnavailable(f"{self.location} cannot be reached: {exc}") from exc
        try:
            self._client.wait_for_service(QUERY_SERVICE, self.timeout)
        except Exception as exc:
            self.close()
            raise StoreUnavailable(f"{self.location} did not answer: {exc}") from exc

    def _call(self, service: str, request: Message) -> SparqlAnswer:
        try:
            answer = self._client.call(service, request)
        except (ServiceError, TimeoutError) as exc:
            raise StoreUnavailable(f"{self.location}: {exc}") from exc
        if not isinstance(answer, SparqlAnswer):
            raise StoreUnavailable(f"{self.location}: unexpected answer {type(answer).__name__}")
        if answer.kind == "error":
            if answer.error.startswith("refused: "):
                raise StoreUnavailable(f"{self.location} {answer.error}")
            raise SparqlError(answer.error)
        return answer

    def query(self, sparql: str, prefixes: Prefixes = None, limits: Limits = None) -> Results:
        # the owning process applies its own limits
        answer = self._call(QUERY_SERVICE, SparqlQuery(sparql=sparql, prefixes=prefixes or {}))
        return answer.results if answer.kind == "ntriples" else json.loads(answer.results)

    def update(self, sparql: str, prefixes: Prefixes = None) -> None:
        request = SparqlUpdate(sparql=sparql, prefixes=prefixes or {})
        self._call(UPDATE_SERVICE, request.signed(self._token) if self._token else request)

    def close(self) -> None:
        self._client.close()
