"""Join against batch learning in the code of issue 14's measurements and in today's code.

Run: ``nice -n 10 .venv/bin/python benchmarks/bench_join_history.py [--pairs 200]``

The issue measured join / batch 1.44 / 1.48 / 2.82 at N = 10 / 20 / 50 (200 UJI pairs of all
writers) and a prototype at 0.93 / 0.90 / 1.08. This runs ``experiments.joining.join_pair`` of
commit :data:`BEFORE` (the last before issue 14's work; taken with ``git archive`` into a
temporary directory and run in a child process) and of the working tree on the same pairs
(``random_pairs(seed=0)`` of every single-stroke character), and prints, per N, the medians
of the per-pair ratios: join / batch and inputs / batch (the two models' own reproductions
end to end, what join follows) in each version, and today's batch and inputs over the old
ones. Nothing here is tuned; the pairs are those the issue's figures came from.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import table

#: the commit before issue 14's work on dmpplus (its join re-learned by LWR on the rollouts)
BEFORE = "ad5a9c2"
ROOT = Path(__file__).resolve().parent.parent
KERNELS = (10, 20, 50)

#: run in each version: per N, per pair, [join, batch, inputs] MSE as JSON on stdout
MEASURE = """
import json, sys
import numpy as np
import dmpplus
from apprentice.experiments.joining import join_pair, random_pairs
from apprentice.experiments.uji import single_stroke_demos
demos = single_stroke_demos()
pairs = random_pairs(len(demos), int(sys.argv[1]), 0)
out = {}
for n in (10, 20, 50):
    rows = []
    for i, j in pairs:
        a, b = (dmpplus.DMPPlus(n).fit(demos[k].t, demos[k].y) for k in (i, j))
        r = join_pair(demos[i], demos[j], n_kernels=n, models=(a, b))
        tail = b.rollout()[1:] - b.y0_ + a.goal_
        inputs = dmpplus.mse(r["y"], np.vstack([a.rollout(), tail]))
        rows.append([r["mse_join"], r["mse_batch"], inputs])
    out[n] = rows
print(json.dumps(out))
"""


def measure(src: Path, n_pairs: int) -> dict[int, np.ndarray]:
    """Per N, the (n_pairs, 3) MSEs [join, batch, inputs] of the code under ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src), "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(n_pairs)],
        env=env,
        cwd=src.parent,
        capture_output=True,
        text=True,
        check=True,
    )
    return {int(n): np.array(rows) for n, rows in json.loads(done.stdout).items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--pairs", type=int, default=200, help="UJI pairs (200, the issue's)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old_root = Path(tmp)
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", BEFORE, "src"], capture_output=True
        )
        if archive.returncode:
            sys.exit(
                f"bench_join_history: commit {BEFORE} is not in this clone's history "
                f"({archive.stderr.decode().strip()}); fetch it, e.g. git fetch --unshallow"
            )
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        (old_root / "data").symlink_to(ROOT / "data")
        old = measure(old_root / "src", args.pairs)
    new = measure(ROOT / "src", args.pairs)
    rows = []
    for n in KERNELS:
        (oj, ob, oi), (nj, nb, ni) = old[n].T, new[n].T
        ratios = (oj / ob, oi / ob, nj / nb, ni / nb, nb / ob, ni / oi)
        rows.append((n, *(f"{np.median(r):.3f}" for r in ratios)))
    print(f"join against batch learning, {args.pairs} UJI pairs of all writers (seed 0)")
    head = ("N", f"{BEFORE}: join / batch", "inputs / batch", "today: join / batch")
    print(table(rows, (*head, "inputs / batch", "batch today / then", "inputs today / then")))
    print(
        "   medians of per-pair ratios; the issue: join / batch 1.44 / 1.48 / 2.82, its\n"
        "   prototype 0.93 / 0.90 / 1.08"
    )


if __name__ == "__main__":
    main()
