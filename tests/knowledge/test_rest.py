"""The REST face on a real store, through FastAPI's TestClient (real HTTP semantics via httpx)."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from apprentice.auth import auth_header
from apprentice.knowledge.rest import create_app

TOKEN = "test-token-0123456789abcdef"


@pytest.fixture
def client(kb):
    app = create_app(kb, token=TOKEN)
    with TestClient(app, base_url="http://127.0.0.1:8765", headers=auth_header(TOKEN)) as c:
        yield c


def test_health(client, kb):
    assert client.get("/health").json() == {"status": "ok", "store": kb.location}


def test_sparql_query_three_ways(client):
    q = "SELECT ?name WHERE { ?f a ap:Figurine ; ap:name ?name } ORDER BY ?name"
    for response in (
        client.get("/sparql", params={"query": q}),
        client.post("/sparql", content=q, headers={"Content-Type": "application/sparql-query"}),
        client.post("/sparql", data={"query": q}),
    ):
        assert response.status_code == 200
        assert response.headers["content-type"].startswith("application/sparql-results+json")
        names = [b["name"]["value"] for b in response.json()["results"]["bindings"]]
        assert names == ["figurine_one", "figurine_two"]
    ask = client.get("/sparql", params={"query": "ASK { ap:iiwa14 ap:hasTool ap:glue_head }"})
    assert ask.json()["boolean"] is True
    construct = client.get("/sparql", params={"query": "CONSTRUCT WHERE { ap:glue_head ?p ?o }"})
    assert construct.headers["content-type"].startswith("application/n-triples")
    assert "<https://w3id.org/apprentice/gluing#glue_cartridge>" in construct.text


def test_sparql_errors_are_400_with_reason(client):
    bad = client.get("/sparql", params={"query": "SELECT WHERE"})
    assert bad.status_code == 400 and "invalid SPARQL query" in bad.json()["detail"]
    assert client.post("/sparql").status_code == 400
    bad_update = {"Content-Type": "application/sparql-update"}
    assert client.post("/update", content="DROP NONSENSE", headers=bad_update).status_code == 400


def test_update_then_query(client, kb):
    r = client.post(
        "/update",
        content='INSERT DATA { ap:x rdfs:label "x" }',
        headers={"Content-Type": "application/sparql-update"},
    )
    assert r.status_code == 204
    assert kb.ask('ASK { ap:x rdfs:label "x" }')


def test_task_parameters_get_put_delete(client):
    assert client.get("/tasks/t").status_code == 404
    r = client.put("/tasks/t", json={"figurine": "the bear", "part": "head", "glue_type": "point"})
    assert r.status_code == 200 and r.json()["figurine"] == "figurine_one"
    r = client.put("/tasks/t", json={"speed_mm_s": 15})
    assert r.json() == {
        "task": "t",
        "figurine": "figurine_one",
        "part": "head",
        "speed_mm_s": 15.0,
        "glue_type": "point",
        "point_spacing_mm": None,
    }
    assert [t["task"] for t in client.get("/tasks").json()] == ["t"]
    assert client.put("/tasks/t", json={"speed_mm_s": -3}).status_code == 422
    assert client.put("/tasks/bad%20name", json={}).status_code == 400
    assert client.delete("/tasks/t").status_code == 204
    assert client.delete("/tasks/t").status_code == 404


def test_learned_tasks(client, kb, tmp_path):
    kb.add_learned_task("bear", tmp_path / "bear.json", n_kernels=12)
    (task,) = client.get("/learned").json()
    assert task["name"] == "bear" and task["n_kernels"] == 12
    assert client.get("/learned/bear").json()["model_path"] == str(tmp_path / "bear.json")
    assert client.get("/learned/none").status_code == 404


def test_validate(client):
    good = {"figurine": "figurine_one", "part": "head", "speed_mm_s": 20, "glue_type": "continuous"}
    assert client.post("/validate", json=good).json() == {"ok": True, "violations": []}
    report = client.post("/validate", json={**good, "speed_mm_s": 90}).json()
    assert not report["ok"]
    (v,) = report["violations"]
    assert v["code"] == "speed_out_of_range" and v["params"]["max_mm_s"] == 40.0
    assert v["text"].startswith("90 millimetres per second is outside")
    partial = client.post("/validate", params={"complete": "false"}, json={"part": "head"})
    assert partial.json()["ok"] is True
    assert client.post("/validate", json={"glue_type": "spray"}).status_code == 422


def test_recommend(client):
    r = client.get("/recommend", params={"glue_type": "point", "figurine": "figurine_two"}).json()
    assert [(x["parameter"], x["value"], x["material"]) for x in r] == [
        ("speed_mm_s", 20.0, "plastic"),
        ("point_spacing_mm", 6.0, "plastic"),
    ]
    assert client.get("/recommend", params={"glue_type": "glitter"}).status_code == 422


def test_figurines(client):
    names = [(f["name"], f["material"]) for f in client.get("/figurines").json()]
    assert names == [("figurine_one", "wood"), ("figurine_two", "plastic")]
