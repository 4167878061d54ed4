"""Cost of join and insert as the number of kernels grows from 10 to 1000.

Run: ``.venv/bin/python benchmarks/bench_surgery.py``

On fixed trajectories (20,001 samples each, 2-D), prints for N = 10, 100, 1000: the median time
of ``join`` and ``insert`` as a whole, the part of it spent re-learning kernels (locally
weighted regression of the kernels that reach a junction), and how many kernels were
re-learned. The re-learning must stay flat in N; what grows is the copy of the untouched
kernels and the reproductions of the inputs, which are O(n_samples + N).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dmpplus
from _timing import median_seconds, table
from dmpplus import surgery


class RelearnTimer:
    """Wraps the surgery module's LWR call to time the re-learning part alone."""

    def __init__(self):
        self.seconds = 0.0
        self._fit = surgery.fit_local_lines

    def __enter__(self):
        def timed(*args, **kwargs):
            start = time.perf_counter()
            out = self._fit(*args, **kwargs)
            self.seconds += time.perf_counter() - start
            return out

        surgery.fit_local_lines = timed
        return self

    def __exit__(self, *exc):
        surgery.fit_local_lines = self._fit


def main() -> None:
    t = np.linspace(0.0, 20.0, 20_001)
    y1 = np.c_[np.sin(t), np.cos(0.7 * t)]
    y2 = np.c_[np.cos(0.5 * t), np.sin(0.3 * t) ** 2]
    k_a, k_b = 8000, 9000  # the stretch insert replaces, samples
    rows = []
    for n in (10, 100, 1000):
        first, second = dmpplus.DMPPlus(n).fit(t, y1), dmpplus.DMPPlus(n).fit(t, y2)
        old = first.rollout()
        s = np.linspace(0, 1, 2001)[:, None]
        seg = old[k_a] + (old[k_b] - old[k_a]) * s + 0.3 * np.sin(np.pi * s)
        operations = {
            "join": lambda a=first, b=second: dmpplus.join(a, b),
            "insert": lambda a=first, g=seg: dmpplus.insert(
                a, t[k_a], t[k_b], t[: len(g)], g, n_kernels=10
            ),
        }
        for name, op in operations.items():
            total = median_seconds(op, 7, warmup=1)
            with RelearnTimer() as timer:
                result = op()
            rows.append(
                (
                    name,
                    n,
                    f"{total * 1e3:.2f}",
                    f"{timer.seconds * 1e3:.3f}",
                    len(result.relearned_kernels_),
                )
            )
    print("join and insert on 2-D trajectories of 20,001 samples (median of 7)")
    print(table(rows, ("operation", "N", "total ms", "re-learning ms", "kernels re-learned")))
    print("insert re-learns the 10 new kernels plus the old ones reaching a junction")


if __name__ == "__main__":
    main()
