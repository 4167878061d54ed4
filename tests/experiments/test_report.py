"""Tests of the report helpers."""

import json

import numpy as np
import pytest

from apprentice.experiments import report


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (None, "-"),
        (float("nan"), "-"),
        (0, "0"),
        (3, "3"),
        (np.int64(7), "7"),
        (1.23456, "1.23"),
        (2.5e-9, "2.50e-09"),
        (123456.0, "1.23e+05"),
    ],
)
def test_fmt(value, text):
    assert report.fmt(value) == text


def test_md_table():
    table = report.md_table(["a", "b"], [["x", 1.5e-8], ["y", None]])
    assert table.splitlines() == ["| a | b |", "|---|---|", "| x | 1.50e-08 |", "| y | - |"]
    # a bar in a cell would be a column of its own
    piped = report.md_table(["|x| ratio", "b"], [["peak |a|", 1.0]]).splitlines()
    assert piped[0] == "| \\|x\\| ratio | b |" and piped[2] == "| peak \\|a\\| | 1 |"


def test_write_results_turns_nan_into_null_and_arrays_into_lists(tmp_path):
    path = tmp_path / "results.json"
    report.write_results(
        path,
        {
            "a": np.array([1.0, np.nan]),
            "b": {1: np.float64(np.inf)},
            "c": (np.int32(2), np.bool_(True)),
        },
    )
    assert json.loads(path.read_text()) == {"a": [1.0, None], "b": {"1": None}, "c": [2, True]}
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_render_report_contains_every_part():
    s = report.Section(
        "k", "Title", "The claim.", "The verdict.", ["| t |"], ["f.png"], {"x": 1}, ["A note."]
    )
    text = report.render_report("Report", ["Preamble."], [s])
    for part in (
        "# Report",
        "Preamble.",
        "## 1. Title",
        "**Claim.** The claim.",
        "**Verdict.** The verdict.",
        "| t |",
        "![f](f.png)",
        "A note.",
    ):
        assert part in text
