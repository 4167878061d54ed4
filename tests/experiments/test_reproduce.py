"""End-to-end tests of ``apprentice reproduce`` on reduced subsets."""

import json

import pytest

import dmpplus
from apprentice.app import cli
from apprentice.experiments import peers

SURGERY = hasattr(dmpplus, "join") and hasattr(dmpplus, "insert")


def run(tmp_path, *extra):
    out = tmp_path / "out"
    rc = cli.main(["reproduce", "--out", str(out), "--no-progress", *extra])
    return rc, out


def test_missing_peers_are_reported_and_the_run_goes_on(tmp_path, monkeypatch):
    monkeypatch.setattr(
        peers, "available_peers", lambda: {"movement_primitives": None, "pydmps": None}
    )
    rc, out = run(
        tmp_path,
        "--limit",
        "6",
        "--rates",
        "100",
        "--pairs",
        "4",
        "--cases",
        "4",
        "--sweep-chars",
        "2",
        "--phis",
        "1e-6",
    )
    text = (out / "report.md").read_text()
    assert "Peers not installed (skipped): movement_primitives, pydmps." in text
    results = json.loads((out / "results.json").read_text())
    assert results["missing_peers"] == ["movement_primitives", "pydmps"]
    assert set(results["accuracy"]["per_rate"]["100Hz"]["methods"]) == {
        "dmpplus_linear",
        "dmpplus_exponential",
        "classic",
    }
    assert "Not installed, so not measured: movement_primitives, pydmps." in text
    assert rc == (0 if SURGERY else 1)


@pytest.mark.slow
def test_reproduce_on_a_subset(tmp_path):
    rc, out = run(tmp_path, "--limit", "30", "--pairs", "20", "--cases", "12", "--sweep-chars", "6")
    results = json.loads((out / "results.json").read_text())
    text = (out / "report.md").read_text()
    for key in ("accuracy", "kernels_sweep", "joining", "insertion", "choosing_n", "speed"):
        assert results[key]["verdict"] and results[key]["verdict"] in text
    for png in ("fig2_accuracy.png", "mse_vs_kernels.png", "choosing_n.png"):
        assert (out / png).stat().st_size > 5000 and f"({png})" in text
    assert results["n_characters"] == 30 and results["rates_hz"] == [100.0, 50.0]
    assert len(results["accuracy"]["per_character"]["50Hz"]["dmpplus_linear"]) == 30
    assert "within the 180 s budget" in text or "over the 180 s budget" in text
    if SURGERY:
        assert rc == 0
        assert (out / "fig3_join.png").exists() and (out / "fig6_insert.png").exists()
        assert results["joining"]["n_pairs"] + results["joining"]["n_failed"] == 20
    else:
        assert rc == 1 and "Could not be run here" in results["joining"]["verdict"]


def test_only_runs_the_experiments_asked_and_those_they_need(tmp_path, capsys):
    rc, out = run(tmp_path, "--only", "joining", "--limit", "6", "--pairs", "4", "--rates", "100")
    results = json.loads((out / "results.json").read_text())
    assert rc == 0 and "joining" in results
    assert not {"accuracy", "insertion", "speed"} & set(results)
    text = (out / "report.md").read_text()
    assert results["joining"]["verdict"] in text and "Fig. 2" not in text
    assert "floor / batch" in text and "kernel layout" in text


def test_only_names_every_experiment_and_refuses_another(tmp_path, capsys):
    from apprentice.experiments.reproduce import SECTIONS, _wanted

    assert _wanted(["speed"]) == {"speed", "accuracy", "kernels_sweep"}
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert all(key in help_text for key in SECTIONS)
    rc = cli.main(["reproduce", "--out", str(tmp_path / "o"), "--only", "joinning"])
    assert rc != 0
    assert (
        "--only: no experiment 'joinning'; the experiments are accuracy" in capsys.readouterr().err
    )
