"""Benchmark: how long the embedded station holds up its event loop while it starts.

The station's loop carries the bus: a STOP pressed on the page, the watchdog's heartbeat and
the arm's state all wait while something runs on it. Each run starts ``apprentice station``'s
whole system (``apprentice.app.station.Station``: knowledge base, dialogue, skill server, the
MuJoCo iiwa, watchdog, telemetry, speech, the camera's renderer process, the web face and
rosbridge) in a fresh Python process -- so that the imports are paid as on a real start -- with
a ticker on the loop that wakes every 5 ms, keeps it running for ``--after`` seconds, and
reports the longest gap between two wake-ups (the longest pause of the loop), when it happened,
and every gap over 0.1 s. The parent prints the runs side by side with their medians and the
machine's load average: on a shared machine the pauses say as much about the load as about
the station.

    .venv/bin/python benchmarks/bench_station_start.py               # 3 runs
    .venv/bin/python benchmarks/bench_station_start.py --runs 5 --no-camera
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # for the tests' loop ticker

from tests.loop_pauses import LoopPauses

from apprentice.app.station import Station, StationOptions

#: a gap of the loop longer than this is listed, s
LISTED_S = 0.1


async def child(camera: bool, speech: bool, after: float) -> dict:
    """Start the station in this process and measure the loop's pauses; the figures as a dict."""
    home = Path(tempfile.mkdtemp(prefix="bench-start-"))
    options = StationOptions(
        home=home, port=0, rosbridge_port=0, store=home / "kb", models_dir=home / "models",
        camera=camera, speech=speech,
    )  # fmt: skip
    async with LoopPauses() as pauses:
        async with Station(options):
            started = time.monotonic() - pauses.started
            await asyncio.sleep(after)
            watched = time.monotonic() - pauses.started  # the stop is not measured
    gaps = [(g, w) for g, w in pauses.over(0.0) if w <= watched]
    return {
        "start_s": started,
        "longest_s": max(g for g, _ in gaps),
        "pauses": [(round(g, 3), round(w, 2)) for g, w in gaps if g > LISTED_S],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="fresh processes to start (3)")
    parser.add_argument("--after", type=float, default=3.0,
                        help="seconds the loop is watched after the start (3)")  # fmt: skip
    parser.add_argument("--no-camera", dest="camera", action="store_false",
                        help="without the camera's renderer process")  # fmt: skip
    parser.add_argument("--no-speech", dest="speech", action="store_false",
                        help="without the page's speech")  # fmt: skip
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(asyncio.run(child(args.camera, args.speech, args.after))))
        return
    flags = [f for f, on in (("--no-camera", args.camera), ("--no-speech", args.speech)) if not on]
    results = []
    for k in range(args.runs):
        out = subprocess.run(
            [sys.executable, __file__, "--child", "--after", str(args.after), *flags],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        r = json.loads(out.stdout.strip().splitlines()[-1])
        r["load"] = os.getloadavg()[0]
        results.append(r)
        listed = ", ".join(f"{g:.2f} s at {w:.1f} s" for g, w in r["pauses"]) or "none"
        print(f"run {k + 1}: start {r['start_s']:.2f} s, longest loop pause "
              f"{r['longest_s']:.3f} s, load {r['load']:.1f}; pauses > {LISTED_S} s: {listed}",
              flush=True)  # fmt: skip
    start = statistics.median(r["start_s"] for r in results)
    longest = statistics.median(r["longest_s"] for r in results)
    on = {True: "on", False: "off"}
    print(f"median of {args.runs}: start {start:.2f} s, longest loop pause {longest:.3f} s "
          f"(camera {on[args.camera]}, speech {on[args.speech]})")  # fmt: skip


if __name__ == "__main__":
    main()
