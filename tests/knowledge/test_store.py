"""The knowledge base on a real on-disk pyoxigraph store: ontology, tasks, parameters, SPARQL."""

from __future__ import annotations

import pytest
import rdflib
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.knowledge import KnowledgeBase, SparqlError, StoreClosed, StoreUnavailable
from apprentice.knowledge.store import (
    ONTOLOGY_IRI,
    default_home,
    default_store_path,
    ontology_path,
    term,
)
from apprentice.messages import TaskParameters


def test_ontology_is_valid_owl_turtle_with_labelled_terms():
    g = rdflib.Graph().parse(ontology_path(), format="turtle")
    OWL, RDFS, RDF = rdflib.OWL, rdflib.RDFS, rdflib.RDF
    assert (rdflib.URIRef(ONTOLOGY_IRI), RDF.type, OWL.Ontology) in g
    classes = set(g.subjects(RDF.type, OWL.Class))
    props = set(g.subjects(RDF.type, OWL.ObjectProperty)) | set(
        g.subjects(RDF.type, OWL.DatatypeProperty)
    )
    assert len(classes) >= 14 and len(props) >= 30
    for term_ in classes | props:
        assert g.value(term_, RDFS.label) is not None, f"{term_} has no rdfs:label"
    for p in set(g.subjects(RDF.type, OWL.ObjectProperty)):
        if (p, OWL.inverseOf, None) in g:
            continue
        assert g.value(p, RDFS.domain) is not None and g.value(p, RDFS.range) is not None, p
    # every individual's class is declared
    for s, c in g.subject_objects(RDF.type):
        if c not in (
            OWL.Class,
            OWL.ObjectProperty,
            OWL.DatatypeProperty,
            OWL.FunctionalProperty,
            OWL.NamedIndividual,
            OWL.Ontology,
            OWL.AllDisjointClasses,
            OWL.AnnotationProperty,
        ):
            assert c in classes, f"{s} has undeclared class {c}"


def test_first_open_loads_ontology_once(tmp_path):
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        n = kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"]
        assert n > 400
    with KnowledgeBase.open(tmp_path / "kb") as kb:  # reopening does not load it twice
        assert kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"] == n


def test_figurines_parts_aliases(shared_kb):
    names = [f["name"] for f in shared_kb.figurines()]
    assert names == ["figurine_one", "figurine_two"]
    assert shared_kb.resolve_figurine("The Bear") == "figurine_one"
    assert shared_kb.resolve_figurine("figurine two") == "figurine_two"
    assert shared_kb.resolve_figurine("rabbit") == "figurine_two"
    assert shared_kb.resolve_figurine("duck") is None
    assert shared_kb.parts("figurine_two") == ["body", "head", "outline"]
    assert shared_kb.parts("nothing") == []
    assert shared_kb.material("figurine_one") == "wood"
    # the two figurines differ in the head only
    assert shared_kb.path_length_mm("figurine_one", "body") == shared_kb.path_length_mm(
        "figurine_two", "body"
    )
    assert shared_kb.path_length_mm("figurine_one", "head") != shared_kb.path_length_mm(
        "figurine_two", "head"
    )


def test_task_parameters_set_merge_get_delete(kb):
    assert kb.get_task_parameters("t") is None
    kb.set_task_parameters("t", TaskParameters(figurine="the bear", part="head", glue_type="point"))
    kb.set_task_parameters("t", TaskParameters(speed_mm_s=12.5, point_spacing_mm=6))
    kb.set_task_parameters("t", TaskParameters(part="outline"))  # figurine kept
    p = kb.get_task_parameters("t")
    assert p == TaskParameters(
        task="t",
        figurine="figurine_one",
        part="outline",
        speed_mm_s=12.5,
        glue_type="point",
        point_spacing_mm=6,
    )
    # exactly one value per functional property after several updates
    assert kb.select("SELECT (COUNT(?v) AS ?n) WHERE { ap:task_t ap:speedMmS ?v }")[0]["n"] == 1
    kb.set_task_parameters("u", TaskParameters(figurine="figurine_two"))
    assert [t.task for t in kb.all_task_parameters()] == ["t", "u"]
    kb.delete_task("t")
    assert kb.get_task_parameters("t") is None
    assert [t.task for t in kb.all_task_parameters()] == ["u"]


def test_bad_names_are_rejected_with_the_argument_named(kb):
    with pytest.raises(ValueError, match="task name"):
        kb.set_task_parameters("bad name> .", TaskParameters())
    with pytest.raises(ValueError, match="figurine"):
        kb.set_task_parameters("t", TaskParameters(figurine="no such }"))
    with pytest.raises(ValueError, match="needs a figurine"):
        kb.set_task_parameters("fresh", TaskParameters(part="head"))


def test_learned_tasks_survive_restart(tmp_path):
    path = tmp_path / "kb"
    params = TaskParameters(
        figurine="figurine_one", part="outline", speed_mm_s=20, glue_type="continuous"
    )
    with KnowledgeBase.open(path) as kb:
        first = kb.add_learned_task(
            "bear_outline", tmp_path / "m.json", params, n_kernels=25, demonstration="demo.csv"
        )
        kb.add_learned_task("bear_adapted", tmp_path / "m2.json", adapted_from="bear_outline")
    with KnowledgeBase.open(path) as kb:
        tasks = kb.learned_tasks()
    assert [t.name for t in tasks] == ["bear_adapted", "bear_outline"]
    got = tasks[1]
    assert got == first
    assert got.model_path == str(tmp_path / "m.json") and got.n_kernels == 25
    assert got.parameters == params.model_copy(update={"task": "bear_outline"})
    assert tasks[0].adapted_from == "bear_outline" and tasks[0].learned_at.endswith("Z")


def test_relearning_replaces_the_skill(kb, tmp_path):
    kb.add_learned_task("t", "a.json", n_kernels=10)
    kb.add_learned_task("t", "b.json")
    got = kb.get_learned_task("t")
    assert got.model_path.endswith("b.json") and got.n_kernels is None
    with pytest.raises(ValueError, match="adapted_from"):
        kb.add_learned_task("x", "c.json", adapted_from="missing")


def test_glue_level_and_path_length(kb):
    assert kb.glue_level_ml() == 10.0
    kb.set_glue_level_ml(2.5)
    assert kb.glue_level_ml() == 2.5
    with pytest.raises(ValueError, match="level_ml"):
        kb.set_glue_level_ml(99)
    kb.set_path_length_mm("figurine_one", "head", 255.5)
    assert kb.path_length_mm("figurine_one", "head") == 255.5
    with pytest.raises(ValueError, match="not a segment"):
        kb.set_path_length_mm("figurine_one", "tail", 10)


def test_raw_sparql_query_update_and_errors(kb):
    kb.update('INSERT DATA { ap:x rdfs:label "x" }')
    assert kb.ask('ASK { ap:x rdfs:label "x" }')
    assert "<https://w3id.org/apprentice/gluing#x>" in kb.query("CONSTRUCT WHERE { ap:x ?p ?o }")
    with pytest.raises(SparqlError, match="invalid SPARQL query"):
        kb.query("SELEC nothing")
    with pytest.raises(SparqlError, match="invalid SPARQL update"):
        kb.update("INSERT nothing")
    with pytest.raises(SparqlError, match="ASK"):
        kb.ask("SELECT * WHERE { ?s ?p ?o } LIMIT 1")


def test_store_is_locked_while_open(tmp_path):
    with KnowledgeBase.open(tmp_path / "kb"), pytest.raises(StoreUnavailable, match="cannot open"):
        KnowledgeBase.open(tmp_path / "kb")


@pytest.mark.parametrize("on_disk", [True, False])
def test_a_closed_store_says_so_and_releases_its_lock(tmp_path, on_disk):
    kb = KnowledgeBase.open(tmp_path / "kb") if on_disk else KnowledgeBase.in_memory()
    assert kb.figurines()
    kb.close()
    kb.close()  # closing twice is harmless
    for use in (kb.figurines, lambda: kb.update("INSERT DATA { ap:x ap:y ap:z }")):
        with pytest.raises(StoreClosed, match="the knowledge base is closed"):
            use()
    if on_disk:  # the lock went with the store: the directory opens again
        with KnowledgeBase.open(tmp_path / "kb") as again:
            assert again.figurines()


def test_default_locations(monkeypatch, tmp_path):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    monkeypatch.delenv("APPRENTICE_KB", raising=False)
    assert default_home() == tmp_path / "home"
    assert default_store_path() == tmp_path / "home" / "kb"
    monkeypatch.setenv("APPRENTICE_KB", str(tmp_path / "elsewhere"))
    assert default_store_path() == tmp_path / "elsewhere"
    monkeypatch.delenv("APPRENTICE_HOME")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert default_home() == tmp_path / "xdg" / "apprentice"


@settings(max_examples=40, deadline=None)
@given(
    text=st.text(max_size=40),
    number=st.floats(allow_nan=False, allow_infinity=False, min_value=-1e9, max_value=1e9),
)
def test_property_literals_roundtrip_through_the_store(shared_kb, text, number):
    shared_kb.update(
        f"DELETE WHERE {{ ap:prop ?p ?o }} ; INSERT DATA {{ ap:prop rdfs:comment {term(text)} ;"
        f" ap:speedMmS {term(number)} }}"
    )
    row = shared_kb.select("SELECT ?c ?v WHERE { ap:prop rdfs:comment ?c ; ap:speedMmS ?v }")[0]
    assert row["c"] == text
    assert row["v"] == pytest.approx(number, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(
    "module",
    [
        "apprentice.knowledge.store",
        "apprentice.knowledge.recommend",
        "apprentice.knowledge.validation",
    ],
)
def test_module_examples_run(module):
    import doctest
    import importlib

    assert doctest.testmod(importlib.import_module(module)).failed == 0


@settings(max_examples=60, deadline=None)
@given(name=st.text(max_size=20), figurine=st.text(max_size=20), part=st.text(max_size=20))
def test_property_names_are_stored_or_refused_never_injected(shared_kb, name, figurine, part):
    before = shared_kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"]
    try:
        shared_kb.set_task_parameters(name, TaskParameters(figurine=figurine, part=part))
    except ValueError:
        # refused: nothing was written
        assert shared_kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"] == before
        return
    stored = shared_kb.get_task_parameters(name)
    assert stored.task == name and stored.part == part
    shared_kb.delete_task(name)


def test_ontology_properties_are_declared_and_not_punned():
    g = rdflib.Graph().parse(ontology_path(), format="turtle")
    ap = rdflib.Namespace("https://w3id.org/apprentice/gluing#")
    object_props = set(g.subjects(rdflib.RDF.type, rdflib.OWL.ObjectProperty))
    data_props = set(g.subjects(rdflib.RDF.type, rdflib.OWL.DatatypeProperty))
    assert not object_props & data_props
    for _s, p, o in g:
        if not str(p).startswith(str(ap)):
            continue
        if isinstance(o, rdflib.Literal):
            assert p in data_props, f"{p} has a literal value but is not a DatatypeProperty"
        else:
            assert p in object_props, f"{p} links to {o} but is not an ObjectProperty"
