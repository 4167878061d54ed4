"""Speed and accuracy of dmpplus against movement_primitives and pydmps, side by side.

Run: ``.venv/bin/python benchmarks/bench_dmpplus.py`` (``--quick`` for fewer repeats).

Prints, all measured in this one run on the same trajectories:

1. fit + rollout of a 2-D, 200-sample trajectory with 20 kernels: median time per formulation
   and per peer, and each peer's time as a multiple of DMP+ linear's (target: >= 10x faster than
   movement_primitives);
2. rollout throughput on a long trajectory, in sample-dimensions per second (target >= 5e6);
3. fit time for 100k samples at N = 10 and N = 1000 (target: within 3x, learning is O(samples));
4. reproduction MSE beside each peer on the same curve and on UJI characters, and how the MSE of
   each formulation falls as N grows.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dmpplus
from _timing import median_seconds, table
from apprentice.experiments.peers import available_peers, make_peer


def curve(n_samples: int, duration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A 2-D curve that starts and ends in motion: shape (n_samples,), (n_samples, 2)."""
    t = np.linspace(0.0, duration, n_samples)
    s = t / duration
    return t, np.c_[np.sin(np.pi * s) + 0.3 * s, s**2 * np.cos(3 * s)]


def ours(n_kernels: int) -> dict:
    """Fresh, unfitted models of this project's three formulations."""
    return {
        "DMP+ linear": dmpplus.DMPPlus(n_kernels, decay="linear"),
        "DMP+ exponential": dmpplus.DMPPlus(n_kernels, decay="exponential"),
        "original DMP": dmpplus.ClassicDMP(n_kernels),
    }


def formulations(n_kernels: int) -> dict:
    """:func:`ours` and every installed peer library, unfitted."""
    models = ours(n_kernels)
    for name, version in available_peers().items():
        if version is not None:
            models[f"{name} {version}"] = make_peer(name, n_kernels)
    return models


def fit_and_rollout_speed(repeats: int) -> None:
    t, y = curve(200)
    rows, base = [], None
    for name, model in formulations(20).items():
        ours = not hasattr(model, "library")
        seconds = median_seconds(lambda m=model: m.fit(t, y).rollout(), repeats if ours else 20)
        base = seconds if base is None else base
        rows.append((name, f"{seconds * 1e3:.3f}", f"{seconds / base:.1f}x"))
    print("1. fit + rollout, 2-D, 200 samples, 20 kernels (median)")
    print(table(rows, ("formulation", "ms", "time / DMP+ linear")))
    peers = [r for r in rows if r[0].startswith("movement_primitives")]
    if peers:
        ratio = float(peers[0][2][:-1])
        print(f"   DMP+ linear is {ratio:.1f}x faster than movement_primitives (target >= 10x)\n")


def rollout_throughput() -> None:
    n, dims = 1_000_000, 2
    t, y = curve(n, duration=1000.0)
    model = dmpplus.DMPPlus(200).fit(t, y)
    seconds = median_seconds(model.rollout, 5, warmup=1)
    rate = n * dims / seconds
    print("2. rollout throughput (1e6 samples x 2 dims, 200 kernels, median of 5)")
    print(f"   {seconds:.3f} s -> {rate / 1e6:.1f} million sample-dimensions/s (target >= 5)\n")


def fit_cost_against_kernels() -> None:
    t, y = curve(100_000, duration=100.0)
    rows, first = [], None
    for n in (10, 100, 1000):
        seconds = median_seconds(lambda n=n: dmpplus.DMPPlus(n).fit(t, y), 7, warmup=1)
        first = seconds if first is None else first
        rows.append((n, f"{seconds * 1e3:.1f}", f"{seconds / first:.2f}"))
    print("3. fit time, 100k samples x 2 dims (median of 7)")
    print(table(rows, ("N", "ms", "time / time at N=10")))
    print("   target: N=1000 within 3x of N=10\n")


def accuracy_beside_peers() -> None:
    t, y = curve(200)
    rows = []
    for name, model in formulations(20).items():
        rows.append((name, f"{dmpplus.mse(y, model.fit(t, y).rollout()):.3e}"))
    print("4a. reproduction MSE, the 200-sample curve, 20 kernels")
    print(table(rows, ("formulation", "MSE")))
    try:
        from apprentice.experiments.uji import single_stroke_demos

        demos = single_stroke_demos()[::25]
    except (ImportError, FileNotFoundError):
        demos = []
    if demos:
        rows = []
        for name, model in formulations(20).items():
            errors = [dmpplus.mse(d.y, model.fit(d.t, d.y).rollout()) for d in demos]
            rows.append((name, f"{np.median(errors):.3e}"))
        print(f"\n4b. median MSE (m^2) on {len(demos)} UJI characters (1 cm), 20 kernels")
        print(table(rows, ("formulation", "median MSE")))
    rows = []
    for n in (5, 10, 20, 50, 100, 200):
        rows.append(
            (
                n,
                *(f"{dmpplus.mse(y, m.fit(t, y).rollout()):.2e}" for m in ours(n).values()),
            )
        )
    print("\n4c. MSE as N grows (the 200-sample curve): no floor from the integration scheme")
    print(table(rows, ("N", "DMP+ linear", "DMP+ exponential", "original DMP")))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    print("peers installed:", available_peers(), "\n")
    fit_and_rollout_speed(repeats=50 if args.quick else 300)
    rollout_throughput()
    fit_cost_against_kernels()
    accuracy_beside_peers()


if __name__ == "__main__":
    main()
