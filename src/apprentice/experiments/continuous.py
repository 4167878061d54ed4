"""Experiment 7: a model is a curve in time, and nothing happens after its end (issue 14).

Two measurements on UJI characters, shared by ``apprentice reproduce`` and
``benchmarks/bench_dmpplus.py``:

- **Step invariance.** A DMP+ learned at the demonstration's step is rolled out at a quarter of
  it and at 0.85 of it; each rollout's MSE is taken against the demonstration's cubic spline on
  that grid (the curve through its samples) and divided by the MSE at the training step.
- **After the end.** Characters cut at 80 % of their duration end while moving; on a grid
  running to three times the duration, the largest distance from the goal after ``T`` (over the
  character's extent) and the largest acceleration after ``T`` (over the largest before it).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
from scipy.interpolate import CubicSpline

import dmpplus
from apprentice.experiments.report import Section, md_table
from apprentice.experiments.uji import Demo

__all__ = ["CLAIM", "continuous_section", "end_figures", "step_ratios"]

#: what experiment 7 checks
CLAIM = (
    "(Issue 14) A model is a curve in time: rolled out at dt/4 or 0.85 dt its median MSE is "
    "within 1.2x of the MSE at the training step (N = 10 and 50); after the end the forcing "
    "vanishes and the system settles on the goal without a jolt (median largest distance after "
    "T <= 0.05x the extent, largest acceleration after T <= 4x the largest during the movement)."
)

#: the rollout steps, as fractions of the training step
FRACTIONS = (0.25, 0.85)

#: how much of each character is kept for the end measurement
CUT = 0.8

#: figures before dmpplus 1.0, for the report: the issue's measurements (UJI) and this
#: project's run of the previous dmpplus on writers 9-11 cut at 80 % (end, N = 10)
BEFORE_STEP_RATIOS: dict[int, dict[str, float]] = {
    10: {"dt/2": 2.0, "dt/10": 3.4, "0.85 dt": 1.19},
    50: {"dt/2": 122.0, "dt/10": 365.0},
}
BEFORE = {
    **{f"step_ratio_n{n}": ratios for n, ratios in BEFORE_STEP_RATIOS.items()},
    "end_n10": {"distance": 0.83, "acceleration": 2.18},
    "exponential_over_linear": 1.58,
    "join_over_batch": {"10": 1.44, "20": 1.48, "50": 2.82},
}

#: how the other sections' numbers moved with dmpplus 1.0 (continuous time, the stop, eq. 10,
#: the layout of eq. 8'), for the report
MOVED = (
    "How the other sections' numbers moved with dmpplus 1.0: DMP+ exponential was 1.58x less "
    "accurate than linear on UJI with the earlier width rule (each kernel about 6 % wider in "
    "time, shifted later, alpha_x capped); with eq. 8' (the linear layout's supports in time, "
    "no cap) the ratio in the accuracy section is close to 1. Join's median MSE over batch "
    "learning was 1.44 / 1.48 / 2.82 at N = 10 / 20 / 50 with LWR on the rollouts; the joining "
    "section now re-learns by least squares on position (eq. 10), and the insertion section "
    "too. Every model is now learned from the continuous target (eq. 1b) and reproduced "
    "exactly (eq. 1a), so every MSE of the sections before this one moved with it."
)


class Learner(Protocol):
    """A movement model learned by ``fit(t, y)``, which returns the fitted model."""

    def fit(self, t: np.ndarray, y: np.ndarray) -> Learner: ...


def _dmpplus_rollout(model: Learner, grid: np.ndarray) -> np.ndarray:
    """The default rollout of :func:`step_ratios`: a DMP+ at the times ``grid`` (n,)."""
    if not isinstance(model, dmpplus.DMPPlus):
        raise TypeError(f"pass a rollout for a {type(model).__name__}: the default is DMP+'s")
    return model.rollout(t=grid)


def step_ratios(
    demos: Sequence[Demo],
    n_kernels: int,
    make: Callable[[int], Learner] | None = None,
    rollout: Callable[[Learner, np.ndarray], np.ndarray] = _dmpplus_rollout,
) -> dict[float, float]:
    """Median MSE(step) / MSE(training step) for each of :data:`FRACTIONS`.

    ``make(n)`` and ``rollout(model, grid)`` default to DMP+ linear; a peer can be passed.
    """
    make = make or (lambda n: dmpplus.DMPPlus(n))
    ratios: dict[float, list[float]] = {f: [] for f in FRACTIONS}
    for d in demos:
        t = d.t - d.t[0]
        spline = CubicSpline(t, d.y, axis=0)
        model = make(n_kernels).fit(d.t, d.y)
        base = dmpplus.mse(d.y, rollout(model, t))
        for f in FRACTIONS:
            step = t[-1] / (len(t) - 1) * f
            grid = np.arange(0.0, t[-1] + 1e-9 * step, step)
            ratios[f].append(dmpplus.mse(spline(grid), rollout(model, grid)) / base)
    return {f: float(np.median(v)) for f, v in ratios.items()}


def end_figures(demos: Sequence[Demo], n_kernels: int) -> dict[str, float]:
    """Medians of the largest distance and acceleration after the end, see the module notes."""
    distance, acceleration = [], []
    for d in demos:
        k = int(CUT * len(d.t))
        t, y = d.t[:k] - d.t[0], d.y[:k]
        if k < 4 or not np.any(y[-1] != y[-2]):
            continue  # too short, or at rest where it was cut
        m = dmpplus.DMPPlus(n_kernels).fit(t, y)
        grid = np.linspace(0.0, 3 * t[-1], 12 * (k - 1) + 1)
        sim = m.simulate(t=grid)
        after = grid > t[-1]
        extent = float(np.ptp(y, axis=0).max())
        distance.append(np.linalg.norm(sim.y[after] - m.goal_, axis=1).max() / extent)
        acc = np.linalg.norm(sim.ydd, axis=1)
        acceleration.append(acc[after].max() / acc[~after].max())
    return {
        "cut": len(distance),
        "distance": float(np.median(distance)),
        "acceleration": float(np.median(acceleration)),
    }


def continuous_section(demos: Sequence[Demo], tick: Callable[[], None] | None = None) -> Section:
    """Experiment 7's section: step invariance at N = 10, 50 and the end at N = 10, 20, 50."""
    steps = {}
    for n in (10, 50):
        steps[n] = step_ratios(demos, n)
        if tick:
            tick()
    ends = {}
    for n in (10, 20, 50):
        ends[n] = end_figures(demos, n)
        if tick:
            tick()
    step_ok = all(r <= 1.2 for v in steps.values() for r in v.values())
    end_ok = all(e["distance"] <= 0.05 and e["acceleration"] <= 4.0 for e in ends.values())
    verdict = (
        f"Step invariance {'holds' if step_ok else 'does not hold'} (every ratio "
        f"{'<=' if step_ok else 'not all <='} 1.2); after the end the goals "
        f"{'hold' if end_ok else 'do not all hold'}. Before dmpplus 1.0 the same model was a "
        "recurrence at its training step: x2.0 at dt/2 and x1.19 at 0.85 dt at N = 10, x122 at "
        "dt/2 at N = 50 (the issue's UJI figures), and cut characters wandered 0.83x their "
        "extent after T (median, N = 10, writers 9-11)."
    )
    step_rows = [
        (n, *(v[f] for f in FRACTIONS), BEFORE_STEP_RATIOS[n].get("dt/2", "-"))
        for n, v in steps.items()
    ]
    end_rows = [(n, e["cut"], e["distance"], e["acceleration"]) for n, e in ends.items()]
    return Section(
        "continuous",
        "A curve in time, and nothing after the end",
        CLAIM,
        verdict,
        tables=[
            md_table(("N", "MSE at dt/4 / at dt", "at 0.85 dt / at dt", "before: dt/2"), step_rows),
            md_table(
                ("N", "characters cut", "distance after T / extent", "acc after / during"), end_rows
            ),
        ],
        numbers={
            "step_ratios": {str(n): {str(f): r for f, r in v.items()} for n, v in steps.items()},
            "end": {str(n): e for n, e in ends.items()},
            "before": BEFORE,
        },
        notes=[
            "Rollouts at other steps are scored against the demonstration's cubic spline on "
            "that grid. The end is measured on characters cut at 80 % of their duration, so "
            "that they end while moving.",
            MOVED,
        ],
    )
