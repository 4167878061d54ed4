"""Fixtures of the station's tests: a knowledge base with the bear learned, and running
stations (``apprentice station`` in a process of its own, on free ports)."""

from __future__ import annotations

from pathlib import Path

import pytest

import dmpplus
from apprentice.knowledge import KnowledgeBase
from apprentice.messages import TaskParameters
from apprentice.skills import RecordedDemonstrations, task_name
from tests.station.server import StationProcess

#: A sentence that sets every parameter of gluing the learned bear (the dialogue then asks
#: "Shall I glue ...?" before the arm moves).
GLUE_THE_BEAR = "glue the outline of the bear at 20 millimetres per second with a continuous bead"


def learned_bear_home(home: Path) -> Path:
    """A home whose knowledge base knows the bear (learned from a demonstration traced along its
    outline); returns the store's directory."""
    store = home / "kb"
    demo = RecordedDemonstrations.synthetic().record("figurine_one")
    model = dmpplus.select_n_kernels(demo.t, demo.position, phi=0.05, decay="linear")
    models = home / "models"
    models.mkdir(parents=True, exist_ok=True)
    path = models / "glue_figurine_one.json"
    model.save(path)
    kb = KnowledgeBase.open(store)
    try:
        kb.add_learned_task(
            task_name("figurine_one"),
            path,
            TaskParameters(task=task_name("figurine_one"), figurine="figurine_one"),
            n_kernels=int(model.n_kernels_),
        )
    finally:
        kb.close()
    return store


@pytest.fixture(scope="module")
def bear_station(tmp_path_factory):
    """A station without camera or speech whose knowledge base knows the bear."""
    home = tmp_path_factory.mktemp("station-home")
    store = learned_bear_home(home)
    with StationProcess(home, "--store", str(store), "--no-camera", "--no-speech") as station:
        yield station
