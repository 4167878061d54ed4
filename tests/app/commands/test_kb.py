"""``apprentice kb`` through the real command-line entry point, on stores in temporary dirs."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import httpx
import pytest

from apprentice.app.cli import main
from tests.knowledge.netutil import free_port, stop, wait_until_up


@pytest.fixture
def kb_args(tmp_path):
    return ["kb", "--store", str(tmp_path / "kb")]


def test_query_prints_a_table(kb_args, capsys):
    q = "SELECT ?name ?m WHERE { ?f a ap:Figurine ; ap:name ?name ; ap:madeOf ?m } ORDER BY ?name"
    assert main([*kb_args, "query", q]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["name", "m"]
    assert lines[1].split() == ["figurine_one", "ap:Wood"]
    assert lines[-1] == "(2 rows)"


def test_query_json_and_ask(kb_args, capsys):
    assert main([*kb_args, "query", "--json", "SELECT ?x WHERE { BIND(1 AS ?x) }"]) == 0
    assert json.loads(capsys.readouterr().out)["results"]["bindings"][0]["x"]["value"] == "1"
    assert main([*kb_args, "query", "ASK { ap:iiwa14 a ap:Robot }"]) == 0
    assert capsys.readouterr().out.strip() == "yes"


def test_bad_sparql_exits_2_with_the_reason(kb_args, capsys):
    assert main([*kb_args, "query", "SELEC"]) == 2
    assert "invalid SPARQL query: error at 1:" in capsys.readouterr().err


def test_validate_explains_and_sets_exit_status(kb_args, capsys):
    args = [*kb_args, "validate", "--speed", "30", "--glue", "point", "--part", "head"]
    assert main(args) == 1
    out = capsys.readouterr().out
    assert "[missing_parameter] I still need to know which figurine to glue." in out
    assert main([*args, "--figurine", "bear", "--spacing", "8"]) == 0
    assert capsys.readouterr().out.startswith("valid:")
    assert main([*args, "--figurine", "bear", "--spacing", "8", "--speed", "99", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert [v["code"] for v in report["violations"]] == ["speed_out_of_range"]
    assert main([*kb_args, "validate", "--speed", "99", "--glue", "point", "--partial"]) == 1


def test_set_tasks_and_validate_a_stored_task(kb_args, capsys):
    assert (
        main(
            [
                *kb_args,
                "set",
                "demo",
                "--figurine",
                "rabbit",
                "--part",
                "outline",
                "--glue",
                "continuous",
                "--speed",
                "30",
            ]
        )
        == 0
    )
    assert main([*kb_args, "tasks"]) == 0
    out = capsys.readouterr().out
    assert "demo  figurine_two  outline  30.0" in out
    assert main([*kb_args, "validate", "--task", "demo"]) == 0
    assert main([*kb_args, "validate", "--task", "demo", "--speed", "60"]) == 1
    assert main([*kb_args, "validate", "--task", "nothing"]) == 2


def test_recommend(kb_args, capsys):
    assert main([*kb_args, "recommend", "--glue", "point"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "speed_mm_s: 20 mm/s for point gluing (admissible 5 to 40 mm/s)",
        "point_spacing_mm: 8 mm for point gluing (admissible 3 to 20 mm)",
    ]
    assert (
        main([*kb_args, "recommend", "--glue", "continuous", "--figurine", "bear", "--json"]) == 0
    )
    assert json.loads(capsys.readouterr().out)[0]["value"] == 20.0


def test_default_store_comes_from_apprentice_home(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    monkeypatch.delenv("APPRENTICE_KB", raising=False)
    assert main(["kb", "figurines"]) == 0
    assert (tmp_path / "home" / "kb").is_dir()


@pytest.mark.slow
def test_serve_answers_http(tmp_path):
    port = free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "apprentice.app.cli",
            "kb",
            "--store",
            str(tmp_path / "kb"),
            "serve",
            "--port",
            str(port),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "APPRENTICE_HOME": str(tmp_path / "home")},  # its token goes there
    )
    try:
        wait_until_up(f"http://127.0.0.1:{port}/health", proc)
        r = httpx.get(f"http://127.0.0.1:{port}/recommend", params={"glue_type": "continuous"})
        assert r.status_code == 200 and r.json()[0]["value"] == 25.0
    finally:
        stop(proc)


def test_add_figurine_then_tasks_pages_and_filters(kb_args, tmp_path, capsys):
    from apprentice.knowledge import KnowledgeBase
    from tests.app.test_new_workpiece import cat_outline

    outline = tmp_path / "cat.json"
    outline.write_text(json.dumps(cat_outline()))
    add = [*kb_args, "add-figurine", "cat", "--outline", str(outline), "--material", "wood"]
    assert main([*add, "--alias", "kitty"]) == 0
    assert "added cat (wood; body 350 mm, head" in capsys.readouterr().out
    for i in range(12):
        figurine = "kitty" if i % 3 == 0 else "bear"
        assert main([*kb_args, "set", f"t{i:02d}", "--figurine", figurine, "--speed", "20"]) == 0
    capsys.readouterr()
    assert main([*kb_args, "tasks", "--figurine", "cat", "--limit", "2", "--offset", "1"]) == 0
    captured = capsys.readouterr()
    assert [line.split()[0] for line in captured.out.splitlines()[1:-1]] == ["t03", "t06"]
    assert "tasks 2-3 of 4; --offset 3 for more" in captured.err
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        assert kb.resolve_figurine("kitty") == "cat" and kb.figurine_geometry("cat")


def test_add_figurine_with_a_bad_outline_says_why_in_one_line(kb_args, tmp_path, capsys):
    outline = tmp_path / "open.json"
    outline.write_text(json.dumps({"segments": [{"name": "a", "points": [[0, 0], [50, 0]]}]}))
    add = [*kb_args, "add-figurine", "blob", "--outline", str(outline), "--material", "wood"]
    assert main(add) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "closed" in err
