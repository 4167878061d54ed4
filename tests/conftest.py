"""Shared test configuration: hypothesis profiles for local runs and CI, the log file and the
user's directory of the test session."""

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "dev", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def _session_environ(name: str, path: Path):
    """Set the environment variable ``name`` to ``path`` for the test session (subprocesses
    inherit it), then restore it."""
    before = os.environ.get(name)
    os.environ[name] = str(path)
    yield path
    if before is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = before


@pytest.fixture(scope="session", autouse=True)
def log_file(tmp_path_factory):
    """The ``apprentice`` commands the tests run log into a file of the test session (not the
    user's ``$APPRENTICE_HOME``); subprocesses inherit it."""
    path = tmp_path_factory.mktemp("logs") / "apprentice.log"
    yield from _session_environ("APPRENTICE_LOG", path)


@pytest.fixture(scope="session", autouse=True)
def apprentice_home(tmp_path_factory):
    """``$APPRENTICE_HOME`` of the test session: what a test leaves where it does not name a
    directory of its own (the robot's models of ``apprentice serve --units robot``, a server's
    token, rebuilt speech models) goes there, not into the user's ``~/.local/share/apprentice``."""
    yield from _session_environ("APPRENTICE_HOME", tmp_path_factory.mktemp("home"))
