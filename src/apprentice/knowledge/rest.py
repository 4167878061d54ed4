"""The REST face of the knowledge base (FastAPI), for other processes and machines of the cell.

Endpoints (all JSON unless said otherwise; the OpenAPI page is at ``/docs``):

==========================  =====================================================================
``GET  /health``            ``{"status": "ok", "store": location}``
``GET|POST /sparql``        SPARQL 1.1 Protocol query: ``?query=`` or a body of type
                            ``application/sparql-query`` (or a form field ``query``); SPARQL JSON
                            results, N-Triples for CONSTRUCT/DESCRIBE. The ``ap:``, ``rdfs:`` ...
                            prefixes are predeclared.
``POST /update``            SPARQL 1.1 update (``application/sparql-update`` or form ``update``)
``GET  /figurines``         the figurines with their parts, material and aliases
``GET  /tasks``             every task's :class:`~apprentice.messages.TaskParameters`
``GET|PUT|DELETE /tasks/{name}``  one task; PUT merges the fields set in the body
``GET  /learned[/{name}]``  learned tasks with their DMP+ model files
``POST /validate``          body TaskParameters (``?complete=false`` for partial ones):
                            a :class:`~apprentice.messages.ValidationReport`
``GET  /recommend``         ``?glue_type=point[&figurine=|&material=]``: recommendations
==========================  =====================================================================

Errors: 400 for an invalid SPARQL text or argument (the detail says why), 404 for an unknown
task, 503 when the store cannot be reached.
"""

from __future__ import annotations

import logging
from typing import Annotated, Any
from urllib.parse import parse_qs

from fastapi import Body, FastAPI, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse

from apprentice.knowledge.backends import SparqlError, StoreUnavailable
from apprentice.knowledge.recommend import recommend
from apprentice.knowledge.store import KnowledgeBase, LearnedTask
from apprentice.knowledge.validation import Validator
from apprentice.messages import GlueType, Recommendation, TaskParameters, ValidationReport

__all__ = ["create_app"]

log = logging.getLogger(__name__)

SPARQL_JSON = "application/sparql-results+json"


def create_app(kb: KnowledgeBase, validator: Validator | None = None) -> FastAPI:
    """The FastAPI application serving ``kb``.

    Parameters
    ----------
    kb : KnowledgeBase
        The knowledge base to serve (the app does not close it).
    validator : Validator, optional
        Built from ``kb`` if not given.
    """
    validator = validator or Validator(kb)
    app = FastAPI(
        title="Apprentice knowledge base",
        description="The gluing ontology, task parameters, validation and recommendation.",
        version="1.0.0",
    )

    @app.exception_handler(SparqlError)
    async def _sparql_error(request: Request, exc: SparqlError) -> JSONResponse:
        return JSONResponse(status_code=400, content={"detail": str(exc)})

    @app.exception_handler(StoreUnavailable)
    async def _unavailable(request: Request, exc: StoreUnavailable) -> JSONResponse:
        log.error("store unavailable: %s", exc)
        return JSONResponse(status_code=503, content={"detail": str(exc)})

    @app.exception_handler(ValueError)
    async def _bad_value(request: Request, exc: ValueError) -> JSONResponse:
        return JSONResponse(status_code=400, content={"detail": str(exc)})

    @app.get("/health")
    def health() -> dict[str, str]:
        return {"status": "ok", "store": kb.location}

    async def _sparql_text(request: Request, name: str, media_type: str) -> str:
        if name in request.query_params:
            return request.query_params[name]
        content_type = request.headers.get("content-type", "")
        if request.method == "POST":
            body = (await request.body()).decode()
            if content_type.startswith(media_type):
                return body
            if content_type.startswith("application/x-www-form-urlencoded"):
                # parsed here: the protocol's form encoding needs no multipart library
                values = parse_qs(body).get(name)
                if values:
                    return values[0]
        raise HTTPException(
            status_code=400,
            detail=f"give the SPARQL text as ?{name}=, a {media_type} body or a form field "
            f"{name!r} (application/x-www-form-urlencoded)",
        )

    @app.api_route("/sparql", methods=["GET", "POST"])
    async def sparql(request: Request) -> Response:
        """Run a SPARQL query (SPARQL 1.1 Protocol)."""
        text = await _sparql_text(request, "query", "application/sparql-query")
        result = await run_in_threadpool(kb.query, text)
        if isinstance(result, str):
            return Response(content=result, media_type="application/n-triples")
        return JSONResponse(content=result, media_type=SPARQL_JSON)

    @app.post("/update", status_code=204)
    async def update(request: Request) -> Response:
        """Run a SPARQL update, atomically."""
        text = await _sparql_text(request, "update", "application/sparql-update")
        await run_in_threadpool(kb.update, text)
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

    @app.put("/tasks/{name}")
    def put_task(name: str, parameters: Annotated[TaskParameters, Body()]) -> TaskParameters:
        """Create the task or update the parameters the body sets (others are kept)."""
        kb.set_task_parameters(name, parameters)
        return get_task(name)

    @app.delete("/tasks/{name}", status_code=204)
    def delete_task(name: str) -> Response:
        if kb.get_task_parameters(name) is None:
            raise HTTPException(status_code=404, detail=f"no task {name!r}")
        kb.delete_task(name)
        return Response(status_code=204)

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
        parameters: Annotated[TaskParameters, Body()], complete: bool = True
    ) -> ValidationReport:
        """Validate task parameters against the SHACL shapes; violations come with sentences."""
        return validator.validate(parameters, complete=complete)

    @app.get("/recommend")
    def get_recommendation(
        glue_type: Annotated[GlueType, Query()],
        figurine: str | None = None,
        material: str | None = None,
    ) -> list[Recommendation]:
        """Recommended speed (and point spacing) for a glue type, workpiece or material."""
        return recommend(kb, glue_type, figurine=figurine, material=material)

    return app
