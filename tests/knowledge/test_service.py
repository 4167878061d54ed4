"""The knowledge base of one process read from another over the bus (Zenoh, loopback)."""

from __future__ import annotations

import asyncio
import time

import pytest

from apprentice.bus import Bus
from apprentice.knowledge import KnowledgeBase
from apprentice.knowledge.backends import SparqlError, StoreUnavailable
from apprentice.knowledge.service import (
    UPDATE_SERVICE,
    BusBackend,
    KnowledgeService,
    SparqlQuery,
    SparqlUpdate,
)
from apprentice.messages import TaskParameters
from apprentice.zenoh_transport import ZenohTransport
from tests.knowledge.netutil import free_port

TOKEN = "a-shared-secret-of-the-test-0123456789"
INSERT = "INSERT DATA { <urn:a> <urn:b> <urn:c> }"
ASK = "ASK { <urn:a> <urn:b> <urn:c> }"


def test_another_process_reads_the_owned_store_through_the_unit(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    owner = KnowledgeBase.open(tmp_path / "kb")
    owner.set_task_parameters("glue_bear", TaskParameters(figurine="figurine_one", speed_mm_s=20.0))
    with pytest.raises(StoreUnavailable):  # the store is locked by its owner
        KnowledgeBase.open(tmp_path / "kb")
    ready, done = asyncio.Event(), asyncio.Event()

    async def serve():
        async with (
            Bus(ZenohTransport(listen=[endpoint])) as bus,
            KnowledgeService(bus, owner, token=TOKEN),
        ):
            ready.set()
            await done.wait()

    def read() -> tuple:
        with KnowledgeBase(BusBackend([endpoint])) as kb:
            task = kb.get_task_parameters("glue_bear")
            with pytest.raises(SparqlError):
                kb.query("SELECT nonsense")
            with pytest.raises(StoreUnavailable, match="refused: the request is not signed"):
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


def test_a_signed_update_over_the_bus_is_applied_and_an_unsigned_one_refused(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    owner = KnowledgeBase.open(tmp_path / "kb")
    ready, done = asyncio.Event(), asyncio.Event()

    async def serve():
        async with (
            Bus(ZenohTransport(listen=[endpoint])) as bus,
            KnowledgeService(bus, owner, token=TOKEN) as service,
        ):
            ready.set()
            await done.wait()
            return service.refused

    def write() -> None:
        with KnowledgeBase(BusBackend([endpoint], token=TOKEN)) as kb:
            kb.set_task_parameters("glue_cat", TaskParameters(figurine="figurine_two"))
            assert kb.get_task_parameters("glue_cat").figurine == "figurine_two"
        with KnowledgeBase(BusBackend([endpoint], token="another-users-token-0123456789")) as kb:
            with pytest.raises(StoreUnavailable, match="refused: the request's signature"):
                kb.set_task_parameters("glue_dog", TaskParameters(figurine="figurine_one"))
            assert kb.get_task_parameters("glue_dog") is None

    async def main():
        server = asyncio.ensure_future(serve())
        await ready.wait()
        try:
            await asyncio.to_thread(write)
        finally:
            done.set()
        return await server

    try:
        refused = asyncio.run(asyncio.wait_for(main(), 60))
        assert owner.get_task_parameters("glue_cat").figurine == "figurine_two"
    finally:
        owner.close()
    assert refused == 1


async def _apply(service: KnowledgeService, request: SparqlUpdate):
    return await service.bus.call(UPDATE_SERVICE, request)


@pytest.mark.parametrize(
    ("forge", "why"),
    [
        (lambda r: r, "not signed"),
        (lambda r: r.signed("a-wrong-token-0123456789"), "does not match"),
        (lambda r: r.signed(TOKEN).model_copy(update={"sparql": "CLEAR ALL"}), "does not match"),
        (lambda r: r.signed(TOKEN).model_copy(update={"prefixes": {"x": "urn:x"}}), "match"),
        (lambda r: r.signed(TOKEN).model_copy(update={"timestamp_ms": 1}), "does not match"),
    ],
    ids=["unsigned", "wrong-token", "tampered-text", "tampered-prefixes", "tampered-time"],
)
def test_an_unauthenticated_or_tampered_update_is_refused_logged_and_not_applied(
    forge, why, caplog
):
    kb = KnowledgeBase.in_memory()

    async def main():
        async with Bus() as bus, KnowledgeService(bus, kb, token=TOKEN) as service:
            answer = await _apply(service, forge(SparqlUpdate(sparql=INSERT)))
            still = service.answer(SparqlQuery(sparql="ASK { ?s ?p ?o }"))  # the owner carries on
            return answer, still, service.refused

    answer, still, refused = asyncio.run(main())
    assert answer.kind == "error" and answer.error.startswith("refused: ") and why in answer.error
    assert refused == 1 and '"boolean": true' in still.results
    assert kb.query(ASK)["boolean"] is False
    assert any("refused an update over the bus" in r.getMessage() for r in caplog.records)


def test_a_replayed_or_stale_update_is_refused():
    kb = KnowledgeBase.in_memory()
    signed = SparqlUpdate(sparql=INSERT).signed(TOKEN)

    async def main():
        async with Bus() as bus, KnowledgeService(bus, kb, token=TOKEN, window_s=5) as service:
            first = await _apply(service, signed)
            again = await _apply(service, signed)
            kb.update("CLEAR DEFAULT")
            old = SparqlUpdate(sparql=INSERT)
            stale = old.model_copy(update=_signature_at(old, TOKEN, time.time() - 60))
            late = await _apply(service, stale)
            return first, again, late

    first, again, late = asyncio.run(main())
    assert first.kind == "json"
    assert again.kind == "error" and "replayed" in again.error
    assert late.kind == "error" and "outside the 5 s window" in late.error
    assert kb.query(ASK)["boolean"] is False


def test_a_knowledge_unit_without_a_token_refuses_every_update():
    kb = KnowledgeBase.in_memory()

    async def main():
        async with Bus() as bus, KnowledgeService(bus, kb) as service:
            return await _apply(service, SparqlUpdate(sparql=INSERT).signed(TOKEN))

    answer = asyncio.run(main())
    assert answer.kind == "error" and "accepts no updates" in answer.error
    assert kb.query(ASK)["boolean"] is False


def _signature_at(request: SparqlUpdate, token: str, when: float) -> dict:
    from apprentice.auth import sign

    s = sign(token, UPDATE_SERVICE, request.body(), now=when)
    return {"timestamp_ms": s.timestamp_ms, "nonce": s.nonce, "mac": s.mac}
