"""Fixtures of the knowledge-base tests: real stores in temporary directories."""

from __future__ import annotations

import pytest

from apprentice.knowledge.store import KnowledgeBase


@pytest.fixture
def kb(tmp_path):
    """A fresh persistent knowledge base in a temporary directory."""
    with KnowledgeBase.open(tmp_path / "kb") as base:
        yield base


@pytest.fixture(scope="module")
def shared_kb():
    """An in-memory knowledge base shared by the read-only tests of a module."""
    base = KnowledgeBase.in_memory()
    yield base
    base.close()
