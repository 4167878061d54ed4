"""Remote mode: the knowledge base on a real Oxigraph SPARQL 1.1 server started by the test.

The server is the ``oxigraph`` binary of the ``oxigraph`` package (pip extra ``server``), run on a
free loopback port with its data in a temporary directory.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from apprentice.knowledge import KnowledgeBase, SparqlError, StoreUnavailable
from apprentice.knowledge.recommend import recommend
from apprentice.knowledge.rest import create_app
from apprentice.knowledge.validation import Validator
from apprentice.messages import TaskParameters

from .netutil import free_port, stop, wait_until_up


def _oxigraph() -> str:
    beside = Path(sys.executable).with_name("oxigraph")
    found = str(beside) if beside.exists() else shutil.which("oxigraph")
    if found is None:
        pytest.skip(
            "the oxigraph server binary is not installed (pip install 'apprentice[server]')"
        )
    return found


class Server:
    """``oxigraph serve`` on a loopback port, restartable on the same data directory."""

    def __init__(self, location: Path):
        self.binary = _oxigraph()
        self.location = location
        self.port = free_port()
        self.proc: subprocess.Popen | None = None

    @property
    def query_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/query"

    def start(self) -> None:
        self.proc = subprocess.Popen(
            [
                self.binary,
                "serve",
                "--location",
                str(self.location),
                "--bind",
                f"127.0.0.1:{self.port}",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        wait_until_up(f"http://127.0.0.1:{self.port}/", self.proc)

    def stop(self) -> None:
        if self.proc is not None:
            stop(self.proc)
            self.proc.stdout.close()
            self.proc = None


@pytest.fixture
def server(tmp_path):
    s = Server(tmp_path / "server-data")
    s.start()
    yield s
    s.stop()


@pytest.mark.slow
def test_remote_store_loads_ontology_and_persists_across_server_restart(server, tmp_path):
    with KnowledgeBase.remote(server.query_url) as kb:
        assert kb.resolve_figurine("the bear") == "figurine_one"
        kb.add_learned_task(
            "remote_task",
            tmp_path / "m.json",
            TaskParameters(
                figurine="figurine_two",
                part="head",
                glue_type="point",
                speed_mm_s=12,
                point_spacing_mm=6,
            ),
            n_kernels=9,
        )
        n = kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"]
    server.stop()
    server.start()
    with KnowledgeBase.remote(server.query_url) as kb:
        # not loaded twice, and the learned task survived the server restart
        assert kb.select("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }")[0]["n"] == n
        task = kb.get_learned_task("remote_task")
        assert task.n_kernels == 9 and task.parameters.point_spacing_mm == 6


@pytest.mark.slow
def test_validation_recommendation_and_rest_over_the_remote_store(server):
    with KnowledgeBase.remote(server.query_url) as kb:
        validator = Validator(kb)
        good = TaskParameters(
            figurine="figurine_one", part="head", glue_type="continuous", speed_mm_s=20
        )
        assert validator.validate(good).ok
        report = validator.validate(good.model_copy(update={"speed_mm_s": 70}))
        assert [v.code for v in report.violations] == ["speed_out_of_range"]
        assert recommend(kb, "point", figurine="rabbit")[1].value == 6.0
        app = create_app(kb, validator, token="remote-test-token-0123")
        headers = {"Authorization": "Bearer remote-test-token-0123"}
        with TestClient(app, base_url="http://127.0.0.1", headers=headers) as client:
            assert client.put("/tasks/t", json={"figurine": "bear"}).status_code == 200
            r = client.get("/sparql", params={"query": "SELECT ?t WHERE { ?t a ap:GluingTask }"})
            assert len(r.json()["results"]["bindings"]) == 1
            assert client.get("/sparql", params={"query": "SELEC"}).status_code == 400


@pytest.mark.slow
def test_remote_errors(server):
    with KnowledgeBase.remote(server.query_url) as kb:
        with pytest.raises(SparqlError, match="rejected"):
            kb.query("SELEC")
        with pytest.raises(SparqlError, match="rejected"):
            kb.update("INSERT NOTHING")
    server.stop()
    with pytest.raises(StoreUnavailable, match="unreachable"):
        KnowledgeBase.remote(server.query_url)
    with pytest.raises(ValueError, match="http"):
        KnowledgeBase.remote("ftp://example.org/sparql")


@pytest.mark.slow
def test_cli_against_the_server(server, capsys):
    from apprentice.app.cli import main

    assert main(["kb", "--endpoint", server.query_url, "set", "x", "--figurine", "bear"]) == 0
    assert main(["kb", "--endpoint", server.query_url, "tasks"]) == 0
    assert "x     figurine_one" in capsys.readouterr().out
