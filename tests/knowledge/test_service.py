"""The knowledge base of one process read from another over the bus (Zenoh, loopback)."""

from __future__ import annotations

import asyncio

import pytest

from apprentice.bus import Bus
from apprentice.knowledge import KnowledgeBase
from apprentice.knowledge.backends import SparqlError, StoreUnavailable
from apprentice.knowledge.service import BusBackend, KnowledgeService
from apprentice.messages import TaskParameters
from apprentice.zenoh_transport import ZenohTransport
from tests.knowledge.netutil import free_port


def test_another_process_reads_the_owned_store_through_the_unit(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    owner = KnowledgeBase.open(tmp_path / "kb")
    owner.set_task_parameters("glue_bear", TaskParameters(figurine="figurine_one", speed_mm_s=20.0))
    with pytest.raises(StoreUnavailable):  # the store is locked by its owner
        KnowledgeBase.open(tmp_path / "kb")
    ready, done = asyncio.Event(), asyncio.Event()

    async def serve():
        async with Bus(ZenohTransport(listen=[endpoint])) as bus, KnowledgeService(bus, owner):
            ready.set()
            await done.wait()

    def read() -> tuple:
        with KnowledgeBase(BusBackend([endpoint])) as kb:
            task = kb.get_task_parameters("glue_bear")
            with pytest.raises(SparqlError):
                kb.query("SELECT nonsense")
            with pytest.raises(StoreUnavailable, match="read-only"):
                kb.set_task_parameters("other", TaskParameters(figurine="figurine_two"))
            return task, kb.figurines()

    async def main():
        server = asyncio.ensure_future(serve())
        await ready.wait()
        try:
            return await asyncio.to_thread(read)
        finally:
            done.set()
            await server

    try:
        task, figurines = asyncio.run(asyncio.wait_for(main(), 60))
    finally:
        owner.close()
    assert task.figurine == "figurine_one" and task.speed_mm_s == 20.0
    assert figurines == KnowledgeBase.in_memory().figurines()
