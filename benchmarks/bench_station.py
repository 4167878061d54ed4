"""Benchmark: the station's live camera while the arm glues (goal >= 10 frames/s at 640 x 480).

Starts the whole station in this process (``apprentice.app.station.Station``: dialogue, skill
server, the MuJoCo iiwa paced in real time, watchdog, telemetry, the camera's renderer process,
the web face and rosbridge) over a temporary knowledge base in which the bear is learned, has
the arm glue the bear's outline at 20 mm/s, and reads the camera's MJPEG stream over HTTP as the
page does, for ``--seconds`` at each requested frame rate. It prints, side by side per setting:
frames received per second, the median and 95th percentile of the gap between two frames, the
median render and JPEG-encode times in the renderer process, the median request-to-frame time,
the renderer's CPU time per frame (what a frame costs whatever the load), the arm's real-time
factor meanwhile (simulated seconds per wall second: 1.0 means the camera does not slow the
control loop), and the machine's 1-minute load average when the setting ended: on a shared
machine the figures say as much about the load as about the camera.

    .venv/bin/python benchmarks/bench_station.py                 # 15 and 30 fps asked, 8 s each
    .venv/bin/python benchmarks/bench_station.py --fps 10 15 30 --seconds 10 --shadows
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # for the tests' fixtures

from tests.station.conftest import GLUE_THE_BEAR, learned_bear_home

from apprentice.app.station import Station, StationOptions
from apprentice.messages import Utterance, topics


async def read_stream(url: str, seconds: float) -> list[float]:
    """Arrival times of the MJPEG frames read from ``url`` during ``seconds``."""
    arrivals: list[float] = []
    async with httpx.AsyncClient(timeout=10) as client:
        async with client.stream("GET", url) as response:
            end = time.perf_counter() + seconds
            buffer = b""
            async for chunk in response.aiter_bytes():
                buffer += chunk
                while (i := buffer.find(b"\xff\xd9")) >= 0:  # the end of a JPEG
                    arrivals.append(time.perf_counter())
                    buffer = buffer[i + 2 :]
                if time.perf_counter() > end:
                    break
    return arrivals


async def measure(home: Path, rates: list[float], seconds: float, shadows: bool) -> list[dict]:
    store = learned_bear_home(home)
    options = StationOptions(
        port=0, rosbridge_port=0, home=home, store=store, models_dir=home / "models",
        speech=False, camera=True, fps=rates[0],
    )  # fmt: skip
    rows = []
    async with Station(options) as station:
        camera = station.camera
        assert camera is not None
        camera.shadows = shadows
        controller = station.controller
        if await asyncio.to_thread(camera.snapshot, 120.0) is None:  # renderer ready
            raise RuntimeError(f"the camera does not render: {camera.failed}")
        station.session.bus.publish(topics.UTTERANCE, Utterance(text=GLUE_THE_BEAR))
        await asyncio.sleep(1.0)  # the dialogue asks first: "Shall I glue ...?"
        station.session.bus.publish(topics.UTTERANCE, Utterance(text="yes"))
        async with asyncio.timeout(60):
            while controller.status().state != "executing":
                await asyncio.sleep(0.05)
        for fps in rates:
            camera.fps = fps
            for times in (camera.render_seconds, camera.encode_seconds, camera.frame_seconds,
                          camera.cpu_seconds):  # fmt: skip
                times.clear()
            sim0, wall0 = controller.robot.time, time.perf_counter()
            arrivals = await read_stream(f"{station.url}camera.mjpg", seconds)
            realtime = (controller.robot.time - sim0) / (time.perf_counter() - wall0)
            gaps = np.diff(arrivals[1:])  # the first frame may be an old one
            rows.append(
                {
                    "fps asked": fps,
                    "frames/s": (len(arrivals) - 2) / (arrivals[-1] - arrivals[1]),
                    "gap median ms": 1000 * float(np.median(gaps)),
                    "gap p95 ms": 1000 * float(np.percentile(gaps, 95)),
                    "render ms": 1000 * statistics.median(camera.render_seconds),
                    "encode ms": 1000 * statistics.median(camera.encode_seconds),
                    "frame ms": 1000 * statistics.median(camera.frame_seconds),
                    "frame CPU ms": 1000 * statistics.median(camera.cpu_seconds),
                    "arm real-time": realtime,
                    "load (1 min)": os.getloadavg()[0],
                    "executing": controller.status().state == "executing",
                }
            )
        station.session.skills.stop("benchmark over")
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fps", type=float, nargs="+", default=[15.0, 30.0])
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--shadows", action="store_true", help="cast shadows (slow with OSMesa)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as home:
        rows = asyncio.run(measure(Path(home), args.fps, args.seconds, args.shadows))
    print(f"\ncamera 640x480, shadows {'on' if args.shadows else 'off'}, {args.seconds:.0f} s per "
          f"setting, while the arm glues the bear at 20 mm/s ({os.cpu_count()} cores, shared; "
          "load = the 1-minute load average at the end of the setting)")  # fmt: skip
    keys = list(rows[0])
    print(" | ".join(f"{k:>13}" for k in keys))
    for row in rows:
        print(
            " | ".join(
                f"{v:>13.2f}" if isinstance(v, float) else f"{v!s:>13}" for v in row.values()
            )
        )
    moving = [r for r in rows if r["executing"]]
    if len(moving) < len(rows):
        print(
            "(executing False: the arm had finished before the setting ended; frames of a "
            "still scene are sent again, not rendered, so they say nothing of the camera)"
        )
    if moving:
        worst = min(r["frames/s"] for r in moving)
        print(
            f"\nslowest stream while the arm moved: {worst:.1f} frames/s "
            f"({worst / 10:.2f}x the 10 frames/s goal)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
