"""Store durability: a writer process killed with SIGKILL in the middle of its updates.

The writer runs in its own process on the real on-disk store and prints a line after each
committed update. The test kills it mid-way (SIGKILL: no clean-up of any kind), reopens the store
and checks that every acknowledged update is there and that no update is there in part.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest

from apprentice.knowledge import KnowledgeBase

WRITER = textwrap.dedent(
    """
    import sys
    from apprentice.knowledge import KnowledgeBase
    from apprentice.messages import TaskParameters

    kb = KnowledgeBase.open(sys.argv[1])
    mode = sys.argv[2]
    for i in range(100000):
        if mode == "tasks":
            kb.add_learned_task(
                f"task{i}", f"/models/task{i}.json",
                TaskParameters(figurine="figurine_one", part="head", speed_mm_s=10 + i % 30,
                               glue_type="point", point_spacing_mm=5),
                n_kernels=i, demonstration=f"demo{i}.csv")
        else:  # one big update per batch: 5000 triples that must land together or not at all
            body = " . ".join(f"ap:b{i}_{k} ap:batch {i}" for k in range(5000))
            kb.update("INSERT DATA { " + body + " }")
        print(i, flush=True)
    """
)


def _run_and_kill(path, mode: str, after: int) -> int:
    """Start the writer, SIGKILL it once it has acknowledged ``after`` updates; last ack."""
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    last = -1
    try:
        for line in proc.stdout:
            last = int(line)
            if last >= after:
                os.kill(proc.pid, signal.SIGKILL)
                break
    finally:
        proc.kill()
        proc.wait(timeout=30)
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL, "the writer ended by itself: " + str(proc.returncode)
    return last


@pytest.mark.slow
def test_killed_task_writer_leaves_complete_tasks_only(tmp_path):
    acked = _run_and_kill(tmp_path / "kb", "tasks", after=40)
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        tasks = {t.name: t for t in kb.learned_tasks()}
        # every acknowledged task survived ...
        assert {f"task{i}" for i in range(acked + 1)} <= set(tasks)
        # ... the tasks present are the first ones written, with no gap (the writer may have
        # committed a few more between its last ack read here and the kill landing) ...
        assert set(tasks) == {f"task{i}" for i in range(len(tasks))}
        # ... and every task present is complete
        for name, t in tasks.items():
            i = int(name[4:])
            assert t.model_path == f"/models/{name}.json" and t.n_kernels == i
            assert t.demonstration == f"demo{i}.csv"
            assert t.parameters.speed_mm_s == 10 + i % 30 and t.parameters.glue_type == "point"
            assert t.parameters.point_spacing_mm == 5 and t.parameters.part == "head"
        # no dangling skill or task node from a half-written update
        assert not kb.select(
            "SELECT ?t WHERE { { ?t a ap:GluingTask FILTER NOT EXISTS { ?t ap:hasSkill ?s } }"
            " UNION { ?s a ap:LearnedSkill FILTER NOT EXISTS { ?t ap:hasSkill ?s } } }"
        )
        # the store still takes writes after the crash
        kb.add_learned_task("after_crash", "/models/after.json")
        assert kb.get_learned_task("after_crash") is not None


@pytest.mark.slow
def test_killed_bulk_writer_never_leaves_a_partial_update(tmp_path):
    acked = _run_and_kill(tmp_path / "kb", "bulk", after=6)
    with KnowledgeBase.open(tmp_path / "kb") as kb:
        counts = {
            r["b"]: r["n"]
            for r in kb.select("SELECT ?b (COUNT(?s) AS ?n) WHERE { ?s ap:batch ?b } GROUP BY ?b")
        }
    assert set(range(acked + 1)) <= set(counts)
    assert all(n == 5000 for n in counts.values()), counts
