"""Shared test configuration: hypothesis profiles for local runs and CI, the log file."""

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "dev", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session", autouse=True)
def log_file(tmp_path_factory):
    """The ``apprentice`` commands the tests run log into a file of the test session (not the
    user's ``$APPRENTICE_HOME``); subprocesses inherit it."""
    before = os.environ.get("APPRENTICE_LOG")
    path = tmp_path_factory.mktemp("logs") / "apprentice.log"
    os.environ["APPRENTICE_LOG"] = str(path)
    yield path
    if before is None:
        os.environ.pop("APPRENTICE_LOG", None)
    else:
        os.environ["APPRENTICE_LOG"] = before
