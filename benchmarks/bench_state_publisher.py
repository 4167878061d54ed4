"""Benchmark: the state publisher's period (target 1 s +/- 5 %) and CPU (goal <= 10 % of a core).

Runs :class:`apprentice.knowledge.publisher.StatePublisher` on the in-process bus over a real
on-disk knowledge base (in a temporary directory) holding ``--tasks`` learned tasks, with one task
changed between two beats (so every beat also sends a ``TaskChanges``), receives its active-task
beats and prints the measured period: median, spread (min, max, 5th-95th percentile, standard
deviation), the median's deviation from the target, and the process's CPU time per wall second
while it runs (the benchmark itself does nothing else meanwhile).

    .venv/bin/python benchmarks/bench_state_publisher.py            # 20 beats, 10,000 tasks
    .venv/bin/python benchmarks/bench_state_publisher.py --beats 60 --tasks 50
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from apprentice.bus import Bus
from apprentice.knowledge.publisher import StatePublisher
from apprentice.knowledge.store import KnowledgeBase
from apprentice.messages import TaskParameters, topics


async def measure(kb: KnowledgeBase, period: float, beats: int) -> tuple[list[float], float, int]:
    """Receive ``beats + 1`` beats, changing one task after each; return the intervals between
    them (s), the CPU fraction of one core over them, and the changes received."""
    arrivals: list[float] = []
    async with Bus() as bus:
        inbox = bus.subscribe(topics.ACTIVE_TASK)
        changes = bus.subscribe(topics.TASK_CHANGES)
        publisher = StatePublisher(bus, kb, period_s=period)
        async with publisher:
            publisher.active_task = "task0"
            cpu0 = time.process_time()
            for k in tqdm(range(beats + 1), desc="beats", unit="beat"):
                await inbox.get()
                arrivals.append(time.perf_counter())
                if k == 0:
                    cpu0 = time.process_time()
                kb.set_task_parameters(f"task{k}", TaskParameters(speed_mm_s=10 + k % 20))
            cpu = time.process_time() - cpu0
    return list(np.diff(arrivals)), cpu / (arrivals[-1] - arrivals[0]), changes.pending


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--beats", type=int, default=20, help="periods to measure (default 20)")
    parser.add_argument("--period", type=float, default=1.0, help="target period, s (default 1)")
    parser.add_argument(
        "--tasks", type=int, default=10000, help="learned tasks in the store (default 10000)"
    )
    args = parser.parse_args(argv)
    if args.beats < 2:
        parser.error("--beats must be at least 2")
    with tempfile.TemporaryDirectory() as tmp, KnowledgeBase.open(Path(tmp) / "kb") as kb:
        params = TaskParameters(
            figurine="figurine_one", part="head", speed_mm_s=20, glue_type="point",
            point_spacing_mm=8,
        )  # fmt: skip
        kb.add_learned_tasks(
            (f"task{i}", f"/models/task{i}.json", params) for i in range(args.tasks)
        )
        t0 = time.perf_counter()
        kb.all_task_parameters()
        read_ms = (time.perf_counter() - t0) * 1000
        intervals, cpu, n_changes = asyncio.run(measure(kb, args.period, args.beats))
    median = statistics.median(intervals)
    p5, p95 = np.percentile(intervals, [5, 95])
    deviation = (median - args.period) / args.period * 100
    worst = max(abs(x - args.period) for x in intervals) / args.period * 100
    print(
        f"state publisher: {args.beats} periods, {args.tasks} tasks, one changed per beat "
        f"({n_changes} change messages; a read of every task, which it no longer makes per beat: "
        f"{read_ms:.1f} ms)"
    )
    print(f"  target period      {args.period:.4f} s")
    print(f"  median period      {median:.4f} s   ({deviation:+.3f} % of target)")
    print(
        f"  min / max          {min(intervals):.4f} / {max(intervals):.4f} s "
        f"(worst {worst:.2f} % off)"
    )
    print(f"  p5 / p95           {p5:.4f} / {p95:.4f} s")
    print(f"  std                {statistics.stdev(intervals) * 1000:.2f} ms")
    print(f"  CPU                {100 * cpu:.2f} % of one core (goal <= 10 %)")
    ok = worst <= 5.0 and cpu <= 0.10
    print(f"  every period within +/-5 % and CPU within goal: {'yes' if ok else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
