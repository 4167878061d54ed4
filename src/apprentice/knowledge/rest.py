"""The REST face of the knowledge base (FastAPI), for other processes and machines of the cell.

Endpoints (all JSON unless said otherwise; the OpenAPI page is at ``/docs``); those marked *token*
are writes and need ``Authorization: Bearer TOKEN`` (:mod:`apprentice.auth`):

================================  ==================================================================
``GET  /health``                  ``{"status": "ok", "store": location}`` (answered on the event
                                  loop, whatever queries are running)
``GET|POST /sparql``              SPARQL 1.1 Protocol query: ``?query=`` or a body of type
                                  ``application/sparql-query`` (or a form field ``query``); SPARQL
                                  JSON results, N-Triples for CONSTRUCT/DESCRIBE. The ``ap:``,
                                  ``rdfs:`` ... prefixes are predeclared.
``POST /update``                  *token*; a SPARQL 1.1 update, only as an
                                  ``application/sparql-update`` body; refused (422) if it leaves a
                                  task the SHACL shapes reject
``GET  /figurines``               the figurines with their parts, material and aliases
``GET  /tasks``                   every task's :class:`~apprentice.messages.TaskParameters`
``GET|PUT|DELETE /tasks/{name}``  one task; PUT (*token*) merges the fields set in the body, after
                                  validating the result (422 with the violations' sentences)
``GET  /learned[/{name}]``        learned tasks with their DMP+ model files
``POST /validate``                body TaskParameters (``?complete=false`` for partial ones): a
                                  :class:`~apprentice.messages.ValidationReport`
``GET  /recommend``               ``?glue_type=point[&figurine=|&material=]``: recommendations
================================  ==================================================================

Defences (issue 18): the ``Host`` header must name an allowed host (DNS rebinding) and an
``Origin`` header, if any, must be the server's own or an allowed one (a web page of another
site); SPARQL texts are size-, depth- and operator-limited and may not use ``SERVICE`` or
``LOAD`` (:mod:`apprentice.knowledge.guard`); queries run in a few worker threads of their own
(64 MiB stacks), each stopped after :attr:`QueryLimits.seconds`; when every worker is busy a
request is answered 503 at once.

Errors: 400 for an invalid SPARQL text or argument (the detail says why), 401 for a write without
the token, 403 for a foreign host or origin, 404 for an unknown task, 413 for a body too large,
415 for an update that is not ``application/sparql-update``, 422 for a write the shapes refuse,
503 when the store cannot be reached or every worker is busy.
"""

from __future__ import annotations

import asyncio
import logging
import queue
import threading
from collections.abc import Callable, Iterable
from contextlib import asynccontextmanager
from typing import Annotated, Any, TypeVar
from urllib.parse import parse_qs, urlsplit

from fastapi import Body, Depends, FastAPI, HTTPException, Query, Request, Response
from fastapi.responses import JSONResponse
from pydantic import ConfigDict

from apprentice.auth import token_matches
from apprentice.knowledge.backends import LocalBackend, QueryLimits, SparqlError, StoreUnavailable
from apprentice.knowledge.guard import (
    MAX_QUERY_BYTES,
    MAX_UPDATE_BYTES,
    SparqlRefused,
    check_sparql,
)
from apprentice.knowledge.recommend import recommend
from apprentice.knowledge.store import KnowledgeBase, LearnedTask
from apprentice.knowledge.validation import Validator
from apprentice.messages import GlueType, Recommendation, TaskParameters, ValidationReport

__all__ = ["LOOPBACK_HOSTS", "Busy", "create_app"]

log = logging.getLogger(__name__)

SPARQL_JSON = "application/sparql-results+json"

#: the names under which a server on this machine is reached without a DNS look-up
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")

#: worker threads running SPARQL, and requests allowed to wait for one
WORKERS, BACKLOG = 2, 8
#: stack of a worker thread: Oxigraph's parser recurses once per nesting level
WORKER_STACK_BYTES = 64 * 1024 * 1024

T = TypeVar("T")


class StrictTaskParameters(TaskParameters):
    """TaskParameters as a request body: numbers must be JSON numbers (``true`` is not 1.0)."""

    model_config = ConfigDict(strict=True)


class Busy(RuntimeError):
    """Every SPARQL worker is busy and the backlog is full."""


class _Workers:
    """A few daemon threads with large stacks that run store work off the event loop.

    Daemon threads, so a query that cannot be stopped never keeps the process from exiting on
    SIGTERM; a bounded backlog, so a flood of slow queries is answered 503 rather than queued.
    """

    def __init__(self, n: int = WORKERS, backlog: int = BACKLOG) -> None:
        self._jobs: queue.Queue = queue.Queue(maxsize=backlog)
        self._n = n
        self._threads: list[threading.Thread] = []

    def start(self) -> None:
        old = threading.stack_size(WORKER_STACK_BYTES)
        try:
            for k in range(self._n):
                thread = threading.Thread(target=self._loop, name=f"sparql-{k}", daemon=True)
                thread.start()
                self._threads.append(thread)
        finally:
            threading.stack_size(old)

    def stop(self) -> None:
        for _ in self._threads:
            try:
                self._jobs.put_nowait(None)
            except queue.Full:
                break  # they are daemons: the process exits without them

    async def run(self, fn: Callable[[], T], timeout: float) -> T:
        """``fn()`` in a worker; raises :class:`Busy` at once if the backlog is full."""
        loop = asyncio.get_running_loop()
        future: asyncio.Future = loop.create_future()
        try:
            self._jobs.put_nowait((fn, future, loop))
        except queue.Full:
            raise Busy("every SPARQL worker is busy; try again in a moment") from None
        try:
            return await asyncio.wait_for(asyncio.shield(future), timeout)
        except TimeoutError:
            raise Busy(f"no answer within {timeout:g} s; the knowledge base is busy") from None

    def _loop(self) -> None:
        while (job := self._jobs.get()) is not None:
            fn, future, loop = job
            try:
                result, error = fn(), None
            except BaseException as exc:  # handed to the request, which answers with it
                result, error = None, exc
            loop.call_soon_threadsafe(_settle, future, result, error)


def _settle(future: asyncio.Future, result: Any, error: BaseException | None) -> None:
    if future.done():  # the request gave up waiting
        return
    if error is not None:
        future.set_exception(error)
    else:
        future.set_result(result)


def create_app(
    kb: KnowledgeBase,
    validator: Validator | None = None,
    *,
    token: str | None = None,
    allowed_hosts: Iterable[str] = LOOPBACK_HOSTS,
    allowed_origins: Iterable[str] = (),
    limits: QueryLimits | None = None,
) -> FastAPI:
    """The FastAPI application serving ``kb``.

    Parameters
    ----------
    kb : KnowledgeBase
        The knowledge base to serve (the app does not close it).
    validator : Validator, optional
        Built from ``kb`` if not given.
    token : str, optional
        The token writes must carry (:func:`apprentice.auth.load_or_create_token`); without one
        the server is read-only and every write is answered 401.
    allowed_hosts : iterable of str
        Host names the ``Host`` header may carry (any port); loopback names by default.
    allowed_origins : iterable of str
        Origins (``http://host:port``) besides the server's own whose pages may call it.
    limits : QueryLimits, optional
        Bounds of one query (default: 10 s, 100,000 results).
    """
    validator = validator or Validator(kb)
    limits = limits or QueryLimits()
    hosts = {h.lower().strip("[]") for h in allowed_hosts}
    origins = {o.rstrip("/").lower() for o in allowed_origins}
    workers = _Workers()
    write_lock = threading.Lock()  # one write at a time: the dry run and the write see one store

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        workers.start()
        yield
        workers.stop()

    app = FastAPI(
        title="Apprentice knowledge base",
        description="The gluing ontology, task parameters, validation and recommendation.",
        version="1.0.0",
        lifespan=lifespan,
    )

    @app.middleware("http")
    async def _host_and_origin(request: Request, call_next):
        refusal = _refuse_host_or_origin(request, hosts, origins)
        if refusal is not None:
            log.warning("refused %s %s: %s", request.method, request.url.path, refusal)
            return JSONResponse(status_code=403, content={"detail": refusal})
        length = request.headers.get("content-length")
        if length is not None and (not length.isdigit() or int(length) > MAX_UPDATE_BYTES):
            return JSONResponse(status_code=413, content={"detail": "the body is too large"})
        return await call_next(request)

    @app.exception_handler(SparqlRefused)
    async def _refused(request: Request, exc: SparqlRefused) -> JSONResponse:
        return JSONResponse(status_code=exc.status, content={"detail": str(exc)})

    @app.exception_handler(SparqlError)
    async def _sparql_error(request: Request, exc: SparqlError) -> JSONResponse:
        return JSONResponse(status_code=400, content={"detail": str(exc)})

    @app.exception_handler(StoreUnavailable)
    async def _unavailable(request: Request, exc: StoreUnavailable) -> JSONResponse:
        log.error("store unavailable: %s", exc)
        return JSONResponse(status_code=503, content={"detail": str(exc)})

    @app.exception_handler(Busy)
    async def _busy(request: Request, exc: Busy) -> JSONResponse:
        return JSONResponse(status_code=503, content={"detail": str(exc)}, headers=_RETRY)

    @app.exception_handler(ValueError)
    async def _bad_value(request: Request, exc: ValueError) -> JSONResponse:
        return JSONResponse(status_code=400, content={"detail": str(exc)})

    def authorised(request: Request) -> None:
        """Dependency of every write: the token, or 401."""
        if token is None or not token_matches(request.headers.get("authorization"), token):
            raise HTTPException(
                status_code=401,
                detail="a write needs the header 'Authorization: Bearer TOKEN' with the token "
                "of the user who started the server ($APPRENTICE_HOME/token)",
                headers={"WWW-Authenticate": "Bearer"},
            )

    write = [Depends(authorised)]

    def refuse_invalid(parameters: TaskParameters) -> None:
        report = validator.validate(parameters, complete=False)
        if not report.ok:
            raise HTTPException(status_code=422, detail=[v.text for v in report.violations])

    @app.get("/health")
    async def health() -> dict[str, str]:
        return {"status": "ok", "store": kb.location}

    @app.api_route("/sparql", methods=["GET", "POST"])
    async def sparql(request: Request) -> Response:
        """Run a SPARQL query (SPARQL 1.1 Protocol)."""
        text = await _query_text(request)
        check_sparql(text)
        result = await workers.run(lambda: kb.query(text, limits), limits.seconds + 5)
        if isinstance(result, str):
            return Response(content=result, media_type="application/n-triples")
        return JSONResponse(content=result, media_type=SPARQL_JSON)

    @app.post("/update", status_code=204, dependencies=write)
    async def update(request: Request) -> Response:
        """Run a SPARQL update, atomically, if the tasks it leaves pass the SHACL shapes."""
        media = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if media != "application/sparql-update":
            raise HTTPException(
                status_code=415,
                detail="send the update as a body of type application/sparql-update",
            )
        text = await _body_text(request, MAX_UPDATE_BYTES)
        check_sparql(text, update=True)

        def checked_update() -> None:
            with write_lock:
                scratch = _scratch_copy(kb)
                try:
                    scratch.update(text)
                    new = validator.newly_invalid(scratch)
                finally:
                    scratch.close()
                if new:
                    sentences = [v.text for r in new.values() for v in r.violations]
                    raise HTTPException(status_code=422, detail=sentences)
                kb.update(text)

        await workers.run(checked_update, limits.seconds + 5)
        return Response(status_code=204)

    @app.put("/tasks/{name}", dependencies=write)
    def put_task(name: str, parameters: Annotated[StrictTaskParameters, Body()]) -> TaskParameters:
        """Create the task or update the parameters the body sets (others are kept), after
        validating the result against the SHACL shapes."""
        given = TaskParameters(**parameters.model_dump())
        with write_lock:
            stored = kb.get_task_parameters(name)
            refuse_invalid(stored.merged(given) if stored else given)
            kb.set_task_parameters(name, given)
            return kb.get_task_parameters(name) or given

    @app.delete("/tasks/{name}", status_code=204, dependencies=write)
    def delete_task(name: str) -> Response:
        with write_lock:
            if kb.get_task_parameters(name) is None:
                raise HTTPException(status_code=404, detail=f"no task {name!r}")
            kb.delete_task(name)
        return Response(status_code=204)

    @app.get("/figurines")
    def figurines() -> list[dict[str, Any]]:
        return kb.figurines()

    @app.get("/tasks")
    def tasks() -> list[TaskParameters]:
        return kb.all_task_parameters()

    @app.get("/tasks/{name}")
    def get_task(name: str) -> TaskParameters:
        found = kb.get_task_parameters(name)
        if found is None:
            raise HTTPException(status_code=404, detail=f"no task {name!r}")
        return found

    @app.get("/learned")
    def learned() -> list[LearnedTask]:
        return kb.learned_tasks()

    @app.get("/learned/{name}")
    def learned_one(name: str) -> LearnedTask:
        found = kb.get_learned_task(name)
        if found is None:
            raise HTTPException(status_code=404, detail=f"no learned task {name!r}")
        return found

    @app.post("/validate")
    def validate(
        parameters: Annotated[StrictTaskParameters, Body()], complete: bool = True
    ) -> ValidationReport:
        """Validate task parameters against the SHACL shapes; violations come with sentences."""
        return validator.validate(TaskParameters(**parameters.model_dump()), complete=complete)

    @app.get("/recommend")
    def get_recommendation(
        glue_type: Annotated[GlueType, Query()],
        figurine: str | None = None,
        material: str | None = None,
    ) -> list[Recommendation]:
        """Recommended speed (and point spacing) for a glue type, workpiece or material."""
        return recommend(kb, glue_type, figurine=figurine, material=material)

    return app


_RETRY = {"Retry-After": "5"}


def _refuse_host_or_origin(request: Request, hosts: set[str], origins: set[str]) -> str | None:
    """Why the request's ``Host`` or ``Origin`` is refused, or None if both are fine."""
    host_header = request.headers.get("host", "")
    host = urlsplit(f"//{host_header}").hostname or ""
    if host not in hosts:
        return f"host {host_header!r} is not served here (DNS rebinding?)"
    origin = request.headers.get("origin")
    if origin is None:
        return None
    own = {f"http://{host_header}".lower(), f"https://{host_header}".lower()}
    if origin.rstrip("/").lower() in own | origins:
        return None
    return f"origin {origin!r} may not use this server (a page of another site?)"


async def _body_text(request: Request, limit: int) -> str:
    """The request body as UTF-8 text, at most ``limit`` bytes (413 past that)."""
    body = bytearray()
    async for chunk in request.stream():
        body += chunk
        if len(body) > limit:
            raise SparqlRefused(f"the body is over {limit} bytes", 413)
    try:
        return body.decode()
    except UnicodeDecodeError:
        raise SparqlRefused("the body is not UTF-8 text") from None


async def _query_text(request: Request) -> str:
    """The query of a SPARQL 1.1 Protocol query request (parameter, body or form)."""
    if "query" in request.query_params:
        return request.query_params["query"]
    media = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if request.method == "POST":
        body = await _body_text(request, MAX_QUERY_BYTES)
        if media == "application/sparql-query":
            return body
        if media == "application/x-www-form-urlencoded":
            # parsed here: the protocol's form encoding needs no multipart library
            values = parse_qs(body).get("query")
            if values:
                return values[0]
    raise HTTPException(
        status_code=400,
        detail="give the SPARQL query as ?query=, an application/sparql-query body or a form "
        "field 'query' (application/x-www-form-urlencoded)",
    )


def _scratch_copy(kb: KnowledgeBase) -> KnowledgeBase:
    """An in-memory copy of ``kb``'s default graph, to try an update on."""
    scratch = LocalBackend(None)
    triples = kb.query("CONSTRUCT WHERE { ?s ?p ?o }")
    assert isinstance(triples, str)  # a CONSTRUCT query answers N-Triples
    scratch.update("INSERT DATA {\n" + triples + "}")
    return KnowledgeBase(scratch)
