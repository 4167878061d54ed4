"""Where the knowledge base's triples live: an embedded pyoxigraph store or a SPARQL endpoint.

Both backends speak plain SPARQL 1.1 and answer queries in the W3C result formats (SPARQL JSON
results for SELECT and ASK, N-Triples for CONSTRUCT and DESCRIBE), so the
:class:`~apprentice.knowledge.store.KnowledgeBase` above them, and the REST face above that, do not
care which one they talk to.
"""

from __future__ import annotations

import json
import logging
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyoxigraph as ox

from apprentice.errors import UserError

__all__ = [
    "Backend",
    "Limits",
    "LocalBackend",
    "Prefixes",
    "QueryLimitExceeded",
    "QueryLimits",
    "RemoteBackend",
    "Results",
    "SparqlError",
    "StoreClosed",
    "StoreUnavailable",
]

log = logging.getLogger(__name__)


class SparqlError(ValueError):
    """A SPARQL query or update was rejected (syntax error, bad IRI ...); the message says why."""


class StoreUnavailable(UserError, RuntimeError):
    """The store could not be opened or reached (locked by another process, server down ...)."""


class StoreClosed(StoreUnavailable):
    """The knowledge base was closed and is used again (a thread that outlived its owner)."""


class QueryLimitExceeded(SparqlError):
    """A query was stopped because it ran too long or returned too many results."""


@dataclass(frozen=True)
class QueryLimits:
    """Bounds on one query's work, for queries from outside (the REST face).

    Attributes
    ----------
    seconds : float
        Wall-clock time the query may take to produce its results.
    rows : int
        Most solutions (SELECT) or triples (CONSTRUCT, DESCRIBE) returned.
    """

    seconds: float = 10.0
    rows: int = 100_000


#: prefixes predeclared in a query or update: name -> IRI
Prefixes = dict[str, str] | None
#: bounds on a query, or None for none
Limits = QueryLimits | None
#: a query's answer: SPARQL JSON results (SELECT, ASK) or N-Triples text (CONSTRUCT, DESCRIBE)
Results = dict[str, Any] | str


class Backend(ABC):
    """A SPARQL 1.1 dataset: query, update, close."""

    #: human-readable description of where the data is ("/path/to/kb", "http://host/query")
    location: str

    @abstractmethod
    def query(self, sparql: str, prefixes: Prefixes = None, limits: Limits = None) -> Results:
        """Run a SPARQL query; ``prefixes`` (name -> IRI) are predeclared.

        ``limits``, if given, bounds the query's time and result size.

        Returns
        -------
        dict or str
            SPARQL JSON results (``{"head": ..., "results": ...}``, or ``{"head": ...,
            "boolean": b}``) for SELECT and ASK; N-Triples text for CONSTRUCT and DESCRIBE.

        Raises
        ------
        SparqlError
            If the query is invalid.
        QueryLimitExceeded
            If it exceeds ``limits``.
        """

    @abstractmethod
    def update(self, sparql: str, prefixes: Prefixes = None) -> None:
        """Run a SPARQL update, atomically: all of it is applied or none of it.

        Raises
        ------
        SparqlError
            If the update is invalid.
        """

    def close(self) -> None:  # noqa: B027  (optional hook)
        """Release the store (a no-op where there is nothing to release)."""


class LocalBackend(Backend):
    """An embedded Oxigraph store (RocksDB on disk, or in memory).

    Parameters
    ----------
    path : path-like or None
        Directory of the store, created if missing; ``None`` keeps the data in memory only.

    Notes
    -----
    Every SPARQL update runs in one RocksDB transaction, and RocksDB's write-ahead log makes a
    committed transaction durable and an interrupted one invisible, so a process killed in the
    middle of an update leaves the store as it was before that update. Only one process may open
    a store directory read-write at a time (RocksDB's lock); other processes go through the REST
    face or an ``oxigraph serve`` endpoint.

    Raises
    ------
    StoreUnavailable
        If the directory cannot be opened (locked by another process, not a store).
    """

    def __init__(self, path: str | Path | None = None) -> None:
        self.location = str(path) if path is not None else ":memory:"
        try:
            self._store: ox.Store | None = ox.Store(str(path)) if path is not None else ox.Store()
        except OSError as exc:
            raise StoreUnavailable(f"cannot open the store at {self.location}: {exc}") from exc

    def _open_store(self) -> ox.Store:
        """The store, or :class:`StoreClosed` once :meth:`close` has released it."""
        store = self._store
        if store is None:
            raise StoreClosed(f"the knowledge base is closed ({self.location})")
        return store

    def query(self, sparql: str, prefixes: Prefixes = None, limits: Limits = None) -> Results:
        """See :meth:`Backend.query`.

        With ``limits``, results are taken one at a time (Oxigraph evaluates lazily) and the query
        is dropped, which stops it, when the time or the row count is exceeded. A query that
        spends its time before its first result (a sort or a count over a huge join) is only
        stopped at that first result.
        """
        store = self._open_store()
        try:
            result = store.query(sparql, prefixes=prefixes)
            if limits is not None and not isinstance(result, ox.QueryBoolean):
                return _bounded(result, limits)
            if isinstance(result, ox.QueryTriples):
                return _serialized(result, ox.RdfFormat.N_TRIPLES).decode()
            return json.loads(_serialized(result, ox.QueryResultsFormat.JSON))
        except SyntaxError as exc:
            raise SparqlError(f"invalid SPARQL query: {exc}") from exc
        except (OSError, RuntimeError) as exc:
            raise SparqlError(f"query failed: {exc}") from exc

    def update(self, sparql: str, prefixes: Prefixes = None) -> None:
        store = self._open_store()
        try:
            store.update(sparql, prefixes=prefixes)
        except SyntaxError as exc:
            raise SparqlError(f"invalid SPARQL update: {exc}") from exc
        except (OSError, RuntimeError) as exc:
            raise SparqlError(f"update failed: {exc}") from exc

    def close(self) -> None:
        # flush() writes the memtables out; dropping the object releases the RocksDB lock (a
        # query running in another thread holds its own reference until it ends).
        store, self._store = self._store, None
        if store is not None and self.location != ":memory:":
            store.flush()


def _serialized(result: Any, format: Any) -> bytes:
    """The bytes of a pyoxigraph query result (``serialize`` returns None only into a file)."""
    data = result.serialize(format=format)
    if data is None:
        raise SparqlError("the store returned no serialisation of the result")
    return bytes(data)


class RemoteBackend(Backend):
    """A SPARQL 1.1 Protocol endpoint over HTTP (e.g. ``oxigraph serve``, Fuseki, GraphDB).

    Parameters
    ----------
    query_url : str
        The query endpoint (``http://host:7878/query`` for Oxigraph).
    update_url : str, optional
        The update endpoint. By default, ``query_url`` with a trailing ``/query`` (Oxigraph) or
        ``/sparql`` (``apprentice kb serve``) replaced by ``/update``, or ``query_url`` itself
        (the protocol allows one URL for both).
    timeout : float
        Seconds to wait for an answer.
    token : str, optional
        Sent as ``Authorization: Bearer TOKEN`` with every request: the REST face of
        ``apprentice kb serve`` accepts writes only with the user's token
        (:func:`apprentice.auth.load_or_create_token`).
    """

    def __init__(
        self,
        query_url: str,
        update_url: str | None = None,
        *,
        timeout: float = 10.0,
        token: str | None = None,
    ):
        import httpx  # imported here: only the remote mode needs an HTTP client

        from apprentice.auth import auth_header

        if not query_url.startswith(("http://", "https://")):
            raise ValueError(f"query_url must be an http(s) URL, got {query_url!r}")
        if update_url is None:
            base, _, last = query_url.rpartition("/")
            update_url = base + "/update" if last in ("query", "sparql") else query_url
        self.location = query_url
        self.query_url = query_url
        self.update_url = update_url
        self._httpx = httpx
        self._client = httpx.Client(
            timeout=timeout, headers=auth_header(token) if token is not None else None
        )

    def query(self, sparql: str, prefixes: Prefixes = None, limits: Limits = None) -> Results:
        # ``limits`` is left to the server
        response = self._post(
            self.query_url,
            _prologue(prefixes) + sparql,
            "application/sparql-query",
            "application/sparql-results+json, application/n-triples;q=0.9",
        )
        if "json" in response.headers.get("content-type", ""):
            return response.json()
        return response.text

    def update(self, sparql: str, prefixes: Prefixes = None) -> None:
        self._post(
            self.update_url, _prologue(prefixes) + sparql, "application/sparql-update", "*/*"
        )

    def _post(self, url: str, body: str, content_type: str, accept: str):
        try:
            response = self._client.post(
                url,
                content=body.encode(),
                headers={"Content-Type": content_type, "Accept": accept},
            )
        except self._httpx.HTTPError as exc:
            raise StoreUnavailable(f"SPARQL endpoint {url} unreachable: {exc}") from exc
        if response.status_code in (400, 413, 422):
            raise SparqlError(f"{url} rejected the request: {response.text.strip()}")
        if response.status_code >= 300:
            raise StoreUnavailable(
                f"{url} answered {response.status_code}: {response.text.strip()}"
            )
        return response

    def close(self) -> None:
        self._client.close()


def _prologue(prefixes: dict[str, str] | None) -> str:
    """PREFIX declarations on one line, so that error line numbers still match the caller's text."""
    return "".join(f"PREFIX {p}: <{iri}> " for p, iri in (prefixes or {}).items())


def _bounded(result: ox.QuerySolutions | ox.QueryTriples, limits: QueryLimits) -> dict | str:
    """Take the results of a lazy query within ``limits``; SPARQL JSON or N-Triples text."""
    deadline = time.monotonic() + limits.seconds
    taken = []
    for k, item in enumerate(result):
        if k >= limits.rows:
            raise QueryLimitExceeded(
                f"the query returns more than {limits.rows} results; narrow it or add a LIMIT"
            )
        if k % 256 == 0 and time.monotonic() > deadline:
            raise QueryLimitExceeded(
                f"the query ran longer than {limits.seconds:g} s and was stopped; narrow it"
            )
        taken.append(item)
    if time.monotonic() > deadline:
        raise QueryLimitExceeded(
            f"the query ran longer than {limits.seconds:g} s and was stopped; narrow it"
        )
    if isinstance(result, ox.QueryTriples):
        return bytes(ox.serialize(taken, format=ox.RdfFormat.N_TRIPLES) or b"").decode()
    names = [v.value for v in result.variables]
    bindings = [{name: _json_term(s[name]) for name in names if s[name] is not None} for s in taken]
    return {"head": {"vars": names}, "results": {"bindings": bindings}}


def _json_term(t: Any) -> dict[str, Any]:
    """An RDF term in the SPARQL 1.1 JSON results format."""
    if isinstance(t, ox.NamedNode):
        return {"type": "uri", "value": t.value}
    if isinstance(t, ox.BlankNode):
        return {"type": "bnode", "value": t.value}
    if isinstance(t, ox.Literal):
        out: dict[str, Any] = {"type": "literal", "value": t.value}
        if t.language:
            out["xml:lang"] = t.language
        elif t.datatype.value != "http://www.w3.org/2001/XMLSchema#string":
            out["datatype"] = t.datatype.value
        return out
    return {  # an RDF-star quoted triple
        "type": "triple",
        "value": {k: _json_term(getattr(t, k)) for k in ("subject", "predicate", "object")},
    }
