"""The attacks of issue 18 on the REST face, against the real server (``apprentice kb serve``
in a subprocess on a free loopback port, its home and store in a temporary directory).

Each test is one attack and checks that it fails *and* that the server still serves and the
store is as it was.
"""

from __future__ import annotations

import os
import signal
import socket
import stat
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from apprentice.auth import auth_header
from apprentice.knowledge import KnowledgeBase, StoreUnavailable
from apprentice.messages import TaskParameters
from tests.waiting import wait_until

from .netutil import free_port, stop, wait_until_up

COUNT = "SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }"


class Served:
    """``apprentice kb serve`` with its own ``$APPRENTICE_HOME``."""

    def __init__(self, home: Path) -> None:
        self.home = home
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "APPRENTICE_HOME": str(home)}
        env.pop("APPRENTICE_KB", None)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "apprentice.app.cli", "kb", "serve", "--port", str(self.port)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        wait_until_up(self.url + "/health", self.proc, timeout=60)
        self.token = (home / "token").read_text().strip()
        self.auth = auth_header(self.token)

    def get(self, path: str, **kw) -> httpx.Response:
        return httpx.get(self.url + path, timeout=30, **kw)

    def post(self, path: str, **kw) -> httpx.Response:
        return httpx.post(self.url + path, timeout=30, **kw)

    def put(self, path: str, **kw) -> httpx.Response:
        return httpx.put(self.url + path, timeout=30, **kw)

    def triples(self) -> int:
        r = self.get("/sparql", params={"query": COUNT})
        assert r.status_code == 200, r.text
        return int(r.json()["results"]["bindings"][0]["n"]["value"])

    def alive(self) -> bool:
        return self.proc.poll() is None and self.get("/health").status_code == 200

    def close(self) -> str:
        stop(self.proc)
        out = self.proc.stdout.read()
        self.proc.stdout.close()
        return out


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = Served(tmp_path_factory.mktemp("home"))
    yield s
    s.close()


@pytest.fixture
def triples(server):
    """The store's size before the test; checked unchanged after it."""
    before = server.triples()
    yield before
    assert server.alive()
    assert server.triples() == before


def test_the_token_is_made_at_first_start_and_private(server):
    path = server.home / "token"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert len(server.token) >= 40


def test_drop_all_from_a_web_form_fails(server, triples):
    assert triples > 400
    form = {"update": "DROP ALL"}
    # a page of another site: refused for its origin
    r = server.post("/update", data=form, headers={"Origin": "http://evil.example"})
    assert r.status_code == 403
    # the same without an origin (curl): no token
    assert server.post("/update", data=form).status_code == 401
    # even with the token, never as a form
    r = server.post("/update", data=form, headers=server.auth)
    assert r.status_code == 415 and "application/sparql-update" in r.json()["detail"]
    # ... nor as a query parameter
    r = server.post("/update", params=form, headers=server.auth)
    assert r.status_code == 415


def test_updates_need_the_token(server, triples):
    update = {"Content-Type": "application/sparql-update"}
    text = "DELETE WHERE { ?s ?p ?o }"
    assert server.post("/update", content=text, headers=update).status_code == 401
    wrong = {**update, "Authorization": "Bearer " + "x" * 43}
    assert server.post("/update", content=text, headers=wrong).status_code == 401
    ok = server.post(
        "/update",
        content='INSERT DATA { ap:probe rdfs:label "p" }',
        headers={**update, **server.auth},
    )
    assert ok.status_code == 204
    gone = server.post(
        "/update",
        content='DELETE DATA { ap:probe rdfs:label "p" }',
        headers={**update, **server.auth},
    )
    assert gone.status_code == 204


def test_task_writes_need_the_token(server, triples):
    assert server.put("/tasks/t", json={"figurine": "bear"}).status_code == 401
    r = httpx.delete(server.url + "/tasks/t", timeout=30)
    assert r.status_code == 401


def test_dns_rebinding_and_foreign_origins_are_refused(server, triples):
    # a name of the attacker's that resolves to 127.0.0.1
    r = server.get("/tasks", headers={"Host": f"rebind.evil.example:{server.port}"})
    assert r.status_code == 403 and "host" in r.json()["detail"]
    for origin in ("http://evil.example", "null", f"http://127.0.0.1:{server.port + 1}"):
        r = server.get("/sparql", params={"query": COUNT}, headers={"Origin": origin})
        assert r.status_code == 403, origin
    # the server's own origin is fine, under each loopback name
    for host in (f"127.0.0.1:{server.port}", f"localhost:{server.port}"):
        own = {"Host": host, "Origin": f"http://{host}"}
        assert server.get("/sparql", params={"query": COUNT}, headers=own).status_code == 200


def test_service_and_load_are_refused_and_nothing_is_fetched(server, triples):
    with socket.socket() as bait:
        bait.bind(("127.0.0.1", 0))
        bait.listen()
        bait.settimeout(1.0)
        target = f"<http://127.0.0.1:{bait.getsockname()[1]}/x>"
        q = f"SELECT * WHERE {{ SERVICE {target} {{ ?s ?p ?o }} }}"
        r = server.get("/sparql", params={"query": q})
        assert r.status_code == 400 and "SERVICE is not allowed" in r.json()["detail"]
        r = server.post(
            "/update",
            content=f"load {target}",
            headers={"Content-Type": "application/sparql-update", **server.auth},
        )
        assert r.status_code == 400 and "LOAD is not allowed" in r.json()["detail"]
        with pytest.raises(TimeoutError):
            bait.accept()
    # the words themselves are fine as names and in strings
    q = 'SELECT ?load WHERE { BIND("SERVICE LOAD" AS ?load) }'
    assert server.get("/sparql", params={"query": q}).status_code == 200


@pytest.mark.parametrize(
    "query",
    [
        "SELECT * WHERE " + "{" * 2234 + "}" * 2234,  # the 4.5 KB query that crashed the server
        "SELECT * WHERE { FILTER(" + "(" * 5000 + "true" + ")" * 5000 + ") }",
        "SELECT * WHERE { ?s " + "/".join(["^ap:p"] * 5000) + " ?o }",
        "SELECT * WHERE { ?s ap:p " + "( " * 5000 + ")" * 5000 + " }",
        "SELECT * WHERE { FILTER(" + "1+" * 20000 + "1) }",
        "SELECT * WHERE { " + " UNION ".join(["{ ?s ?p ?o }"] * 3000) + " }",
        "SELECT * WHERE { FILTER(" + "!" * 30000 + "true) }",
        "SELECT * WHERE { ?s ?p " + '"' + "x" * 70000 + '" }',  # over the size limit
    ],
    ids=["braces", "parens", "path", "collections", "plus", "union", "not", "size"],
)
def test_queries_that_crashed_the_parser_are_refused_cleanly(server, triples, query):
    r = server.post("/sparql", content=query, headers={"Content-Type": "application/sparql-query"})
    assert r.status_code in (400, 413)
    assert any(w in r.json()["detail"] for w in ("deeper than", "operators", "bytes"))
    assert server.alive()


@pytest.mark.parametrize(
    "query",
    [
        "SELECT * WHERE " + "{" * 32 + "}" * 32,
        "SELECT * WHERE { ?s " + "/".join(["^ap:p"] * 499) + " ?o }",
        "SELECT * WHERE { FILTER(" + "1+" * 499 + "1) }",
        "SELECT * WHERE { " + " UNION ".join(["{ ?s ?p ?o }"] * 100) + " }",
        "SELECT * WHERE { FILTER(" + "!" * 499 + "true) }",
    ],
    ids=["braces", "path", "plus", "union", "not"],
)
def test_the_worst_queries_within_the_limits_run(server, query):
    r = server.post("/sparql", content=query, headers={"Content-Type": "application/sparql-query"})
    assert r.status_code in (200, 400), r.text  # answered or a clean error, never a crash
    assert server.alive()


def test_a_huge_result_is_cut(server, triples):
    q = "SELECT * WHERE { ?a ?b ?c . ?d ?e ?f }"  # ~ 250,000 rows
    r = server.get("/sparql", params={"query": q})
    assert r.status_code == 400 and "more than 100000 results" in r.json()["detail"]


@pytest.mark.parametrize(
    ("body", "why"),
    [
        ({"figurine": "bear", "part": "head", "speed_mm_s": 99999}, "outside every gluing range"),
        ({"speed_mm_s": 1e308}, "outside every gluing range"),
        ({"glue_type": "point", "speed_mm_s": 99999}, "outside the range for point gluing"),
        ({"speed_mm_s": True}, "valid number"),
        ({"figurine": "duck"}, "I do not know the figurine duck"),
        ({"figurine": "bear", "part": "tail"}, "no part called tail"),
        ({"speed": 20}, "Extra inputs"),
    ],
)
def test_put_validates_with_the_dialogues_shapes(server, body, why):
    assert server.put("/tasks/guarded", json={"figurine": "bear"}, headers=server.auth).is_success
    before = server.get("/tasks/guarded").json()
    r = server.put("/tasks/guarded", json=body, headers=server.auth)
    assert r.status_code == 422
    assert why in str(r.json()["detail"])
    assert server.get("/tasks/guarded").json() == before


def test_put_checks_the_merged_task(server):
    auth = server.auth
    assert server.put("/tasks/merged", json={"glue_type": "continuous"}, headers=auth).is_success
    # 45 mm/s is fine for continuous gluing in general, not on the bear's wood (10-40)
    r = server.put("/tasks/merged", json={"figurine": "bear", "speed_mm_s": 45}, headers=auth)
    assert r.status_code == 422 and "on wood" in r.json()["detail"][0]
    r = server.put("/tasks/merged", json={"figurine": "bear", "speed_mm_s": 30}, headers=auth)
    assert r.status_code == 200 and r.json()["speed_mm_s"] == 30


def test_sparql_updates_are_validated_too(server):
    assert server.put("/tasks/raw", json={"figurine": "bear"}, headers=server.auth).is_success
    before = server.triples()
    headers = {"Content-Type": "application/sparql-update", **server.auth}
    for value in ("99999.0", "true", '"fast"'):
        r = server.post(
            "/update", content=f"INSERT DATA {{ ap:task_raw ap:speedMmS {value} }}", headers=headers
        )
        assert r.status_code == 422, value
    assert server.triples() == before
    ok = server.post(
        "/update", content="INSERT DATA { ap:task_raw ap:speedMmS 20.0 }", headers=headers
    )
    assert ok.status_code == 204
    assert server.get("/tasks/raw").json()["speed_mm_s"] == 20.0


def test_the_remote_store_backend_sends_the_token(server):
    with KnowledgeBase.remote(server.url + "/sparql", token=server.token) as kb:
        kb.set_task_parameters("remote", TaskParameters(figurine="rabbit"))
        assert kb.get_task_parameters("remote").figurine == "figurine_two"
    with (
        KnowledgeBase.remote(server.url + "/sparql") as kb,
        pytest.raises(StoreUnavailable, match="401"),
    ):
        kb.update('INSERT DATA { ap:x rdfs:label "x" }')


def test_a_body_over_the_limit_is_refused(server, triples):
    r = server.post(
        "/update",
        content=b"#" * (2 * 1024 * 1024),
        headers={"Content-Type": "application/sparql-update", **server.auth},
    )
    assert r.status_code == 413


@pytest.mark.slow
def test_slow_queries_leave_health_answered_and_sigterm_stops_the_server(tmp_path):
    s = Served(tmp_path / "home")
    slow = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"  # ~10^8 joins
    try:
        with ThreadPoolExecutor(45) as pool:
            answers = [pool.submit(s.get, "/sparql", params={"query": slow}) for _ in range(45)]
            # the server is saturated once those it cannot take are answered "busy" at once
            wait_until(lambda: sum(a.done() for a in answers) >= 35, "the busy answers", 60)
            health = []
            for _ in range(5):
                start = time.monotonic()
                assert s.get("/health").status_code == 200
                health.append(time.monotonic() - start)
                time.sleep(0.5)
            statuses = sorted(a.result(timeout=60).status_code for a in answers)
        assert max(health) < 2.0, health
        # two run, eight wait; the rest are told at once that the server is busy
        assert statuses.count(503) >= 35 and set(statuses) <= {200, 400, 503}
    finally:
        s.proc.send_signal(signal.SIGTERM)
        start = time.monotonic()
        s.proc.wait(timeout=20)
        took = time.monotonic() - start
        s.proc.stdout.close()
    assert took < 10, f"SIGTERM took {took:.1f} s"
