"""Where the knowledge base's triples live: an embedded pyoxigraph store or a SPARQL endpoint.

Both backends speak plain SPARQL 1.1 and answer queries in the W3C result formats (SPARQL JSON
results for SELECT and ASK, N-Triples for CONSTRUCT and DESCRIBE), so the
:class:`~apprentice.knowledge.store.KnowledgeBase` above them, and the REST face above that, do not
care which one they talk to.
"""

from __future__ import annotations

import json
import logging
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import pyoxigraph as ox

__all__ = ["Backend", "LocalBackend", "RemoteBackend", "SparqlError", "StoreUnavailable"]

log = logging.getLogger(__name__)


class SparqlError(ValueError):
    """A SPARQL query or update was rejected (syntax error, bad IRI ...); the message says why."""


class StoreUnavailable(RuntimeError):
    """The store could not be opened or reached (locked by another process, server down ...)."""


class Backend(ABC):
    """A SPARQL 1.1 dataset: query, update, close."""

    #: human-readable description of where the data is ("/path/to/kb", "http://host/query")
    location: str

    @abstractmethod
    def query(self, sparql: str, prefixes: dict[str, str] | None = None) -> dict[str, Any] | str:
        """Run a SPARQL query; ``prefixes`` (name -> IRI) are predeclared.

        Returns
        -------
        dict or str
            SPARQL JSON results (``{"head": ..., "results": ...}``, or ``{"head": ...,
            "boolean": b}``) for SELECT and ASK; N-Triples text for CONSTRUCT and DESCRIBE.

        Raises
        ------
        SparqlError
            If the query is invalid.
        """

    @abstractmethod
    def update(self, sparql: str, prefixes: dict[str, str] | None = None) -> None:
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
            self._store = ox.Store(str(path)) if path is not None else ox.Store()
        except OSError as exc:
            raise StoreUnavailable(f"cannot open the store at {self.location}: {exc}") from exc

    def query(self, sparql: str, prefixes: dict[str, str] | None = None) -> dict[str, Any] | str:
        try:
            result = self._store.query(sparql, prefixes=prefixes)
            if isinstance(result, ox.QueryTriples):
                return _serialized(result, ox.RdfFormat.N_TRIPLES).decode()
            return json.loads(_serialized(result, ox.QueryResultsFormat.JSON))
        except SyntaxError as exc:
            raise SparqlError(f"invalid SPARQL query: {exc}") from exc
        except (OSError, RuntimeError) as exc:
            raise SparqlError(f"query failed: {exc}") from exc

    def update(self, sparql: str, prefixes: dict[str, str] | None = None) -> None:
        try:
            self._store.update(sparql, prefixes=prefixes)
        except SyntaxError as exc:
            raise SparqlError(f"invalid SPARQL update: {exc}") from exc
        except (OSError, RuntimeError) as exc:
            raise SparqlError(f"update failed: {exc}") from exc

    def close(self) -> None:
        # flush() writes the memtables out; dropping the object releases the RocksDB lock.
        if getattr(self, "_store", None) is not None:
            if self.location != ":memory:":
                self._store.flush()
            del self._store  # the lock goes with the last reference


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
        The update endpoint. By default, ``query_url`` with a trailing ``/query`` replaced by
        ``/update``, or ``query_url`` itself (the protocol allows one URL for both).
    timeout : float
        Seconds to wait for an answer.
    """

    def __init__(self, query_url: str, update_url: str | None = None, *, timeout: float = 10.0):
        import httpx  # imported here: only the remote mode needs an HTTP client

        if not query_url.startswith(("http://", "https://")):
            raise ValueError(f"query_url must be an http(s) URL, got {query_url!r}")
        if update_url is None:
            update_url = (
                query_url[: -len("query")] + "update" if query_url.endswith("/query") else query_url
            )
        self.location = query_url
        self.query_url = query_url
        self.update_url = update_url
        self._httpx = httpx
        self._client = httpx.Client(timeout=timeout)

    def query(self, sparql: str, prefixes: dict[str, str] | None = None) -> dict[str, Any] | str:
        response = self._post(
            self.query_url,
            _prologue(prefixes) + sparql,
            "application/sparql-query",
            "application/sparql-results+json, application/n-triples;q=0.9",
        )
        if "json" in response.headers.get("content-type", ""):
            return response.json()
        return response.text

    def update(self, sparql: str, prefixes: dict[str, str] | None = None) -> None:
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
        if response.status_code == 400:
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
