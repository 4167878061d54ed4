"""Validation of a task's parameters against the SHACL shapes in ``shapes.ttl`` (pyshacl).

The parameters become a candidate ``ap:GluingTask`` node; the data graph is the knowledge base's
domain facts (figurines, segments, process profiles, robot, tool, cartridge -- read from the store
at each call, so a changed glue level counts at once) plus that node. Each SHACL result is turned
into a :class:`~apprentice.messages.Violation`: the shape's ``aps:code``, the parameters its
sentence talks about, and the sentence (the shape's ``sh:message`` with its ``{placeholders}``
filled in), ready for the NLG.

>>> from apprentice.knowledge.store import KnowledgeBase
>>> from apprentice.messages import TaskParameters
>>> v = Validator(KnowledgeBase.in_memory())
>>> report = v.validate(TaskParameters(figurine="the bear", part="head", speed_mm_s=80,
...                                    glue_type="continuous"))
>>> [(x.code, x.params["max_mm_s"]) for x in report.violations]
[('speed_out_of_range', 40.0)]
>>> print(report.violations[0].text)
80 millimetres per second is outside the range for continuous gluing on wood: between 10 and 40 millimetres per second.
"""  # noqa: E501

from __future__ import annotations

import logging
import string
import threading
from collections import OrderedDict
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import quote

import pyoxigraph as ox
import pyshacl
import rdflib
from pyshacl.graph_abstraction import DataGraph
from rdflib.namespace import RDF, SH

from apprentice.knowledge.recommend import profile
from apprentice.knowledge.store import (
    AP,
    GLUE_TYPES,
    MAX_DECIMAL,
    ROBOT,
    SUPPLY,
    TOOL,
    KnowledgeBase,
    check_name,
    iri,
    local_name,
    node,
    term,
)
from apprentice.messages import TaskParameters, ValidationReport, Violation

__all__ = ["SHAPES_NS", "Validator", "shapes_path"]

log = logging.getLogger(__name__)

SHAPES_NS = "https://w3id.org/apprentice/gluing/shapes#"
_CANDIDATE = "urn:apprentice:candidate-task"
_CACHE_SIZE = 256

#: the facts validation needs: every individual of the domain classes, not tasks or skills, nor
#: the outlines of the workpieces
_DOMAIN_QUERY = """
CONSTRUCT { ?s ?p ?o } WHERE {
  VALUES ?class { ap:Figurine ap:Segment ap:Material ap:GlueType ap:ProcessProfile ap:Robot
                  ap:GlueHead ap:GlueCartridge ap:Capability }
  ?s a ?class ; ?p ?o .
  FILTER(?p != ap:outlineGeometry)
}
"""


def shapes_path() -> Path:
    """Path of the shipped SHACL shapes (``shapes.ttl``)."""
    return Path(str(resources.files("apprentice.knowledge") / "shapes.ttl"))


class Validator:
    """Checks task parameters against the SHACL shapes, with explanations.

    Parameters
    ----------
    kb : KnowledgeBase
        Where the domain facts come from.
    shapes : path-like, optional
        A SHACL shapes file (Turtle); the shipped ``shapes.ttl`` by default.

    Notes
    -----
    Safe to call from several threads (validations are serialised by a lock).
    """

    def __init__(self, kb: KnowledgeBase, shapes: str | Path | None = None) -> None:
        self.kb = kb
        self.shapes = rdflib.Graph().parse(str(shapes or shapes_path()), format="turtle")
        code, param = rdflib.URIRef(SHAPES_NS + "code"), rdflib.URIRef(SHAPES_NS + "parameter")
        #: shape or constraint IRI -> (code, parameter or None, message template)
        self.rules: dict[rdflib.term.Node, tuple[str, str | None, str]] = {}
        for shape, value in self.shapes.subject_objects(code):
            parameter = self.shapes.value(shape, param)
            message = self.shapes.value(shape, SH.message)
            if message is None:
                raise ValueError(f"shape {shape} has an aps:code but no sh:message")
            self.rules[shape] = (str(value), str(parameter) if parameter else None, str(message))
        self._data = ox.Store()
        self._engine = pyshacl.Validator(
            DataGraph.from_oxigraph_store(self._data),
            shacl_graph=self.shapes,
            options={"inference": "none", "allow_warnings": True, "inplace": True},
        )
        self._lock = threading.Lock()
        # Validation is a pure function of the domain facts and the candidate, so recent reports
        # are memoised on exactly those (the N-Triples text): a changed glue level misses the cache.
        self._cache: OrderedDict[tuple[str, bool], ValidationReport] = OrderedDict()

    def validate(self, parameters: TaskParameters, *, complete: bool = True) -> ValidationReport:
        """Validate ``parameters`` (figurine may be an alias such as "the bear").

        Parameters
        ----------
        parameters : TaskParameters
            The task to check.
        complete : bool
            If true, missing parameters are violations (``missing_parameter``); if false only the
            values given are checked (for early feedback while the dialogue is filling slots).

        Returns
        -------
        ValidationReport
            ``ok`` and the violations, sorted by the parameter they concern.
        """
        figurine = _resolve(self.kb, parameters.figurine)
        domain = self.kb.query(_DOMAIN_QUERY)
        assert isinstance(domain, str)  # a CONSTRUCT query answers N-Triples
        data = domain + _candidate_ntriples(parameters, figurine)
        key = (data, complete)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
            conforms, results, _ = self._run(data)
            report = (
                ValidationReport(ok=True)
                if conforms
                else self._report(results, parameters, figurine, complete)
            )
            self._cache[key] = report
            if len(self._cache) > _CACHE_SIZE:
                self._cache.popitem(last=False)
            return report

    def newly_invalid(self, changed: KnowledgeBase) -> dict[str, ValidationReport]:
        """The tasks that are invalid in ``changed`` and were not so (or not so) in ``self.kb``.

        ``changed`` is a copy of ``self.kb`` with a raw SPARQL update applied. A raw update can
        write what no :class:`TaskParameters` can hold (two speeds, the speed ``true``), so each
        task node is checked with its own triples, as stored, against the same shapes (missing
        parameters allowed, ``complete=False``). Only the tasks whose triples differ are checked,
        every task if the domain facts (profiles, figurines, glue level ...) differ.

        Returns
        -------
        dict
            Task IRI -> its report in ``changed``, for the tasks the change made invalid or whose
            violations it changed.
        """
        domain, tasks = _stored_facts(changed)
        old_domain, old_tasks = _stored_facts(self.kb)
        touched = {
            t for t, facts in tasks.items() if domain != old_domain or old_tasks.get(t) != facts
        }
        after = self._check_tasks(changed, domain, {t: tasks[t] for t in touched})
        before = self._check_tasks(
            self.kb, old_domain, {t: old_tasks[t] for t in after if t in old_tasks}
        )
        return {t: r for t, r in after.items() if before.get(t) != r}

    def _check_tasks(
        self, kb: KnowledgeBase, domain: frozenset[str], tasks: dict[str, frozenset[str]]
    ) -> dict[str, ValidationReport]:
        """Reports of the invalid ones among ``tasks`` (IRI -> its triples' predicate-object)."""
        found = {}
        for task, facts in sorted(tasks.items()):
            data = "".join(f"{line} .\n" for line in domain)
            data += "".join(f"<{_CANDIDATE}> {f} .\n" for f in facts)
            with self._lock:
                conforms, results, _ = self._run(data)
                if conforms:
                    continue
                parameters = _stored_parameters(kb, task)
                figurine = _resolve(self.kb, parameters.figurine)
                report = self._report(results, parameters, figurine, complete=False)
            if not report.ok:
                found[task] = report
        return found

    def _run(self, data: str):
        """Run pyshacl on the data graph given as N-Triples (caller holds the lock).

        The data graph is one small in-memory Oxigraph store, refilled for each call: pyshacl then
        runs the SPARQL constraints in Oxigraph (about 20 times faster than rdflib's SPARQL
        engine), and one pyshacl validator is reused so that the shapes are read only once.
        """
        self._data.clear()
        self._data.load(data.encode(), format=ox.RdfFormat.N_TRIPLES)
        return self._engine.run()

    def _report(
        self,
        results: rdflib.Graph,
        parameters: TaskParameters,
        figurine: str | None,
        complete: bool,
    ) -> ValidationReport:
        violations: list[Violation] = []
        context: dict[str, Any] | None = None
        for result in results.subjects(RDF.type, SH.ValidationResult):
            rule = self._rule(results, result)
            if rule is None:
                message = results.value(result, SH.resultMessage)
                log.warning("SHACL result without an aps:code: %s", message)
                continue
            code, parameter, template = rule
            if code == "missing_parameter" and not complete:
                continue
            if context is None:
                context = self._context(parameters, figurine)
            value = results.value(result, SH.value)
            violations.append(_violation(code, parameter, template, context, value))
        unique = {(v.code, v.path, v.text): v for v in violations}
        ordered = sorted(unique.values(), key=lambda v: (_ORDER.get(v.path or "", 9), v.code))
        return ValidationReport(ok=not ordered, violations=tuple(ordered))

    def _rule(self, results: rdflib.Graph, result: rdflib.term.Node):
        for key in (SH.sourceConstraint, SH.sourceShape):
            shape = results.value(result, key)
            if shape in self.rules:
                return self.rules[shape]
        return None

    def _context(self, p: TaskParameters, figurine: str | None) -> dict[str, Any]:
        """Every value a violation sentence may mention."""
        figurines = self.kb.figurines()
        labels = {f["name"]: f["label"] or f["name"] for f in figurines}
        ctx: dict[str, Any] = {
            "figurine": p.figurine,
            "figurine_label": labels.get(figurine or "", p.figurine),
            "known_figurines": [labels[n] for n in sorted(labels)],
            "part": p.part,
            "known_parts": self.kb.parts(figurine) if figurine else [],
            "glue_type": p.glue_type,
            "speed_mm_s": p.speed_mm_s,
            "point_spacing_mm": p.point_spacing_mm,
            "level_ml": self.kb.glue_level_ml(),
        }
        ctx.update(self._labels())
        if p.glue_type is not None:
            prof = profile(self.kb, p.glue_type, figurine=figurine) or {}
            ctx.update(
                material=prof.get("material"),
                on_material=f" on {prof['material']}" if prof.get("material") else "",
                min_mm_s=prof.get("minSpeed"),
                max_mm_s=prof.get("maxSpeed"),
                min_mm=prof.get("minSpacing"),
                max_mm=prof.get("maxSpacing"),
            )
        elif p.speed_mm_s is not None:
            (bounds,) = self.kb.select(_SPEED_BOUNDS)
            ctx.update(min_mm_s=bounds.get("lowest"), max_mm_s=bounds.get("highest"))
        if figurine and p.part and p.part in ctx["known_parts"]:
            ctx["path_length_mm"] = self.kb.path_length_mm(figurine, p.part)
        return ctx

    def _labels(self) -> dict[str, str]:
        found = self.kb.select(
            f"SELECT ?robot ?tool WHERE {{ OPTIONAL {{ {node(ROBOT)} rdfs:label ?robot }} "
            f"OPTIONAL {{ {node(TOOL)} rdfs:label ?tool }} }}"
        )
        row = found[0] if found else {}
        return {
            "robot": row.get("robot", local_name(ROBOT)),
            "tool": row.get("tool", local_name(TOOL)),
        }


_SPEED_BOUNDS = (
    "SELECT (MIN(?min) AS ?lowest) (MAX(?max) AS ?highest) "
    "WHERE { ?profile ap:minSpeedMmS ?min ; ap:maxSpeedMmS ?max }"
)

#: every stored task's own facts, for checking what a raw SPARQL update left
_TASKS_QUERY = "CONSTRUCT { ?t ?p ?o } WHERE { ?t a ap:GluingTask ; ?p ?o }"

_ORDER = {"figurine": 0, "part": 1, "glue_type": 2, "speed_mm_s": 3, "point_spacing_mm": 4}


def _resolve(kb: KnowledgeBase, figurine: str | None) -> str | None:
    if figurine is None:
        return None
    return kb.resolve_figurine(figurine)


def _constructed(kb: KnowledgeBase, construct: str) -> bytes:
    """The N-Triples a CONSTRUCT query answers, as bytes."""
    triples = kb.query(construct)
    assert isinstance(triples, str)  # a CONSTRUCT query answers N-Triples
    return triples.encode()


def _stored_facts(kb: KnowledgeBase) -> tuple[frozenset[str], dict[str, frozenset[str]]]:
    """The domain facts of ``kb`` and each task's ``predicate object`` pairs, as N-Triples text."""
    domain = frozenset(
        str(t) for t in ox.parse(_constructed(kb, _DOMAIN_QUERY), format=ox.RdfFormat.N_TRIPLES)
    )
    tasks: dict[str, set[str]] = {}
    for t in ox.parse(_constructed(kb, _TASKS_QUERY), format=ox.RdfFormat.N_TRIPLES):
        tasks.setdefault(t.subject.value, set()).add(f"{t.predicate} {t.object}")
    return domain, {task: frozenset(facts) for task, facts in tasks.items()}


def _stored_parameters(kb: KnowledgeBase, task: str) -> TaskParameters:
    """The parameters of stored task ``task`` as far as they read as TaskParameters (for the
    violations' sentences; what does not read is left unset)."""
    name = local_name(task).removeprefix("task_")
    try:
        return kb.get_task_parameters(name) or TaskParameters(task=name)
    except ValueError:  # a name or value no TaskParameters holds
        return TaskParameters()


def _candidate_ntriples(p: TaskParameters, figurine: str | None) -> str:
    """The parameters as N-Triples of one ``ap:GluingTask`` node."""
    s = f"<{_CANDIDATE}>"
    lines = [
        f"{s} {node(str(RDF.type))} {node(AP + 'GluingTask')}",
        f"{s} {node(AP + 'usesTool')} {node(TOOL)}",
        f"{s} {node(AP + 'usesSupply')} {node(SUPPLY)}",
        f"{s} {node(AP + 'performedBy')} {node(ROBOT)}",
        f"{s} {node(AP + 'requiresCapability')} {node(AP + 'Gluing')}",
    ]
    if p.figurine is not None:
        fig_iri = iri(figurine) if figurine else iri(quote(p.figurine.strip(), safe=""))
        lines.append(f"{s} {node(AP + 'onWorkpiece')} {node(fig_iri)}")
        if p.part is not None:
            lines.append(f"{s} {node(AP + 'onSegment')} {node(_segment_iri(fig_iri, p.part))}")
    if p.glue_type is not None:
        lines.append(f"{s} {node(AP + 'glueType')} {node(GLUE_TYPES[p.glue_type])}")
    if p.speed_mm_s is not None:
        lines.append(f"{s} {node(AP + 'speedMmS')} {term(_decimal_range(p.speed_mm_s))}")
    if p.point_spacing_mm is not None:
        lines.append(
            f"{s} {node(AP + 'pointSpacingMm')} {term(_decimal_range(p.point_spacing_mm))}"
        )
    return "\n" + " .\n".join(lines) + " .\n"


def _decimal_range(value: float) -> float:
    """``value``, or +-1e17 where it is larger: Oxigraph's ``xsd:decimal`` holds about 1.7e20 at
    most, and a literal beyond that compares as nothing, so 1e308 would pass every range. The
    sentence still names the value as given."""
    return max(min(float(value), MAX_DECIMAL), -MAX_DECIMAL)


def _segment_iri(figurine_iri: str, part: str) -> str:
    try:
        return figurine_iri + "_" + check_name(part, "part")
    except ValueError:
        return figurine_iri + "_" + quote(part.strip(), safe="")


def _violation(
    code: str, parameter: str | None, template: str, context: dict[str, Any], value: Any
) -> Violation:
    ctx = dict(context)
    if code == "not_enough_glue" and value is not None:
        ctx["needed_ml"] = round(float(value.toPython()), 2)
    if code in ("tool_not_owned", "missing_capability") and value is not None:
        ctx["tool" if code == "tool_not_owned" else "capability"] = local_name(str(value))
    names = [f for _, f, _, _ in string.Formatter().parse(template) if f]
    params = {n: ctx.get(n) for n in names if n != "on_material"}
    if "material" in ctx and "on_material" in names:
        params["material"] = ctx["material"]
    if parameter is not None:
        params.setdefault("parameter", parameter)
    text = template.format_map({n: _say(ctx.get(n)) for n in names})
    return Violation(code=code, params=params, text=text, path=parameter)


def _say(value: Any) -> str:
    """A value as words: 30.0 -> "30", ["a", "b", "c"] -> "a, b and c", None -> "nothing"."""
    if value is None:
        return "nothing"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        words = [_say(v) for v in value]
        return (
            " and ".join(words) if len(words) < 3 else ", ".join(words[:-1]) + " and " + words[-1]
        )
    return str(value).replace("_", " ")
