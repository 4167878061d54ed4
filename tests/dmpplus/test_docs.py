"""The doctests of every dmpplus module, and the code of docs/dmpplus.md, run as written."""

import doctest
import importlib
import pkgutil
import re
import tempfile
from pathlib import Path

import pytest

import dmpplus

DOC = Path(__file__).resolve().parents[2] / "docs" / "dmpplus.md"
MODULES = sorted(m.name for m in pkgutil.iter_modules(dmpplus.__path__, "dmpplus."))


@pytest.fixture(autouse=True)
def temporary_files_in_tmp_path(tmp_path, monkeypatch):
    """The examples make their files with ``tempfile.mkdtemp()``, as a reader would: here they
    go into the test's own directory, which pytest removes, instead of piling up in /tmp."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))


@pytest.mark.parametrize("name", ["dmpplus", *MODULES])
def test_doctests_pass(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_the_public_api_has_examples():
    finder = doctest.DocTestFinder()
    examples = sum(
        len(test.examples)
        for name in MODULES
        for test in finder.find(importlib.import_module(name))
    )
    assert examples >= 10


def test_the_code_of_the_guide_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.DOTALL)
    assert len(blocks) >= 6
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)  # one session, as a reader runs it
    printed = capsys.readouterr().out
    assert "not fitted yet: weights_ is set by fit" in printed
    assert "29 [13 14 15]" in printed
