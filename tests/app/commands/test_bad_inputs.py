"""Every bad input of ``apprentice fit`` is one clear line, exit status 2, never a traceback.

The corpus is ``tests/data/bad_inputs/cases.json`` (issue 18). Each case runs through the real
``apprentice`` command in its own process; a faster twin runs the same cases in this process.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from apprentice.app.cli import main

CORPUS = Path(__file__).parents[2] / "data" / "bad_inputs"
CASES = json.loads((CORPUS / "cases.json").read_text(encoding="utf-8"))
LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d+ (DEBUG|INFO) ")


def _fill(text: str, tmp: Path) -> str:
    return text.replace("{dir}", str(CORPUS)).replace("{tmp}", str(tmp))


def _check(stderr: str, case: dict, tmp: Path) -> None:
    assert "Traceback" not in stderr
    lines = [line for line in stderr.splitlines() if not LOG_LINE.match(line)]
    assert len(lines) == 1, lines
    # ``{number}`` stands for a figure of the numerics (a best MSE), not of the message
    expected = re.escape(_fill(case["message"], tmp)).replace(r"\{number\}", r"[-+0-9.e]+")
    assert re.fullmatch(expected, lines[0]), (lines[0], case["message"])
    assert not (tmp / "m.json").exists(), "a bad input wrote a model"


def test_the_corpus_is_complete():
    names = [c["name"] for c in CASES]
    assert len(names) == len(set(names)) >= 44
    assert all(c["message"].startswith("apprentice: error: ") for c in CASES)
    used = {Path(a).name for c in CASES for a in c["args"] if a.startswith("{dir}/")}
    assert used == {p.name for p in CORPUS.glob("*.csv")} | {"no_such_file.csv"}


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_bad_input_through_the_real_command(case, tmp_path):
    args = [_fill(a, tmp_path) for a in case["args"]]
    result = subprocess.run(
        [sys.executable, "-m", "apprentice.app.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2, result.stderr
    _check(result.stderr, case, tmp_path)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_bad_input_in_process(case, tmp_path, capsys):
    args = [_fill(a, tmp_path) for a in case["args"]]
    try:
        status = main(args)
    except SystemExit as exc:  # argparse's usage errors
        status = exc.code
    assert status == 2
    _check(capsys.readouterr().err, case, tmp_path)
