"""The knowledge base: the gluing ontology in a persistent RDF store, behind a small Python API.

:class:`KnowledgeBase` opens (or creates) a store, loads the shipped ontology (``ontology.ttl``) the
first time, and offers what the other units need: learned tasks with their DMP+ model files, task
parameters, the figurines and their parts, the glue level, and raw SPARQL query and update for the
rest. Every write is **one** SPARQL update, hence one transaction: a task is stored completely or
not at all, even if the process is killed in the middle.

>>> kb = KnowledgeBase.in_memory()
>>> kb.resolve_figurine("the bear")
'figurine_one'
>>> kb.parts("figurine_one")
['body', 'head', 'outline']
>>> kb.set_task_parameters("demo", TaskParameters(figurine="figurine_one", part="head"))
>>> kb.get_task_parameters("demo").part
'head'
"""

from __future__ import annotations

import datetime as dt
import logging
import os
import re
from collections.abc import Iterable, Mapping
from decimal import Decimal
from importlib import resources
from pathlib import Path
from typing import Any

import pyoxigraph as ox

from apprentice.home import default_home
from apprentice.knowledge.backends import (
    Backend,
    LocalBackend,
    QueryLimits,
    RemoteBackend,
    SparqlError,
)
from apprentice.knowledge.changes import ChangeLog
from apprentice.messages import Message, TaskParameters

__all__ = [
    "AP",
    "ONTOLOGY_IRI",
    "PREFIXES",
    "KnowledgeBase",
    "LearnedTask",
    "default_home",
    "default_store_path",
    "rows",
]

log = logging.getLogger(__name__)

AP = "https://w3id.org/apprentice/gluing#"
ONTOLOGY_IRI = "https://w3id.org/apprentice/gluing"
XSD = "http://www.w3.org/2001/XMLSchema#"

#: prefixes predeclared in every query and update of :class:`KnowledgeBase`
PREFIXES = {
    "ap": AP,
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "owl": "http://www.w3.org/2002/07/owl#",
    "xsd": XSD,
    "skos": "http://www.w3.org/2004/02/skos/core#",
}

#: the single robot, tool and supply of the cell (individuals of the ontology)
ROBOT, TOOL, SUPPLY = f"{AP}iiwa14", f"{AP}glue_head", f"{AP}glue_cartridge"
GLUE_TYPES = {"continuous": f"{AP}Continuous", "point": f"{AP}Point"}

#: largest magnitude stored as ``xsd:decimal`` (Oxigraph's decimal holds about 1.7e20)
MAX_DECIMAL = 1e17

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]{0,127}$")


def default_store_path() -> Path:
    """Default store directory: ``$APPRENTICE_KB``, else ``default_home()/kb``."""
    if os.environ.get("APPRENTICE_KB"):
        return Path(os.environ["APPRENTICE_KB"]).expanduser()
    return default_home() / "kb"


def ontology_path() -> Path:
    """Path of the shipped ontology (``ontology.ttl``)."""
    return Path(str(resources.files("apprentice.knowledge") / "ontology.ttl"))


class LearnedTask(Message):
    """A task the robot has learned: its parameters and the DMP+ model that executes it.

    Attributes
    ----------
    name : str
        The task's name.
    model_path : str
        Path of the DMP+ model file (JSON from ``dmpplus.DMPPlus.save``).
    parameters : TaskParameters
        The task's process parameters (``parameters.task == name``).
    demonstration : str or None
        Path of the demonstration it was learned from.
    n_kernels : int or None
        Number of kernels of the model.
    adapted_from : str or None
        Name of the task whose skill this one was adapted from (partial re-teaching).
    learned_at : str or None
        ISO 8601 time it was stored.
    """

    name: str
    model_path: str
    parameters: TaskParameters
    demonstration: str | None = None
    n_kernels: int | None = None
    adapted_from: str | None = None
    learned_at: str | None = None


# --------------------------------------------------------------------------- term helpers


def iri(local: str) -> str:
    """The full IRI of ``ap:local``."""
    return AP + local


def local_name(full: str) -> str:
    """``ap:figurine_one`` -> ``"figurine_one"`` (other IRIs are returned unchanged)."""
    return full[len(AP) :] if full.startswith(AP) else full


def term(value: Any) -> str:
    """A Python value as a SPARQL term: str -> string literal, bool, int, float -> typed literal.

    Floats become ``xsd:decimal`` (the ontology's numeric type), written without an exponent;
    one beyond :data:`MAX_DECIMAL` in magnitude is refused (Oxigraph could not compare it).
    """
    if isinstance(value, bool):
        return str(ox.Literal(str(value).lower(), datatype=ox.NamedNode(XSD + "boolean")))
    if isinstance(value, int):
        return str(ox.Literal(str(value), datatype=ox.NamedNode(XSD + "integer")))
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"cannot store the non-finite number {value!r}")
        if abs(value) > MAX_DECIMAL:
            raise ValueError(f"cannot store {value!r}: numbers beyond {MAX_DECIMAL:g} are refused")
        text = format(Decimal(repr(value)), "f")
        return str(ox.Literal(text, datatype=ox.NamedNode(XSD + "decimal")))
    if isinstance(value, str):
        return str(ox.Literal(value))
    raise TypeError(f"no SPARQL term for {type(value).__name__} {value!r}")


def node(full_iri: str) -> str:
    """An IRI as a SPARQL term ``<...>`` (checked by pyoxigraph, so it cannot inject syntax)."""
    return str(ox.NamedNode(full_iri))


def check_name(value: str, argument: str) -> str:
    """Return ``value`` if it is a valid identifier for an individual, else raise ValueError."""
    if not isinstance(value, str) or not _NAME.match(value):
        raise ValueError(
            f"{argument} must start with a letter and contain only letters, digits, '_', '.', '-'"
            f" (at most 128 characters); got {value!r}"
        )
    return value


def _python(binding: dict[str, str]) -> Any:
    kind, value = binding["type"], binding["value"]
    if kind == "uri":
        return value
    if kind == "bnode":
        return "_:" + value
    datatype = binding.get("datatype", "")
    if datatype in (XSD + "integer", XSD + "int", XSD + "long"):
        return int(value)
    if datatype in (XSD + "decimal", XSD + "double", XSD + "float"):
        return float(value)
    if datatype == XSD + "boolean":
        return value in ("true", "1")
    return value


def rows(result: dict[str, Any]) -> list[dict[str, Any]]:
    """SPARQL JSON SELECT results as a list of ``{variable: python value}`` (unbound ones left out).

    IRIs become strings, numeric and boolean literals Python numbers and bools, other literals
    strings.
    """
    return [
        {var: _python(b) for var, b in binding.items()}
        for binding in result.get("results", {}).get("bindings", [])
    ]


# --------------------------------------------------------------------------- the knowledge base


class KnowledgeBase:
    """The ontology and the cell's run-time facts in an RDF store, with a small API.

    Parameters
    ----------
    backend : Backend
        Where the triples live. Use the constructors :meth:`open` (a directory),
        :meth:`in_memory` or :meth:`remote` (a SPARQL endpoint) rather than building one.

    Notes
    -----
    On first use the store is empty and the shipped ontology is loaded into its default graph.
    On later opens the stored ontology is kept (it may hold the cell's own updates); if its
    ``owl:versionInfo`` differs from the shipped one a warning is logged.
    The methods are safe to call from several threads (each is one query or one update).
    """

    def __init__(self, backend: Backend) -> None:
        self.backend = backend
        #: the journal of this object's writes (what the state publisher re-reads)
        self.changes = ChangeLog()
        self._ensure_ontology()

    # -- constructors

    @classmethod
    def open(cls, path: str | Path | None = None) -> KnowledgeBase:
        """Open (creating if needed) the store at ``path`` (default: :func:`default_store_path`)."""
        path = Path(path) if path is not None else default_store_path()
        path.mkdir(parents=True, exist_ok=True)
        log.debug("knowledge base at %s", path)
        return cls(LocalBackend(path))

    @classmethod
    def in_memory(cls) -> KnowledgeBase:
        """A throw-away knowledge base in memory (tests, benchmarks)."""
        return cls(LocalBackend(None))

    @classmethod
    def remote(
        cls, query_url: str, update_url: str | None = None, *, token: str | None = None
    ) -> KnowledgeBase:
        """A knowledge base on a SPARQL 1.1 endpoint (``oxigraph serve``, ``apprentice kb serve``
        with its ``token`` ...); see :class:`RemoteBackend`."""
        return cls(RemoteBackend(query_url, update_url, token=token))

    def close(self) -> None:
        """Release the store (flushes and unlocks a local one)."""
        self.backend.close()

    def __enter__(self) -> KnowledgeBase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def location(self) -> str:
        """Where the data lives (a directory, ``:memory:`` or an endpoint URL)."""
        return self.backend.location

    # -- raw SPARQL

    def query(self, sparql: str, limits: QueryLimits | None = None) -> dict[str, Any] | str:
        """Run a SPARQL query (the standard prefixes are declared for you).

        ``limits`` bounds its time and result size (queries from outside).

        Returns
        -------
        dict or str
            SPARQL JSON results for SELECT/ASK, N-Triples text for CONSTRUCT/DESCRIBE.

        Raises
        ------
        SparqlError
            If the query is invalid.
        """
        return self.backend.query(sparql, PREFIXES, limits)

    def select(self, sparql: str) -> list[dict[str, Any]]:
        """Run a SELECT query and return its rows as Python values (see :func:`rows`)."""
        result = self.query(sparql)
        if not isinstance(result, dict) or "results" not in result:
            raise SparqlError("select() needs a SELECT query")
        return rows(result)

    def ask(self, sparql: str) -> bool:
        """Run an ASK query."""
        result = self.query(sparql)
        if not isinstance(result, dict) or "boolean" not in result:
            raise SparqlError("ask() needs an ASK query")
        return bool(result["boolean"])

    def update(self, sparql: str) -> None:
        """Run a SPARQL update atomically (the standard prefixes are declared for you).

        Any task or workpiece may have changed: :attr:`changes` notes it so.
        """
        self.backend.update(sparql, PREFIXES)
        self.changes.note(tasks=None, workpieces=True)

    # -- ontology

    def _ensure_ontology(self) -> None:
        shipped = _ontology_version()
        onto = node(ONTOLOGY_IRI)
        stored = self.select(
            f"SELECT ?v WHERE {{ {onto} a owl:Ontology OPTIONAL {{ {onto} owl:versionInfo ?v }} }}"
        )
        if not stored:
            self.load_ontology()
        elif stored[0].get("v") != shipped:
            log.warning(
                "the store at %s holds ontology version %s, the shipped one is %s; "
                "delete the store to start from the new ontology",
                self.location,
                stored[0].get("v"),
                shipped,
            )

    def load_ontology(self) -> None:
        """Insert the shipped ontology into the default graph (one transaction)."""
        triples = ox.parse(path=str(ontology_path()), format=ox.RdfFormat.TURTLE)
        body = " .\n".join(f"{t.subject} {t.predicate} {t.object}" for t in triples)
        self.backend.update(f"INSERT DATA {{\n{body} .\n}}")
        log.info("loaded the gluing ontology into %s", self.location)

    # -- domain: figurines and parts

    def figurines(self) -> list[dict[str, Any]]:
        """Every figurine: ``{"name", "label", "material", "aliases", "parts", "lengths"}``.

        ``parts`` is the sorted list of part names, ``lengths`` maps each to its path length in mm
        (None where unknown). Sorted by name. (Three small queries: one joining aliases and parts
        would multiply them.)
        """
        found = {
            r["name"]: {
                "name": r["name"],
                "label": r.get("label"),
                "material": r.get("material"),
                "aliases": [],
                "lengths": {},
            }
            for r in self.select(
                "SELECT ?name ?label ?material WHERE { ?f a ap:Figurine ; ap:name ?name . "
                "OPTIONAL { ?f rdfs:label ?label } OPTIONAL { ?f ap:madeOf/ap:name ?material } }"
            )
        }
        for r in self.select(
            "SELECT ?name ?alias WHERE { ?f a ap:Figurine ; ap:name ?name ; ap:alias ?alias }"
        ):
            found[r["name"]]["aliases"].append(r["alias"])
        for r in self.select(
            "SELECT ?name ?part ?len WHERE { ?f a ap:Figurine ; ap:name ?name ; "
            "ap:hasSegment ?seg . ?seg ap:name ?part OPTIONAL { ?seg ap:pathLengthMm ?len } }"
        ):
            found[r["name"]]["lengths"][r["part"]] = r.get("len")
        return [
            {
                **f,
                "aliases": sorted(set(f["aliases"])),
                "parts": sorted(f["lengths"]),
                "lengths": dict(sorted(f["lengths"].items())),
            }
            for _, f in sorted(found.items())
        ]

    def resolve_figurine(self, name: str) -> str | None:
        """The figurine called ``name``, by name, label or alias ("the bear"), case-insensitive."""
        wanted = name.strip().lower()
        if _NAME.match(name) and self.ask(f"ASK {{ {node(iri(name))} a ap:Figurine }}"):
            return name  # the common case, one look-up
        found = self.select(
            "SELECT ?name WHERE { ?f a ap:Figurine ; ap:name ?name . "
            "{ ?f ap:name ?w } UNION { ?f rdfs:label ?w } UNION { ?f ap:alias ?w } "
            f"FILTER(LCASE(STR(?w)) IN ({term(wanted)}, {term(wanted.replace(' ', '_'))})) }} "
            "ORDER BY ?name LIMIT 1"
        )
        return found[0]["name"] if found else None

    def add_figurine(
        self,
        name: str,
        parts: Mapping[str, float],
        *,
        material: str,
        label: str | None = None,
        aliases: Iterable[str] = (),
        geometry: str | None = None,
    ) -> None:
        """Add a workpiece (or replace the one of that name), in one transaction.

        Parameters
        ----------
        name : str
            Its identifier (``"cat"``); also what the dialogue calls it unless ``label`` is given.
        parts : mapping of str to float
            Part name -> length of its gluing path, mm (> 0).
        material : str
            Name of its material; a material the store does not know yet is added.
        label : str, optional
            Its human-readable name (default: ``name`` with spaces for underscores).
        aliases : iterable of str
            Further words the operator may call it by ("kitty").
        geometry : str, optional
            Its outline for the robot, as the JSON text of an outline description (see
            ``apprentice.robot.figurines.Figurine.from_description``); stored as given.

        Raises
        ------
        ValueError
            If a name is not an identifier, there is no part, or a length is not positive.
        """
        check_name(name, "name")
        check_name(material, "material")
        if not parts:
            raise ValueError(f"figurine {name!r} needs at least one part")
        f, mat = node(iri(name)), node(iri(f"material_{material}"))
        facts = [
            f"{f} a ap:Figurine , owl:NamedIndividual ; ap:name {term(name)} ; "
            f"rdfs:label {term(label or name.replace('_', ' '))} ; ap:madeOf ?m"
        ]
        facts += [f"{f} ap:alias {term(str(a))}" for a in aliases]
        if geometry is not None:
            facts.append(f"{f} ap:outlineGeometry {term(geometry)}")
        for part, length in parts.items():
            if not (isinstance(length, int | float) and length > 0):
                raise ValueError(f"part {part!r}: the path length must be > 0 mm, got {length!r}")
            seg = node(_segment(name, part))
            facts.append(
                f"{f} ap:hasSegment {seg} . {seg} a ap:Segment , owl:NamedIndividual ; "
                f"ap:name {term(part)} ; rdfs:label {term(f'{part} of {name}')} ; "
                f"ap:pathLengthMm {term(float(length))}"
            )
        self._write(
            f"DELETE {{ ?seg ?p ?o }} WHERE {{ {f} ap:hasSegment ?seg . ?seg ?p ?o }} ;\n"
            f"DELETE WHERE {{ {f} ?p ?o }} ;\n"
            # the material: the one of that name if there is one, else a new individual
            f"INSERT {{ {mat} a ap:Material , owl:NamedIndividual ; ap:name {term(material)} ; "
            f"rdfs:label {term(material)} }} WHERE {{ FILTER NOT EXISTS {{ ?any a ap:Material ; "
            f"ap:name {term(material)} }} }} ;\n"
            f"INSERT {{ {' . '.join(facts)} }} WHERE {{ ?m a ap:Material ; "
            f"ap:name {term(material)} }}",
            workpieces=True,
        )

    def figurine_geometry(self, figurine: str) -> str | None:
        """The outline description stored with ``figurine`` (JSON text), or None."""
        found = self.select(
            f"SELECT ?g WHERE {{ {node(iri(check_name(figurine, 'figurine')))} "
            "ap:outlineGeometry ?g }"
        )
        return found[0]["g"] if found else None

    def parts(self, figurine: str) -> list[str]:
        """Names of the segments of ``figurine`` (empty if the figurine is unknown)."""
        return sorted(
            r["part"]
            for r in self.select(
                f"SELECT ?part WHERE {{ {node(iri(check_name(figurine, 'figurine')))} "
                "ap:hasSegment/ap:name ?part }"
            )
        )

    def material(self, figurine: str) -> str | None:
        """Name of the material of ``figurine``, or None if unknown."""
        found = self.select(
            f"SELECT ?m WHERE {{ {node(iri(check_name(figurine, 'figurine')))} "
            "ap:madeOf/ap:name ?m }"
        )
        return found[0]["m"] if found else None

    def path_length_mm(self, figurine: str, part: str) -> float | None:
        """Length of the gluing path of a part, mm, or None if the part is unknown."""
        found = self.select(
            f"SELECT ?len WHERE {{ {node(_segment(figurine, part))} ap:pathLengthMm ?len }}"
        )
        return found[0]["len"] if found else None

    def set_path_length_mm(self, figurine: str, part: str, length_mm: float) -> None:
        """Record the measured path length of a known part (e.g. from its learned model).

        Raises
        ------
        ValueError
            If the part is not a segment of the figurine, or ``length_mm`` is not positive.
        """
        if not length_mm > 0:
            raise ValueError(f"length_mm must be > 0, got {length_mm!r}")
        if part not in self.parts(figurine):
            raise ValueError(f"part {part!r} is not a segment of {figurine!r}")
        self._write(
            _replace_update(_segment(figurine, part), {"pathLengthMm": float(length_mm)}),
            workpieces=True,
        )

    # -- domain: supplies

    def glue_level_ml(self) -> float:
        """Glue left in the cartridge, ml."""
        return self.select(f"SELECT ?l WHERE {{ {node(SUPPLY)} ap:glueLevelMl ?l }}")[0]["l"]

    def set_glue_level_ml(self, level_ml: float) -> None:
        """Record the glue left in the cartridge, ml (>= 0, at most the capacity).

        Raises
        ------
        ValueError
            If ``level_ml`` is negative or above the cartridge's capacity.
        """
        capacity = self.select(f"SELECT ?c WHERE {{ {node(SUPPLY)} ap:capacityMl ?c }}")[0]["c"]
        if not 0 <= level_ml <= capacity:
            raise ValueError(f"level_ml must be within [0, {capacity}] ml, got {level_ml!r}")
        self._write(_replace_update(SUPPLY, {"glueLevelMl": float(level_ml)}))

    # -- tasks and their parameters

    def set_task_parameters(self, name: str, parameters: TaskParameters) -> None:
        """Create task ``name`` or update its parameters with those ``parameters`` sets.

        Fields left ``None`` keep their stored value (a correction changes only what it names).
        The figurine may be given by alias; figurine and part must be plain identifiers.

        Raises
        ------
        ValueError
            If ``name``, the figurine or the part is not a valid identifier.
        """
        self._write(self._task_update(name, parameters), tasks={name})

    def get_task_parameters(self, name: str) -> TaskParameters | None:
        """The stored parameters of task ``name``, or None if there is no such task.

        One query with the task's IRI bound: its cost does not grow with the repertoire.
        """
        found = self._tasks(node(_task(name)))
        return found[0] if found else None

    def all_task_parameters(
        self, *, figurine: str | None = None, limit: int | None = None, offset: int = 0
    ) -> list[TaskParameters]:
        """The parameters of the tasks in the store, sorted by task name.

        Parameters
        ----------
        figurine : str, optional
            Only the tasks on this figurine (name or alias).
        limit : int, optional
            At most this many (a page); all by default.
        offset : int
            Skip this many first (the start of the page).
        """
        return self._tasks(*self._selection(figurine, limit, offset))

    def count_tasks(self, *, figurine: str | None = None, learned: bool = False) -> int:
        """How many tasks there are (on ``figurine``, if given; learned ones only if
        ``learned``)."""
        skill = "?t ap:hasSkill ?s ." if learned else ""
        found = self.select(
            f"SELECT (COUNT(DISTINCT ?t) AS ?n) WHERE {{ {self._figurine_filter(figurine)} "
            f"{skill} ?t a ap:GluingTask }}"
        )
        return int(found[0]["n"])

    def delete_task(self, name: str) -> None:
        """Remove task ``name`` and its learned skill (nothing happens if it does not exist)."""
        t, s = node(_task(name)), node(_skill(name))
        self._write(
            f"DELETE WHERE {{ {s} ?p ?o }} ; DELETE WHERE {{ {t} ?p ?o }} ; "
            f"DELETE WHERE {{ ?x ap:adaptedFrom {s} }}",
            tasks={name},
        )

    def _figurine_filter(self, figurine: str | None) -> str:
        """A triple restricting ``?t`` to the tasks on ``figurine`` ('' for None)."""
        if figurine is None:
            return ""
        resolved = self.resolve_figurine(figurine) or check_name(figurine, "figurine")
        return f"?t ap:onWorkpiece {node(iri(resolved))} ."

    def _selection(
        self, figurine: str | None, limit: int | None, offset: int, learned: bool = False
    ) -> tuple[str, str]:
        """Subject and pattern selecting the tasks of a listing. A page is chosen first, in a
        sub-query on the names alone, so that only its tasks' parameters are read."""
        where = self._figurine_filter(figurine)
        page = _page(limit, offset)
        if not page:
            return "?t", where
        skill = "?t ap:hasSkill ?any ." if learned else ""
        return "?t", (
            f"{{ SELECT ?t WHERE {{ {where} {skill} ?t a ap:GluingTask ; ap:name ?n }} "
            f"ORDER BY ?n {page} }}"
        )

    def _task_update(self, name: str, p: TaskParameters) -> str:
        t = _task(name)
        values: dict[str, Any] = {}
        if p.figurine is not None:
            figurine = self.resolve_figurine(p.figurine) or check_name(p.figurine, "figurine")
            values["onWorkpiece"] = ("iri", iri(figurine))
            if p.part is not None:
                values["onSegment"] = ("iri", _segment(figurine, p.part))
        elif p.part is not None:
            stored = self.get_task_parameters(name)
            if stored is None or stored.figurine is None:
                raise ValueError(f"task {name!r}: a part needs a figurine (none given or stored)")
            values["onSegment"] = ("iri", _segment(stored.figurine, p.part))
        if p.glue_type is not None:
            values["glueType"] = ("iri", GLUE_TYPES[p.glue_type])
        if p.speed_mm_s is not None:
            values["speedMmS"] = float(p.speed_mm_s)
        if p.point_spacing_mm is not None:
            values["pointSpacingMm"] = float(p.point_spacing_mm)
        fixed = (
            f"{node(t)} a ap:GluingTask ; ap:name {term(name)} ; ap:usesTool {node(TOOL)} ; "
            f"ap:usesSupply {node(SUPPLY)} ; ap:performedBy {node(ROBOT)} ; "
            f"ap:requiresCapability ap:Gluing ."
        )
        return " ;\n".join(filter(None, [f"INSERT DATA {{ {fixed} }}", _replace_update(t, values)]))

    def _tasks(self, subject: str, where: str = "") -> list[TaskParameters]:
        """Task parameters; ``subject`` is ``?t`` (every task) or one task's IRI (bound), and
        ``where`` a pattern that comes first and narrows ``?t`` (see :meth:`_selection`)."""
        return [
            _parameters(r)
            for r in self.select(
                f"SELECT ?name ?fig ?seg ?glue ?speed ?spacing WHERE {{ {where} "
                f"{_params_pattern(subject)} }} ORDER BY ?name"
            )
        ]

    # -- learned tasks

    def add_learned_task(
        self,
        name: str,
        model_path: str | Path,
        parameters: TaskParameters | None = None,
        *,
        demonstration: str | Path | None = None,
        n_kernels: int | None = None,
        adapted_from: str | None = None,
    ) -> LearnedTask:
        """Store a learned task: its skill (the DMP+ model file) and its parameters, atomically.

        Re-adding a name replaces its skill (the model file, kernel count, demonstration) and
        updates the parameters ``parameters`` sets. Every query and update involved names the
        task's own IRIs, so the cost does not grow with the repertoire.

        Parameters
        ----------
        name : str
            The task's name (an identifier: letters, digits, ``_ . -``).
        model_path : str or Path
            The DMP+ model file. Stored as given (made absolute); it need not exist yet.
        parameters : TaskParameters, optional
            The task's process parameters.
        demonstration : str or Path, optional
            The demonstration the skill was learned from.
        n_kernels : int, optional
            Kernel count of the model.
        adapted_from : str, optional
            Name of the learned task this one was adapted from.

        Returns
        -------
        LearnedTask
            The task as now stored.

        Raises
        ------
        ValueError
            If a name is not a valid identifier, or ``adapted_from`` is not a learned task.
        """
        check_name(name, "name")
        if adapted_from is not None and not self.ask(
            f"ASK {{ {node(_task(check_name(adapted_from, 'adapted_from')))} ap:hasSkill ?s }}"
        ):
            raise ValueError(f"adapted_from={adapted_from!r} is not a learned task")
        self._write(
            self._learned_update(
                name, model_path, parameters, demonstration, n_kernels, adapted_from
            ),
            tasks={name},
        )
        stored = self.get_learned_task(name)
        assert stored is not None
        return stored

    def add_learned_tasks(
        self, tasks: Iterable[tuple[str, str | Path, TaskParameters | None]], *, batch: int = 500
    ) -> int:
        """Store many learned tasks (``(name, model_path, parameters)`` each), ``batch`` to a
        transaction; for importing a repertoire. Returns how many were stored.

        Raises
        ------
        ValueError
            If a name is not a valid identifier (the batches before it are stored).
        """
        pending: list[str] = []
        names: set[str] = set()
        count = 0
        for name, model_path, parameters in tasks:
            pending.append(self._learned_update(check_name(name, "name"), model_path, parameters))
            names.add(name)
            count += 1
            if len(pending) == batch:
                self._write(" ;\n".join(pending), tasks=names)
                pending, names = [], set()
        if pending:
            self._write(" ;\n".join(pending), tasks=names)
        return count

    def _learned_update(
        self,
        name: str,
        model_path: str | Path,
        parameters: TaskParameters | None,
        demonstration: str | Path | None = None,
        n_kernels: int | None = None,
        adapted_from: str | None = None,
    ) -> str:
        """The update storing one learned task (see :meth:`add_learned_task`)."""
        skill = _skill(name)
        now = dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
        facts = [
            f"{node(skill)} a ap:LearnedSkill",
            f"{node(skill)} ap:modelFile {term(str(Path(model_path).absolute()))}",
            f"{node(skill)} ap:learnedAt "
            + str(ox.Literal(now, datatype=ox.NamedNode(XSD + "dateTime"))),
            f"{node(_task(name))} ap:hasSkill {node(skill)}",
        ]
        if demonstration is not None:
            facts.append(f"{node(skill)} ap:demonstrationFile {term(str(demonstration))}")
        if n_kernels is not None:
            facts.append(f"{node(skill)} ap:kernelCount {term(int(n_kernels))}")
        if adapted_from is not None:
            facts.append(f"{node(skill)} ap:adaptedFrom {node(_skill(adapted_from))}")
        return (
            f"DELETE WHERE {{ {node(skill)} ?p ?o }} ;\n"
            + self._task_update(name, parameters or TaskParameters())
            + f" ;\nINSERT DATA {{ {' . '.join(facts)} }}"
        )

    def get_learned_task(self, name: str) -> LearnedTask | None:
        """The learned task ``name``, or None if no skill is stored under that name.

        One query with the task's IRI bound: its cost does not grow with the repertoire.
        """
        found = self._learned(node(_task(check_name(name, "name"))))
        return found[0] if found else None

    def learned_tasks(
        self, *, figurine: str | None = None, limit: int | None = None, offset: int = 0
    ) -> list[LearnedTask]:
        """The learned tasks, sorted by name (on ``figurine`` only, and a page, if given; see
        :meth:`all_task_parameters`)."""
        return self._learned(*self._selection(figurine, limit, offset, learned=True))

    def _learned(self, subject: str, where: str = "") -> list[LearnedTask]:
        """Learned tasks with their parameters in one query (``subject`` and ``where`` as in
        :meth:`_tasks`)."""
        found = self.select(
            "SELECT ?name ?model ?demo ?k ?from ?at ?fig ?seg ?glue ?speed ?spacing WHERE { "
            f"{where} {subject} ap:hasSkill ?s . ?s ap:modelFile ?model . "
            f"{_params_pattern(subject)}"
            " OPTIONAL { ?s ap:demonstrationFile ?demo } OPTIONAL { ?s ap:kernelCount ?k }"
            " OPTIONAL { ?s ap:learnedAt ?at }"
            " OPTIONAL { ?s ap:adaptedFrom/^ap:hasSkill/ap:name ?from } } ORDER BY ?name"
        )
        return [
            LearnedTask(
                name=r["name"],
                model_path=r["model"],
                parameters=_parameters(r),
                demonstration=r.get("demo"),
                n_kernels=r.get("k"),
                adapted_from=r.get("from"),
                learned_at=r.get("at"),
            )
            for r in found
        ]

    # -- helpers

    def _write(self, sparql: str, tasks: Iterable[str] = (), workpieces: bool = False) -> None:
        """Run one of this API's updates and note in :attr:`changes` what it touched."""
        self.backend.update(sparql, PREFIXES)
        self.changes.note(tasks=tasks, workpieces=workpieces)


def _page(limit: int | None, offset: int) -> str:
    """``LIMIT``/``OFFSET`` clauses for a page (checked: numbers >= 0)."""
    if limit is not None and not (isinstance(limit, int) and limit >= 0):
        raise ValueError(f"limit must be an integer >= 0, got {limit!r}")
    if not (isinstance(offset, int) and offset >= 0):
        raise ValueError(f"offset must be an integer >= 0, got {offset!r}")
    return (f"LIMIT {limit} " if limit is not None else "") + (f"OFFSET {offset}" if offset else "")


def _params_pattern(subject: str) -> str:
    """The graph pattern binding a task's name and parameters (``subject``: ``?t`` or an IRI)."""
    return (
        f"{subject} a ap:GluingTask ; ap:name ?name . "
        f"OPTIONAL {{ {subject} ap:onWorkpiece ?fig }} OPTIONAL {{ {subject} ap:onSegment ?seg }}"
        f" OPTIONAL {{ {subject} ap:glueType/ap:name ?glue }}"
        f" OPTIONAL {{ {subject} ap:speedMmS ?speed }}"
        f" OPTIONAL {{ {subject} ap:pointSpacingMm ?spacing }}"
    )


def _parameters(r: dict[str, Any]) -> TaskParameters:
    """A row of :func:`_params_pattern` as TaskParameters (the part is the segment's local name
    less the figurine's)."""
    figurine = local_name(r["fig"]) if "fig" in r else None
    part = None
    if "seg" in r:
        part = local_name(r["seg"])
        if figurine and part.startswith(figurine + "_"):
            part = part[len(figurine) + 1 :]
    return TaskParameters(
        task=r["name"],
        figurine=figurine,
        part=part,
        speed_mm_s=r.get("speed"),
        glue_type=r.get("glue"),
        point_spacing_mm=r.get("spacing"),
    )


def _task(name: str) -> str:
    return iri("task_" + check_name(name, "task name"))


def _skill(name: str) -> str:
    return iri("skill_" + check_name(name, "task name"))


def _segment(figurine: str, part: str) -> str:
    return iri(f"{check_name(figurine, 'figurine')}_{check_name(part, 'part')}")


def _replace_update(subject: str, values: dict[str, Any]) -> str:
    """One update giving each ``ap:property`` of ``subject`` exactly the new value.

    ``values`` maps property local names to a literal value or ``("iri", full_iri)``; an empty
    mapping gives an empty string.
    """
    ops = []
    for prop, value in values.items():
        obj = node(value[1]) if isinstance(value, tuple) else term(value)
        s = node(subject)
        ops.append(
            f"DELETE {{ {s} ap:{prop} ?old }} WHERE {{ {s} ap:{prop} ?old }} ;\n"
            f"INSERT DATA {{ {s} ap:{prop} {obj} }}"
        )
    return " ;\n".join(ops)


def _ontology_version() -> str | None:
    for t in ox.parse(path=str(ontology_path()), format=ox.RdfFormat.TURTLE):
        if t.predicate.value == PREFIXES["owl"] + "versionInfo" and t.subject.value == ONTOLOGY_IRI:
            return t.object.value
    return None
