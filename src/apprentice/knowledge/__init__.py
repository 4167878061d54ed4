"""The knowledge base of the apprentice: ontology, persistent RDF store, validation, recommendation.

* :class:`KnowledgeBase` -- the gluing ontology (``ontology.ttl``) in a pyoxigraph store on disk
  (or a remote SPARQL 1.1 endpoint), with learned tasks and task parameters.
* :class:`Validator` -- checks a task's parameters against the SHACL shapes (``shapes.ttl``) and
  turns each violation into a :class:`~apprentice.messages.Violation` the NLG can say.
* :func:`recommend` -- recommended process values, as SPARQL over the ontology.
* :class:`StatePublisher` -- a bus unit publishing every task's parameters once a second.
* :func:`create_app` (in :mod:`apprentice.knowledge.rest`) -- the REST face (FastAPI).

See ``docs/knowledge.md``.
"""

from apprentice.knowledge.backends import SparqlError, StoreClosed, StoreUnavailable
from apprentice.knowledge.store import (
    KnowledgeBase,
    LearnedTask,
    default_home,
    default_store_path,
)

__all__ = [
    "KnowledgeBase",
    "LearnedTask",
    "SparqlError",
    "StoreClosed",
    "StoreUnavailable",
    "default_home",
    "default_store_path",
]
