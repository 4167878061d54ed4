"""What SPARQL the knowledge base refuses from outside (``guard.check_sparql``), and that the bus
service refuses it too."""

from __future__ import annotations

import pytest

from apprentice.bus import Bus
from apprentice.knowledge.guard import MAX_DEPTH, MAX_OPERATORS, SparqlRefused, check_sparql
from apprentice.knowledge.service import KnowledgeService, SparqlQuery


@pytest.mark.parametrize(
    "text",
    [
        "SELECT ?load ?service WHERE { ?s ap:load ?load ; ap:service ?service }",
        'SELECT * WHERE { ?s rdfs:label "SERVICE <http://x> LOAD ' + "{" * 40 + '" }',
        "SELECT * WHERE { ?s ?p <urn:load:service> } # LOAD <http://x> SERVICE",
        'SELECT * WHERE { ?s ?p """a { ( [ \\""" LOAD""" }',
        "PREFIX service: <urn:s#> SELECT * WHERE { ?s service:load ?o }",
        'SELECT * WHERE { ?s ?p "x"@load }',
        "SELECT * WHERE " + "{" * MAX_DEPTH + "}" * MAX_DEPTH,
        "SELECT * WHERE { FILTER(?x < 3 && ?y > 2) }",
    ],
)
def test_ordinary_queries_pass(text):
    check_sparql(text)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("SELECT * WHERE { SERVICE <http://x/> { ?s ?p ?o } }", "SERVICE is not allowed"),
        ("select * where { service silent <http://x/> { ?s ?p ?o } }", "SERVICE is not allowed"),
        ("LOAD <http://x/data.ttl>", "LOAD is not allowed"),
        ("SELECT * WHERE " + "{" * (MAX_DEPTH + 1) + "}" * (MAX_DEPTH + 1), "deeper than 32"),
        ("SELECT * WHERE { ?s ?p " + "( " * 40 + ")" * 40 + " }", "deeper than 32"),
        ("ASK { ?s " + "/".join(["ap:p"] * (MAX_OPERATORS + 2)) + " ?o }", "more than 500"),
    ],
)
def test_dangerous_queries_are_refused(text, why):
    with pytest.raises(SparqlRefused, match=why) as caught:
        check_sparql(text, update=text.startswith("LOAD"))
    assert caught.value.status == 400


def test_size_limits():
    with pytest.raises(SparqlRefused) as caught:
        check_sparql("ASK {}" + " " * 70_000)
    assert caught.value.status == 413
    check_sparql("INSERT DATA { <urn:a> <urn:b> " + '"' + "x" * 500_000 + '" }', update=True)


def test_the_bus_service_refuses_what_the_rest_face_refuses(shared_kb):
    service = KnowledgeService(Bus(), shared_kb)
    crash = service.answer(SparqlQuery(sparql="SELECT * WHERE " + "{" * 2234 + "}" * 2234))
    assert crash.kind == "error" and "deeper than 32" in crash.error
    fetch = service.answer(SparqlQuery(sparql="SELECT * WHERE { SERVICE <http://x/> {} }"))
    assert fetch.kind == "error" and "SERVICE" in fetch.error
    ok = service.answer(SparqlQuery(sparql="ASK { ?s ?p ?o }"))
    assert ok.kind == "json" and '"boolean": true' in ok.results
