"""The knowledge base with a growing repertoire: 10, 1,000 and 10,000 learned tasks side by side.

Run: ``.venv/bin/python benchmarks/bench_repertoire.py`` (``--sizes 10 1000 10000``,
``--repeats 200``). Builds one persistent store (pyoxigraph on disk, in a temporary directory) per
size, filled with that many learned tasks spread over the two figurines, and prints the median of

* ``get_learned_task`` and ``get_task_parameters`` of a random task;
* ``add_learned_task`` of a new task, ``set_task_parameters`` of an existing one (a correction)
  and ``delete_task``;
* a full dialogue turn that completes a task frame and is validated -- NLU, dialogue manager,
  SHACL validation, NLG -- with the repertoire in the store (the turn of ``bench_nlu.py``);
* the state publisher's beat (the active task read and published) and a page of 50 tasks;

with the ratio of each to its figure at the smallest size. Goals (issue 21): get and add <= 2 ms
at 10,000 tasks and within 2x of the 10-task figure; the dialogue turn <= 20 ms at 10,000.
Figures on the shared 2-core machine are noisy: compare the columns of one run, not runs.
"""

from __future__ import annotations

import argparse
import asyncio
import random
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from _timing import table
from apprentice.bus import Bus
from apprentice.dialogue.manager import DialogueManager
from apprentice.dialogue.nlu import NLU
from apprentice.knowledge import KnowledgeBase
from apprentice.knowledge.publisher import StatePublisher
from apprentice.messages import TaskParameters
from apprentice.skills import (
    RecordedDemonstrationController,
    RecordedDemonstrations,
    SkillServer,
    task_name,
)


def _parameters(i: int) -> TaskParameters:
    """Parameters of the i-th stored task: both figurines, all parts, both glue types."""
    glue = ("continuous", "point")[i % 2]
    return TaskParameters(
        figurine=("figurine_one", "figurine_two")[i % 3 % 2],
        part=("outline", "head", "body")[i % 3],
        glue_type=glue,
        speed_mm_s=10.0 + i % 20,
        point_spacing_mm=8.0 if glue == "point" else None,
    )


def _median_ms(fn: Callable[[int], object], repeats: int) -> float:
    """Median wall time of ``fn(k)`` for k = 0 .. repeats-1, ms (two warm-up calls first)."""
    fn(-1)
    fn(-2)
    times = []
    for k in range(repeats):
        start = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def measure(size: int, repeats: int, nlu: NLU, demos: RecordedDemonstrations, tmp: Path) -> dict:
    """The medians (ms) at one repertoire size."""
    rng = random.Random(size)
    with KnowledgeBase.open(tmp / f"kb{size}") as kb:
        names = [f"task{i:05d}" for i in range(size)]
        kb.add_learned_tasks(
            (name, tmp / "models" / f"{name}.json", _parameters(i)) for i, name in enumerate(names)
        )
        figures: dict[str, float] = {}
        figures["get_learned_task"] = _median_ms(
            lambda k: kb.get_learned_task(rng.choice(names)), repeats
        )
        figures["get_task_parameters"] = _median_ms(
            lambda k: kb.get_task_parameters(rng.choice(names)), repeats
        )
        params = TaskParameters(figurine="figurine_two", part="head", glue_type="continuous")
        figures["add_learned_task"] = _median_ms(
            lambda k: kb.add_learned_task(f"new{k + 2:05d}", tmp / "m.json", params, n_kernels=30),
            repeats,
        )
        figures["set_task_parameters"] = _median_ms(
            lambda k: kb.set_task_parameters(
                rng.choice(names), TaskParameters(speed_mm_s=20 + k % 7)
            ),
            repeats,
        )
        figures["delete_task"] = _median_ms(lambda k: kb.delete_task(f"new{k + 2:05d}"), repeats)
        figures["page of 50 tasks"] = _median_ms(
            lambda k: kb.all_task_parameters(limit=50, offset=rng.randrange(max(1, size - 50))),
            max(10, repeats // 10),
        )
        figures["dialogue turn"] = _turn(kb, nlu, demos, tmp, repeats)
        figures["publisher beat"] = _beat(kb, names[0], repeats)
    return figures


def _turn(
    kb: KnowledgeBase, nlu: NLU, demos: RecordedDemonstrations, tmp: Path, repeats: int
) -> float:
    """Median of the turn that completes the task frame (NLU + DM + validation + NLG), ms."""
    skills = SkillServer(RecordedDemonstrationController(), kb, demos, tmp / "models")
    skills.teach(
        task_name("figurine_one"),
        demos.record("figurine_one"),
        TaskParameters(figurine="figurine_one"),
    )
    dm = DialogueManager(skills)
    times = []
    for k in range(repeats // 4 + 3):
        dm.reset()
        dm.handle(nlu.parse("the bear, the head, point mode"))
        dm.handle(nlu.parse("dots 5 mm apart"))
        start = time.perf_counter()
        said = dm.handle(nlu.parse(f"{20 + k % 5} millimetres per second"))
        times.append(time.perf_counter() - start)
        assert dm.state == "confirm", said
    return 1000 * statistics.median(times[3:])  # the first validations warm pyshacl


def _beat(kb: KnowledgeBase, active: str, repeats: int) -> float:
    """Median of one state-publisher beat with nothing changed but the active task, ms."""

    async def run() -> float:
        bus = Bus()
        await bus.start()
        publisher = StatePublisher(bus, kb, period_s=3600.0)
        await publisher.start()
        publisher.active_task = active
        times = []
        for _ in range(repeats // 4 + 2):
            start = time.perf_counter()
            await publisher.publish_once()
            times.append(time.perf_counter() - start)
        await publisher.stop()
        await bus.stop()
        return 1000 * statistics.median(times[2:])

    return asyncio.run(run())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 1000, 10000])
    parser.add_argument("--repeats", type=int, default=200, help="calls per median")
    args = parser.parse_args()
    if any(n < 1 for n in args.sizes) or args.repeats < 4:
        parser.error("--sizes must be >= 1 and --repeats >= 4")
    nlu = NLU()
    nlu.parse("warm up the classifier xyzzy")
    demos = RecordedDemonstrations.synthetic()
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes:
            start = time.perf_counter()
            results[size] = measure(size, args.repeats, nlu, demos, Path(tmp))
            print(f"  {size} tasks measured in {time.perf_counter() - start:.1f} s", flush=True)
    base = results[args.sizes[0]]
    rows = []
    for what in base:
        cells = [what]
        for size in args.sizes:
            ms = results[size][what]
            cells.append(
                f"{ms:.3f} ms" + ("" if size == args.sizes[0] else f" ({ms / base[what]:.2f}x)")
            )
        rows.append(tuple(cells))
    print(table(rows, ("median", *[f"{n} tasks" for n in args.sizes])))
    largest = results[args.sizes[-1]]
    print(
        f"goals at {args.sizes[-1]} tasks: get {largest['get_learned_task']:.2f} ms, add "
        f"{largest['add_learned_task']:.2f} ms (<= 2 ms, within 2x of {args.sizes[0]} tasks); "
        f"dialogue turn {largest['dialogue turn']:.2f} ms (<= 20 ms)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
