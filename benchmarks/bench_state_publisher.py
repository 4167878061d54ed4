"""Benchmark: the state publisher's period (target 1 s +/- 5 %).

Runs :class:`apprentice.knowledge.publisher.StatePublisher` on the in-process bus over a real
on-disk knowledge base (in a temporary directory) holding ``--tasks`` tasks, receives its
snapshots and prints the measured period: median, spread (min, max, 5th-95th percentile, standard
deviation) and the median's deviation from the target.

    .venv/bin/python benchmarks/bench_state_publisher.py            # 20 beats at 1 s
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


async def measure(kb: KnowledgeBase, period: float, beats: int) -> tuple[list[float], int]:
    """Receive ``beats + 1`` snapshots; return the intervals between them (s) and task count."""
    arrivals: list[float] = []
    n_tasks = 0
    async with Bus() as bus:
        inbox = bus.subscribe(topics.TASK_PARAMETERS)
        async with StatePublisher(bus, kb, period_s=period):
            for _ in tqdm(range(beats + 1), desc="snapshots", unit="beat"):
                snapshot = (await inbox.get()).message
                arrivals.append(time.perf_counter())
                n_tasks = len(snapshot.tasks)
    return list(np.diff(arrivals)), n_tasks


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--beats", type=int, default=20, help="periods to measure (default 20)")
    parser.add_argument("--period", type=float, default=1.0, help="target period, s (default 1)")
    parser.add_argument("--tasks", type=int, default=20, help="tasks in the store (default 20)")
    args = parser.parse_args(argv)
    if args.beats < 2:
        parser.error("--beats must be at least 2")
    with tempfile.TemporaryDirectory() as tmp, KnowledgeBase.open(Path(tmp) / "kb") as kb:
        for i in range(args.tasks):
            kb.add_learned_task(
                f"task{i}",
                f"/models/task{i}.json",
                TaskParameters(
                    figurine="figurine_one",
                    part="head",
                    speed_mm_s=20,
                    glue_type="point",
                    point_spacing_mm=8,
                ),
            )
        t0 = time.perf_counter()
        kb.all_task_parameters()
        read_ms = (time.perf_counter() - t0) * 1000
        intervals, n_tasks = asyncio.run(measure(kb, args.period, args.beats))
    median = statistics.median(intervals)
    p5, p95 = np.percentile(intervals, [5, 95])
    deviation = (median - args.period) / args.period * 100
    worst = max(abs(x - args.period) for x in intervals) / args.period * 100
    print(
        f"state publisher: {args.beats} periods, {n_tasks} tasks per snapshot "
        f"(one store read: {read_ms:.1f} ms)"
    )
    print(f"  target period      {args.period:.4f} s")
    print(f"  median period      {median:.4f} s   ({deviation:+.3f} % of target)")
    print(
        f"  min / max          {min(intervals):.4f} / {max(intervals):.4f} s "
        f"(worst {worst:.2f} % off)"
    )
    print(f"  p5 / p95           {p5:.4f} / {p95:.4f} s")
    print(f"  std                {statistics.stdev(intervals) * 1000:.2f} ms")
    ok = worst <= 5.0
    print(f"  every period within +/-5 %: {'yes' if ok else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
