"""Orientation and pose DMP+ beside movement_primitives' CartesianDMP, on held-apart poses.

Run: ``.venv/bin/python benchmarks/bench_orientation.py [--poses 200] [--sections 1 2 3]``

**The data.** There is no recorded orientation data set in the project, so poses are made from
real handwriting as the Riemannian LASA data set makes orientations from LASA's 2-D shapes (by
the exponential map): for two different single-stroke UJI characters ``a`` and ``b``, the
position is ``a`` (1 cm, in metres, ``z = 0``) and the orientation is ``exp(r / 2)`` of the
rotation vector ``r = (pi / 2) (x_b, y_b, x_a)`` (each coordinate normalised to the character's
box, centred, so up to about 80 degrees from the start), with ``b`` resampled to ``a``'s length
in normalised time. Sampled at 100 Hz, as the project's UJI demonstrations are. Two sets, side
by side: poses from writers 1-8 (the **tuning set**: the core's constants and the orientation
models' learning were developed on it) and from writers 9-11 (**held apart**: nothing was tuned
on it; join and insert are measured on it).

**What is printed**, per N (ours with N kernels, CartesianDMP with 2N weights per dimension,
then with N):
the median orientation error (mean squared angle between reproduced and demonstrated
quaternions, rad^2) and position MSE (m^2) over the poses, the median of the per-pose ratio
ours / theirs, and the median fit + rollout time of each (section 1). Then join and insert on
the orientations: median MSE ratio to batch learning of the same poses with the same number of
kernels (section 2). Then the cost of the pose model's fit (section 3), on a smooth 20 s pose
at 2,500 and 20,001 samples: the fit as run, and its least squares on the reproduction (eq. 10
of ``dmpplus.relearning``, every kernel free) by the sums at the samples and by the quadrature
(eq. 10'), side by side, with the reproduction MSE each gives.

Timings are medians on a shared, loaded machine: read the ratios, not the absolute values.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dmpplus
from _timing import median_seconds, table
from apprentice.experiments.peers import MovementPrimitivesCartesianDMP
from apprentice.experiments.uji import single_stroke_demos
from dmpplus import quaternion, relearning

#: Writers whose characters the benchmark uses: the project's held-apart writers (the core's
#: constants were tuned on 1-8, the orientation models developed on 1 and 2).
HELD_APART_WRITERS = range(9, 12)
#: Largest rotation-vector component, rad (pi / 2 times a coordinate in [-0.5, 0.5]).
ROTATION_SCALE = np.pi / 2


def _unit_box(y: np.ndarray) -> np.ndarray:
    """A character's coordinates centred and scaled so its longer side spans [-0.5, 0.5]."""
    lo, hi = y.min(axis=0), y.max(axis=0)
    return (y - (lo + hi) / 2) / float((hi - lo).max())


def make_pose(a, b) -> tuple[np.ndarray, np.ndarray]:
    """The pose demonstration ``(t, y)``, y (P, 7), made from characters ``a`` and ``b``."""
    s_a = np.linspace(0.0, 1.0, len(a.y))
    s_b = np.linspace(0.0, 1.0, len(b.y))
    ub = np.column_stack([np.interp(s_a, s_b, c) for c in _unit_box(b.y).T])
    ua = _unit_box(a.y)
    r = ROTATION_SCALE * np.c_[ub[:, 0], ub[:, 1], ua[:, 0]]
    q = quaternion.exp(r / 2.0)
    return a.t - a.t[0], np.c_[a.y, np.zeros(len(a.y)), q]


def angle_mse(q: np.ndarray, q_hat: np.ndarray) -> float:
    """Mean squared rotation angle between two quaternion sequences (n, 4), rad^2."""
    dots = np.clip(np.abs(np.einsum("ij,ij->i", q, q_hat)), 0.0, 1.0)
    return float(np.mean((2.0 * np.arccos(dots)) ** 2))


def scores(y: np.ndarray, y_hat: np.ndarray) -> tuple[float, float]:
    """Orientation (rad^2) and position (m^2) MSE of a pose reproduction (n, 7)."""
    return angle_mse(y[:, 3:], y_hat[:, 3:]), dmpplus.mse(y[:, :3], y_hat[:, :3])


def timed(make, t, y) -> tuple[np.ndarray, float]:
    start = time.perf_counter()
    out = make().fit(t, y).rollout()
    return out, time.perf_counter() - start


def peer_scores(poses, n: int, factor: int) -> dict[str, np.ndarray]:
    """Per-pose errors and fit + rollout times of ours (N) and theirs (``factor`` N)."""
    out: dict[str, list[float]] = {k: [] for k in ("ro", "to", "rp", "tp", "s_o", "s_t")}
    for t, y in poses:
        mine, s_mine = timed(lambda: dmpplus.CartesianDMPPlus(n), t, y)
        peer, s_peer = timed(lambda: MovementPrimitivesCartesianDMP(factor * n), t, y)
        (o_mine, p_mine), (o_peer, p_peer) = scores(y, mine), scores(y, peer)
        for key, value in zip(out, (o_mine, o_peer, p_mine, p_peer, s_mine, s_peer), strict=True):
            out[key].append(value)
    return {k: np.asarray(v) for k, v in out.items()}


def compare_peers(sets: dict[str, list], n_values, factor: int = 2) -> None:
    """One row per N: each set's rotation and position errors side by side."""
    rows = []
    for n in n_values:
        row: list[object] = [n, factor * n]
        times = []
        for poses in sets.values():
            s = peer_scores(poses, n, factor)
            ratio = s["ro"] / s["to"]
            row += [
                f"{np.median(s['ro']):.3g}",
                f"{np.median(s['to']):.3g}",
                f"{np.median(ratio):.3f}",
                f"{np.mean(ratio <= 1):.0%}",
                f"{np.median(s['rp'] / s['tp']):.3f}",
            ]
            times.append((s["s_o"], s["s_t"]))
        s_o, s_t = (np.concatenate(x) for x in zip(*times, strict=True))
        rows.append((*row, f"{1e3 * np.median(s_o):.2f}", f"{1e3 * np.median(s_t):.2f}"))
    header = ["N ours", "N theirs"]
    for name in sets:
        header += [f"{name}: rot ours", "rot theirs", "rot ratio", "ours <=", "pos ratio"]
    print(table(rows, (*header, "ms ours", "ms theirs")))


def _segment(old: np.ndarray, q: np.ndarray, k_a: int, k_b: int) -> np.ndarray:
    """``q`` (n, 4) moved to start at ``old[k_a]`` and bent to end at ``old[k_b]`` exactly."""
    seg = quaternion.multiply(quaternion.multiply(old[k_a], quaternion.conjugate(q[0])), q)
    miss = quaternion.log(quaternion.multiply(old[k_b], quaternion.conjugate(seg[-1])))
    bend = quaternion.exp(np.linspace(0.0, 1.0, len(q))[:, None] * miss)
    return quaternion.multiply(bend, seg)


def surgery_ratios(poses, n_values) -> None:
    rows = []
    for n in n_values:
        join_r, insert_r = [], []
        for (t1, y1), (_, y2) in zip(poses[::2], poses[1::2], strict=False):
            q1, q2 = y1[:, 3:], y2[:, 3:]
            step = t1[1] - t1[0]
            a = dmpplus.QuaternionDMPPlus(n).fit(t1, q1)
            b = dmpplus.QuaternionDMPPlus(n).fit(step * np.arange(len(q2)), q2)
            joined = dmpplus.join(a, b)
            # the second movement's world-frame increments, from the first one's goal
            moved = quaternion.multiply(
                quaternion.multiply(q2[1:], quaternion.conjugate(q2[0])), q1[-1]
            )
            both = np.vstack([q1, moved])
            batch = dmpplus.QuaternionDMPPlus(joined.n_kernels_).fit(
                step * np.arange(len(both)), both
            )
            join_r.append(
                _ratio(angle_mse(both, joined.rollout()), angle_mse(both, batch.rollout()))
            )
            old = a.rollout()
            k_a, k_b = len(q1) // 3, 2 * len(q1) // 3
            seg = _segment(old, q2[: min(len(q2), 2 * (k_b - k_a))], k_a, k_b)
            inserted = dmpplus.insert(a, t1[k_a], t1[k_b], t1[: len(seg)], seg)
            edited = np.vstack([old[:k_a], seg, old[k_b + 1 :]])
            batch = dmpplus.QuaternionDMPPlus(inserted.n_kernels_).fit(
                step * np.arange(len(edited)), edited
            )
            insert_r.append(
                _ratio(angle_mse(edited, inserted.rollout()), angle_mse(edited, batch.rollout()))
            )
        rows.append(
            (
                n,
                int(np.isfinite(join_r).sum()),
                f"{np.nanmedian(join_r):.3f}",
                int(np.isfinite(insert_r).sum()),
                f"{np.nanmedian(insert_r):.3f}",
            )
        )
    print(table(rows, ("N", "joins", "join / batch", "inserts", "insert / batch")))
    print(
        "(a pair whose batch model is exact to rounding, MSE < 1e-20, has no ratio and is left out)"
    )


def _ratio(mse: float, batch: float) -> float:
    return mse / batch if batch > 1e-20 else float("nan")


#: UJI writers whose characters the orientation models were developed and tuned on.
TUNING_WRITERS = range(1, 9)


def poses_of(writers, count: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` pose demonstrations from random pairs of the ``writers``' characters."""
    demos = [d for d in single_stroke_demos() if d.writer in writers]
    rng = np.random.default_rng(seed)
    pairs = (rng.choice(len(demos), 2, replace=False) for _ in range(count))
    return [make_pose(demos[i], demos[j]) for i, j in pairs]


def fit_cost() -> None:
    """Section 3: the pose fit's least squares by the sums and by the quadrature."""
    rows = []
    for n_samples in (2_500, 20_001):
        t = np.linspace(0.0, 20.0, n_samples)
        rotation = np.c_[0.6 * np.sin(0.4 * t), 0.3 * np.cos(0.3 * t), 0.2 * np.sin(0.5 * t)]
        q = quaternion.exp(rotation / 2)
        pose = np.c_[np.sin(t), np.cos(0.7 * t), 0.1 * t, q]
        chart = np.c_[
            pose[:, :3], 2 * quaternion.log(quaternion.multiply(q[-1], quaternion.conjugate(q)))
        ]
        for n in (10, 50, 300):
            model = dmpplus.CartesianDMPPlus(n).fit(t, pose)
            free = np.arange(n)
            fit = median_seconds(lambda n=n, t=t, y=pose: dmpplus.CartesianDMPPlus(n).fit(t, y), 5)
            cells = [f"{fit * 1e3:.0f}"]
            for quadrature in (False, True):

                def solve(m=model.dmp_, f=free, t=t, y=chart, qd=quadrature):
                    return relearning.fit_through_integrator(m, f, t, y, quadrature=qd)

                seconds = median_seconds(solve, 5, warmup=1)
                probe = copy.deepcopy(model.dmp_)
                probe.weights_, probe.biases_ = solve()
                cells += [f"{seconds * 1e3:.0f}", f"{dmpplus.mse(chart, probe.rollout(t=t)):.3g}"]
            way = "quadrature" if relearning.prefers_quadrature(model.dmp_, free, t) else "samples"
            rows.append((f"{n_samples:,}", n, way, *cells))
    header = ("samples", "N", "way as run", "fit ms", "sums ms", "sums MSE", "quadrature ms")
    print(table(rows, (*header, "quadrature MSE")))
    print(
        "   (medians of 5; MSE of the chart's reproduction, position and 2 log(g q̄), with the\n"
        "   lines of each way; the fit takes the quadrature when its grid, 64 points per kernel\n"
        "   spacing, is under half the samples it would otherwise integrate)"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", type=int, default=200, help="held-apart poses (200)")
    parser.add_argument(
        "--tuning-poses", type=int, default=100, help="poses of the tuning set (100)"
    )
    parser.add_argument(
        "--sections",
        type=int,
        nargs="+",
        choices=(1, 2, 3),
        default=[1, 2, 3],
        metavar="K",
        help="run only these sections: 1 beside CartesianDMP, 2 surgery, 3 the fit's cost",
    )
    args = parser.parse_args(argv)
    if args.sections == [3]:
        fit_cost()
        return
    sets = {
        "tuning 1-8": poses_of(TUNING_WRITERS, args.tuning_poses, seed=1),
        "held apart 9-11": poses_of(HELD_APART_WRITERS, args.poses),
    }
    for name, poses in sets.items():
        lengths = [len(t) for t, _ in poses]
        print(
            f"{name}: {len(poses)} poses, {min(lengths)}-{max(lengths)} samples "
            f"(median {int(np.median(lengths))}) at 100 Hz"
        )
    if 1 in args.sections:
        print("\n1. CartesianDMPPlus (N kernels) vs movement_primitives CartesianDMP (2N per dim)")
        compare_peers(sets, (5, 10, 15, 20))
        print("\nthe same with as many weights per dimension as we have kernels")
        compare_peers(sets, (5, 10, 20), factor=1)
    if 2 in args.sections:
        print("\n2. QuaternionDMPPlus surgery against batch learning, same N (held apart)")
        surgery_ratios(sets["held apart 9-11"], (10, 20, 50))
    if 3 in args.sections:
        print("\n3. the pose fit's cost: least squares on the reproduction, two ways")
        fit_cost()


if __name__ == "__main__":
    main()
