"""``apprentice demo --out DIR``: the gluing demonstration (:mod:`apprentice.app.demo`)."""

from __future__ import annotations

import argparse
import asyncio
import logging
import shutil
import time
from pathlib import Path

__all__ = ["add_arguments", "run"]

logger = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice demo``."""
    parser.description = (
        "Run the gluing demonstration end to end: a scripted operator talks to the dialogue "
        "system, teaches the bear figurine kinaesthetically on the simulated KUKA iiwa, has it "
        "glued, switches to the rabbit, re-teaches only its head and has it glued. Writes "
        "DIR/report.md with figures (PNG), an animation (GIF), the transcript and timings. "
        "DIR/knowledge and DIR/models are recreated on every run."
    )
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="report directory")
    parser.add_argument(
        "--render",
        choices=("auto", "mujoco", "matplotlib"),
        default="auto",
        help="picture backend: MuJoCo offscreen (OSMesa/EGL), matplotlib, or auto (default)",
    )
    parser.add_argument(
        "--frames", type=int, default=40, help="frames of the execution animation (default 40)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the operator's tremor")


def run(args: argparse.Namespace) -> int:
    """Run the demonstration and write the report; 0 on success."""
    # imported here: ``apprentice demo --help`` does not load MuJoCo
    from apprentice.app.demo import run_dialogue
    from apprentice.app.demo_report import write_report

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("knowledge", "models"):
        shutil.rmtree(out / sub, ignore_errors=True)
    start = time.perf_counter()
    demo = asyncio.run(run_dialogue(out, seed=args.seed))
    dialogue_s = time.perf_counter() - start
    report = write_report(demo, out, backend=args.render, frames=args.frames, dialogue_s=dialogue_s)
    print(f"report: {report}")
    ok = len(demo.controller.executions) == 2 and all(
        e.completed for e in demo.controller.executions
    )
    if not ok:
        logger.error("the demonstration did not glue both figurines; see %s", report)
    return 0 if ok else 1
