"""The embedded station starts without holding up its event loop (the bus: a STOP, the
watchdog's heartbeat): imports, the store, MuJoCo's model, the NLU's grammar and the web face's
routes are made in worker threads."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_station_starts_without_holding_up_its_loop():
    # in a fresh process, so that the imports are paid as on a real start; the benchmark's
    # child measures the gaps between the wake-ups of a 5 ms ticker on the loop
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_station_start.py"), "--child",
         "--after", "0.2", "--no-camera"],
        capture_output=True, text=True, timeout=120, check=True, cwd=ROOT,
    )  # fmt: skip
    figures = json.loads(out.stdout.strip().splitlines()[-1])
    took, longest = figures["start_s"], figures["longest_s"]
    # was 0.9-1.3 s of a 1.4-2.0 s start on the shared machine (load 5)
    assert longest < 0.25 or longest < took / 4, figures
