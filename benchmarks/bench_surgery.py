"""Accuracy of join and insert against batch learning, and their cost as N grows.

Run: ``.venv/bin/python benchmarks/bench_surgery.py`` (``--quick`` for fewer UJI cases)

1. On UJI characters, at N = 10, 20 and 50: the median MSE ratio of join / batch learning
   (pairs of characters) and insert / batch learning (a middle segment replaced by a piece of
   another character, 0.5 to 2 times as long), and the median ratio of the junction's peak
   acceleration, join / batch (targets: <= 1.0, <= 1.0, <= 1.3). Two figures each: writers 1-8,
   on which the constants were tuned, and writers 9-11, held apart. Beside join, the MSE of
   what it follows: the two models' own reproductions end to end.
2. On fixed trajectories (20 s, 2-D, 1,001 to 20,001 samples), for N = 10, 100, 1000: the
   median time of ``join`` and ``insert`` as a whole, the part of it spent re-learning kernels
   (least squares on position through the integrator, eq. 10 of ``dmpplus.relearning``), and
   how many kernels were re-learned. The re-learning should stay flat in N and in the number of
   samples; what grows is the copy of the untouched kernels and the reproductions of the
   inputs, which are O(n_samples + N).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

# Single-threaded BLAS for the timings: on a shared machine, BLAS threads waiting for a core
# make the small products of the re-learning a hundred times slower, and the figures noise.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dmpplus  # noqa: E402
from _timing import best_seconds, median_seconds, table  # noqa: E402
from dmpplus import relearning, surgery  # noqa: E402

#: sample counts and kernel counts of the cost table
SAMPLES = (1_001, 5_001, 20_001)
KERNELS = (10, 100, 1000)


class RelearnCall:
    """Records the arguments of the surgery module's re-learning call, to time it alone."""

    def __init__(self):
        self.args: tuple = ()
        self.kwargs: dict = {}
        self._fit = surgery.fit_through_integrator

    def __enter__(self):
        def recorded(*args, **kwargs):
            self.args, self.kwargs = args, kwargs
            return self._fit(*args, **kwargs)

        surgery.fit_through_integrator = recorded
        return self

    def __exit__(self, *exc):
        surgery.fit_through_integrator = self._fit

    def seconds(self, quadrature: bool | None) -> float:
        """Best time of the recorded call, at the samples (False) or as chosen (None)."""
        kwargs = {**self.kwargs, "quadrature": quadrature}
        return best_seconds(lambda: self._fit(*self.args, **kwargs), 9)

    def chosen(self) -> str:
        """Which way the re-learning took the sums: "quadrature" or "samples"."""
        model, free, t = self.args[:3]
        return "quadrature" if relearning.prefers_quadrature(model, free, t) else "samples"


def accuracy_against_batch(n_pairs: int) -> None:
    from apprentice.experiments.insertion import insert_case, uji_cases
    from apprentice.experiments.joining import join_pair, random_pairs
    from apprentice.experiments.uji import single_stroke_demos

    demos = single_stroke_demos()
    sets = {
        "writers 1-8 (tuning)": [d for d in demos if d.writer <= 8],
        "writers 9-11 (held apart)": [d for d in demos if d.writer > 8],
    }
    rows = []
    for name, chars in sets.items():
        pairs = random_pairs(len(chars), n_pairs, seed=1)
        cases = list(uji_cases(chars, n_pairs, seed=1))
        for n in (10, 20, 50):
            ratios: dict[str, list[float]] = {k: [] for k in COLUMNS}
            below = 0
            for i, j in pairs:
                models = tuple(dmpplus.DMPPlus(n).fit(chars[k].t, chars[k].y) for k in (i, j))
                r = join_pair(chars[i], chars[j], n_kernels=n, models=models)
                inputs = dmpplus.mse(r["y"], end_to_end(*models))
                for key in ("join", "oracle", "floor", "batch_layout"):
                    ratios[key.removeprefix("batch_")].append(r[f"mse_{key}"] / r["mse_batch"])
                ratios["inputs"].append(inputs / r["mse_batch"])
                ratios["join / layout"].append(r["mse_join"] / r["mse_batch_layout"])
                ratios["acc"].append(r["rough_join"]["peak_acc"] / r["rough_batch"]["peak_acc"])
                # the bounds' order: floor <= oracle (any forcing) <= join (the same kernels)
                below += r["mse_floor"] > r["mse_oracle"] * (1 + 1e-6)
                below += r["mse_oracle"] > r["mse_join"] * (1 + 1e-6)
            for c in cases:
                d = c["target"]
                n_new = max(3, round(n * len(c["piece"]) / len(d.t)))  # as dense as the old
                r = insert_case(d.t, d.y, c["i1"], c["i2"], c["piece"], n, n_new)
                ratios["insert"].append(r["mse_insert"] / r["mse_batch"])
            if below:
                raise AssertionError(f"floor <= oracle <= join fails {below} times (N = {n})")
            rows.append(
                (name, n, *(f"{np.median(ratios[k]):{f}}" for k, (_, f) in COLUMNS.items()))
            )
    print(f"1. against batch learning on UJI ({n_pairs} pairs and {n_pairs} insertions per set)")
    print(table(rows, ("characters", "N", *(head for head, _ in COLUMNS.values()))))
    print(
        "   medians of per-pair ratios; targets: join / batch <= 1.0, insert / batch <= 1.0,\n"
        "   junction acc <= 1.3 (held-apart writers). Two batch models of the concatenation:\n"
        "   'batch', DMPPlus.fit with the joined model's kernel count laid out evenly (eq. 8),\n"
        "   and 'layout', DMPPlus.fit's own regression on the joined model's kernels (each\n"
        "   input's N kernels over its own duration).\n"
        "   inputs: the two models' own reproductions placed end to end (what join follows).\n"
        "   oracle: join's re-learned kernels fitted to the demonstration itself (eq. 10 at\n"
        "   the samples, no jerk term; joining.join_oracle): the least MSE any lines of those\n"
        "   kernels reach, knowing what join does not.\n"
        "   floor: the part of join's MSE that no re-learning of its re-learned kernels can\n"
        "   change (the error before their support, and after it up to the best free response\n"
        "   of eq. 1; inside it counted as exact; joining.join_floor): a lower bound of join\n"
        "   with any forcing on the junction. Checked on every pair: floor <= oracle <= join\n"
    )


#: the columns of section 1: key -> (heading, format of the median)
COLUMNS = {
    "join": ("join / batch", ".3f"),
    "inputs": ("inputs / batch", ".3f"),
    "oracle": ("oracle / batch", ".3f"),
    "floor": ("floor / batch", ".3f"),
    "layout": ("layout / batch", ".3f"),
    "join / layout": ("join / layout", ".3f"),
    "insert": ("insert / batch", ".3f"),
    "acc": ("junction acc", ".2f"),
}


def end_to_end(first: dmpplus.DMPPlus, second: dmpplus.DMPPlus) -> np.ndarray:
    """The two models' reproductions, the second moved to start at the first's goal, (n, D)."""
    tail = second.rollout()[1:] - second.y0_ + first.goal_
    return np.vstack([first.rollout(), tail])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer UJI cases")
    parser.add_argument(
        "--sections",
        type=int,
        nargs="+",
        choices=(1, 2),
        default=[1, 2],
        metavar="K",
        help="run only these of the numbered sections 1-2 (default: both), e.g. --sections 1",
    )
    args = parser.parse_args()
    if 1 in args.sections:
        accuracy_against_batch(40 if args.quick else 200)
    if 2 in args.sections:
        cost_against_kernels()


def cost_against_kernels() -> None:
    rows = []
    for n_samples in SAMPLES:
        t = np.linspace(0.0, 20.0, n_samples)
        y1 = np.c_[np.sin(t), np.cos(0.7 * t)]
        y2 = np.c_[np.cos(0.5 * t), np.sin(0.3 * t) ** 2]
        k_a, k_b = (4 * n_samples) // 10, (9 * n_samples) // 20  # the stretch insert replaces
        for n in KERNELS:
            if n > n_samples // 4:
                continue  # more kernels than the samples can support
            first, second = dmpplus.DMPPlus(n).fit(t, y1), dmpplus.DMPPlus(n).fit(t, y2)
            old = first.rollout()
            s = np.linspace(0, 1, n_samples // 10 + 1)[:, None]
            seg = old[k_a] + (old[k_b] - old[k_a]) * s + 0.3 * np.sin(np.pi * s)
            operations = {
                "join": lambda a=first, b=second: dmpplus.join(a, b),
                "insert": lambda a=first, g=seg, ka=k_a, kb=k_b, tt=t: dmpplus.insert(
                    a, tt[ka], tt[kb], tt[: len(g)], g, n_kernels=10
                ),
            }
            for name, op in operations.items():
                total = median_seconds(op, 5, warmup=1)
                with RelearnCall() as call:
                    result = op()
                rows.append(
                    (
                        name,
                        f"{n_samples:,}",
                        n,
                        f"{total * 1e3:.1f}",
                        f"{call.seconds(False) * 1e3:.2f}",
                        f"{call.seconds(None) * 1e3:.2f}",
                        call.chosen(),
                        len(result.relearned_kernels_),
                    )
                )
    print(
        "2. join and insert on 2-D trajectories of 20 s"
        " (total: median of 5; re-learning: best of 9)"
    )
    header = ("operation", "samples", "N", "total ms", "re-learning ms: at samples")
    print(table(rows, (*header, "as run", "way", "kernels re-learned")))
    print(
        "re-learning at the samples (eq. 10 summed over them) and as run (by quadrature where\n"
        "the samples are denser than the forcing step, eq. 10'); insert re-learns its 10 new\n"
        "kernels plus the old ones reaching a junction. The total is O(samples + N): the\n"
        "copy of the kernels and the reproductions of the inputs"
    )


if __name__ == "__main__":
    main()
