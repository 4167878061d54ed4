"""Speed and accuracy of dmpplus against movement_primitives and pydmps, side by side.

Run: ``.venv/bin/python benchmarks/bench_dmpplus.py`` (``--quick`` for fewer repeats).

Prints, all measured in this one run on the same trajectories:

1. fit + rollout of a 2-D, 200-sample trajectory with 20 kernels: median time per formulation
   and per peer, and each peer's time as a multiple of DMP+ linear's (target: >= 10x faster than
   movement_primitives);
2. rollout throughput on a long trajectory, in sample-dimensions per second (target >= 5e6);
3. fit time for 100k samples at N = 10 and N = 1000 (target: within 3x, learning is O(samples));
4. reproduction MSE beside each peer on the same curve and on UJI characters, and how the MSE of
   each formulation falls as N grows;
5. the step-by-step API (``integrator()`` / ``step`` with its forcing), 7-D, N = 50: median
   microseconds per step beside movement_primitives' ``DMP.step`` (target <= 10 us), and the
   same for a pose (``CartesianDMPPlus``, position and quaternion) beside ``CartesianDMP.step``;
6. a model is a curve in time: median MSE of rollouts at dt/4 and 0.85 dt (against the
   demonstration's cubic spline on that grid) over the MSE at the training step, N = 10 and 50
   (target <= 1.2), beside movement_primitives rolled out at the same steps;
7. nothing after the end: characters cut at 80 % of their duration (so they end moving),
   largest distance from the goal after T over the extent and largest acceleration after T over
   the largest before it, medians (targets <= 0.05 and <= 4);
8. several demonstrations: six demonstrations of a character (six writers) predict a seventh
   (its own start, goal and duration) against one demonstration, median MSE (target: lower);
9. DMP+ exponential against linear (the layout of eq. 8'), median MSE ratio.

Sections 6-9 print two figures: UJI writers 1-8 (the set every constant was tuned on) and
writers 9-11 (held apart, never tuned on). Timings on a shared machine are noisy: compare the
columns of one run, not runs.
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


#: UJI writers whose characters tuned the constants; the others are held apart.
TUNING_WRITERS = range(1, 9)


def uji_sets(every: int = 1) -> dict:
    """The single-stroke UJI characters split into the tuning and the held-apart writers."""
    from apprentice.experiments.uji import single_stroke_demos

    demos = single_stroke_demos()
    return {
        "writers 1-8 (tuning)": [d for d in demos if d.writer in TUNING_WRITERS][::every],
        "writers 9-11 (held apart)": [d for d in demos if d.writer not in TUNING_WRITERS][::every],
    }


def step_speed(repeats: int) -> None:
    t = np.linspace(0.0, 2.0, 401)
    y = np.column_stack([np.sin((j + 1) * t) + 0.1 * j for j in range(7)])
    model = dmpplus.DMPPlus(50).fit(t, y)
    h, n = 0.001, 500

    def ours() -> None:
        stepper, forcing = model.integrator()
        for k in range(1, n + 1):
            stepper.step(forcing(k * h), h)

    rows = [("dmpplus integrator().step + forcing", median_seconds(ours, repeats) / n)]
    if available_peers().get("movement_primitives"):
        from movement_primitives.dmp import DMP

        peer = DMP(n_dims=7, execution_time=2.0, dt=h, n_weights_per_dim=50)
        peer.imitate(t, y)

        def theirs() -> None:
            peer.reset()
            yk, ydk = peer.start_y.copy(), peer.start_yd.copy()
            for _ in range(n):
                yk, ydk = peer.step(yk, ydk)

        rows.append(("movement_primitives DMP.step", median_seconds(theirs, repeats) / n))
    rows += pose_step_speed(t, h, n, repeats)
    print("5. one step of the step-by-step API, 7-D, N = 50, 1 kHz (median of loops of 500)")
    print(table([(name, f"{sec * 1e6:.1f}") for name, sec in rows], ("API", "us per step")))
    print("   target: <= 10 us per step\n")


def pose_step_speed(t: np.ndarray, h: float, n: int, repeats: int) -> list[tuple[str, float]]:
    """One step of a pose model (position and quaternion, 7 columns, 6-D chart), N = 50."""
    from dmpplus import quaternion

    s = t / t[-1]
    pose = np.c_[np.sin(t), np.cos(t), s, quaternion.exp(np.c_[np.sin(np.pi * s), s, s**2] / 2)]
    model = dmpplus.CartesianDMPPlus(50).fit(t, pose)

    def ours() -> None:
        stepper, forcing = model.integrator()
        for k in range(1, n + 1):
            stepper.step(forcing(k * h), h)

    rows = [
        ("dmpplus CartesianDMPPlus integrator().step + forcing", median_seconds(ours, repeats) / n)
    ]
    if available_peers().get("movement_primitives"):
        from movement_primitives.dmp import CartesianDMP

        peer = CartesianDMP(execution_time=float(t[-1]), dt=h, n_weights_per_dim=50)
        peer.imitate(t, pose)
        peer.configure(start_y=pose[0], goal_y=pose[-1])

        def theirs() -> None:
            peer.reset()
            yk, ydk = pose[0].copy(), np.zeros(6)
            for _ in range(n):
                yk, ydk = peer.step(yk, ydk)

        rows.append(("movement_primitives CartesianDMP.step", median_seconds(theirs, repeats) / n))
    return rows


def step_invariance() -> None:
    from apprentice.experiments.continuous import FRACTIONS, step_ratios

    def peer_rollout(m, grid):
        m.dmp_.dt_ = float(grid[1] - grid[0])
        times, yy = m.dmp_.open_loop(run_t=float(grid[-1]))
        return np.column_stack([np.interp(grid, times, yy[:, j]) for j in range(yy.shape[1])])

    rows = []
    for name, demos in uji_sets(every=4).items():
        for n in (10, 50):
            ratios = step_ratios(demos, n)
            rows.append((name, n, "DMP+ linear", *(f"{ratios[f]:.2f}" for f in FRACTIONS)))
            if available_peers().get("movement_primitives"):
                ratios = step_ratios(
                    demos, n, lambda k: make_peer("movement_primitives", k), peer_rollout
                )
                rows.append(
                    (name, n, "movement_primitives", *(f"{ratios[f]:.2f}" for f in FRACTIONS))
                )
    print("6. the same curve at any step: median MSE(step) / MSE(training step) on UJI")
    print(table(rows, ("characters", "N", "formulation", "dt / 4", "0.85 dt")))
    print("   target: <= 1.2 at both steps, N = 10 and 50 (held-apart writers)\n")


def end_behaviour() -> None:
    from apprentice.experiments.continuous import end_figures

    rows = []
    for name, demos in uji_sets(every=2).items():
        for n in (10, 20, 50):
            e = end_figures(demos, n)
            rows.append((name, n, e["cut"], f"{e['distance']:.3f}", f"{e['acceleration']:.2f}"))
    print("7. after the end: UJI characters cut at 80 % of their duration (medians)")
    print(table(rows, ("characters", "N", "cut", "distance / extent", "acc after / before")))
    print("   targets: distance <= 0.05 x extent, acceleration <= 4x\n")


def several_demonstrations() -> None:
    rows = []
    for name, demos in uji_sets().items():
        by_label: dict[str, list] = {}
        for d in demos:
            by_label.setdefault(d.label, []).append(d)
        for n in (10, 20):
            one, many = [], []
            for group in by_label.values():
                if len(group) < 4:
                    continue
                for test in group[:7]:  # each left out in turn
                    train = [d for d in group[:7] if d is not test]
                    grid = test.t - test.t[0]

                    def predict(m, test=test, grid=grid):
                        tau = grid[-1] / m.duration_
                        return m.rollout(t=grid, tau=tau, y0=test.y[0], goal=test.y[-1])

                    joint = dmpplus.DMPPlus(n).fit([d.t for d in train], [d.y for d in train])
                    many.append(dmpplus.mse(test.y, predict(joint)))
                    singles = [dmpplus.DMPPlus(n).fit(d.t, d.y) for d in train]
                    one.append(np.median([dmpplus.mse(test.y, predict(m)) for m in singles]))
            rows.append((name, n, len(many), f"{np.median(one):.3e}", f"{np.median(many):.3e}"))
    print("8. predicting a left-out demonstration of a character from the others of its label")
    print("   (6 others among writers 1-8, 5 among writers 9-11; median MSE, m^2)")
    print(table(rows, ("characters", "N", "cases", "from one (median)", "from all others")))
    print("   target: from all others < from one\n")


def exponential_against_linear() -> None:
    rows = []
    for name, demos in uji_sets(every=3).items():
        for n in (10, 20, 50):
            ratios = [
                dmpplus.mse(d.y, dmpplus.DMPPlus(n, decay="exponential").fit(d.t, d.y).rollout())
                / dmpplus.mse(d.y, dmpplus.DMPPlus(n).fit(d.t, d.y).rollout())
                for d in demos
            ]
            rows.append((name, n, f"{np.median(ratios):.3f}"))
    print("9. DMP+ exponential (eq. 8') against linear, median MSE ratio on UJI")
    print(table(rows, ("characters", "N", "exponential / linear")))
    print("   the paper: 'almost identical'\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument(
        "--sections",
        type=int,
        nargs="+",
        choices=range(1, 10),
        default=list(range(1, 10)),
        metavar="K",
        help="run only these of the numbered sections 1-9 (default: all), e.g. --sections 5",
    )
    args = parser.parse_args()
    sections = {
        1: lambda: fit_and_rollout_speed(repeats=50 if args.quick else 300),
        2: rollout_throughput,
        3: fit_cost_against_kernels,
        4: accuracy_beside_peers,
        5: lambda: step_speed(repeats=20 if args.quick else 100),
        6: step_invariance,
        7: end_behaviour,
        8: several_demonstrations,
        9: exponential_against_linear,
    }
    print("peers installed:", available_peers(), "\n")
    for k in sorted(set(args.sections)):
        sections[k]()


if __name__ == "__main__":
    main()
