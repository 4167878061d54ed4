"""Experiment 3 (Fig. 3): joining two primitives (Algorithm 3) against batch learning.

The reference is the concatenated demonstration: the second character translated so that it
starts where the first ends, its times shifted by the first's duration, the shared junction
sample kept once. Batch learning fits one DMP+ (linear decay) with as many kernels as the joined
model has to that concatenation; both are rolled out at its times and scored with eq. (7).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

import dmpplus
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import paired_ratio, summary, wilcoxon_paired
from apprentice.experiments.uji import Demo
from apprentice.fileio import save_figure
from dmpplus.kernels import TRUNCATION_SLACK, Kernels
from dmpplus.relearning import fit_through_integrator
from dmpplus.transformation import discretise

__all__ = [
    "CLAIM",
    "JOIN_TARGET",
    "LaidOutDMPPlus",
    "concatenate",
    "join_floor",
    "join_oracle",
    "join_pair",
    "joining_section",
    "junction_roughness",
    "random_pairs",
]

#: the issue's target for the median MSE ratio join / batch
JOIN_TARGET = 1.5
#: what experiment 3 checks
CLAIM = (
    "Joining two learned primitives is as accurate as learning the whole trajectory at once "
    "with the same number of kernels, and smooth in position, velocity and acceleration at "
    "the junction, re-learning only a constant number of kernels."
)
#: kernels per character at which the re-learned count of the "a"+"b" join is checked
RELEARN_NS = (10, 100, 1000)
#: samples either side of the junction in which smoothness is measured
WINDOW = 5


def concatenate(t1, y1, t2, y2) -> tuple[np.ndarray, np.ndarray]:
    """The second demonstration appended to the first, starting at the first's end.

    Parameters
    ----------
    t1 : array, shape (P1,)
    y1 : array, shape (P1, D)
    t2 : array, shape (P2,)
    y2 : array, shape (P2, D)

    Returns
    -------
    t : array, shape (P1 + P2 - 1,)
        ``t1`` then ``t2`` shifted to start at ``t1[-1]`` (its first sample dropped).
    y : array, shape (P1 + P2 - 1, D)
        ``y1`` then ``y2 - y2[0] + y1[-1]`` (its first sample dropped).
    """
    t1, t2 = np.asarray(t1, float), np.asarray(t2, float)
    y1, y2 = np.atleast_2d(np.asarray(y1, float)), np.atleast_2d(np.asarray(y2, float))
    t = np.concatenate([t1, (t2[1:] - t2[0]) + t1[-1]])
    y = np.vstack([y1, y2[1:] - y2[0] + y1[-1]])
    return t, y


def n_kernels_of(model) -> int:
    """Number of kernels of a fitted ``dmpplus`` model."""
    return int(np.asarray(model.centers_).size)


def junction_roughness(y: np.ndarray, dt: float, index: int) -> dict[str, float]:
    """Peak acceleration and peak change of acceleration around sample ``index``.

    Parameters
    ----------
    y : array, shape (P, D)
        Positions sampled every ``dt`` seconds.
    dt : float
    index : int
        The junction sample.

    Returns
    -------
    dict
        ``peak_acc``, the largest absolute ÿ (m/s², finite differences), and ``peak_jump``, the
        largest absolute Δÿ between consecutive samples, both over the samples within
        :data:`WINDOW` of ``index``, over dimensions.
    """
    acc = np.gradient(np.gradient(y, dt, axis=0), dt, axis=0)
    lo, hi = max(index - WINDOW, 0), min(index + WINDOW + 1, len(y))
    a = acc[lo:hi]
    return {
        "peak_acc": float(np.abs(a).max()),
        "peak_jump": float(np.abs(np.diff(a, axis=0)).max()) if len(a) > 1 else 0.0,
    }


class LaidOutDMPPlus(dmpplus.DMPPlus):
    """DMP+ (linear decay) learned as :meth:`dmpplus.DMPPlus.fit` learns, on a given kernel layout.

    Batch learning "with the same kernels" as a joined model: its centres, widths and radii
    (in phase, over the whole movement) instead of eq. (8)'s even layout. dmpplus takes no
    layout in ``fit``; this subclass replaces the layout step only (``_start_learning``), so
    the regression, the target and the rollout are the library's own.

    Parameters
    ----------
    layout : Kernels
        Centres, widths and radii, each (N,), centres increasing.
    """

    def __init__(self, layout: Kernels):
        super().__init__(n_kernels=int(layout.centers.shape[0]), decay="linear")
        self.layout = layout

    def _start_learning(self) -> None:
        super()._start_learning()
        self.centers_ = np.array(self.layout.centers, dtype=float)
        self.widths_ = np.array(self.layout.widths, dtype=float)
        self.radii_ = np.array(self.layout.radii, dtype=float)


def join_floor(joined: dmpplus.DMPPlus, t: np.ndarray, y: np.ndarray, y_join: np.ndarray) -> float:
    """The part of a join's MSE that no re-learning of its re-learned kernels can change, m².

    Before the re-learned kernels' support ``[t_a, t_b]`` (in time) the joined rollout does
    not depend on their lines: its error there is fixed. After ``t_b`` the forcing does not
    either, so any re-learning changes the rollout only by a free response of eq. (1) from
    the state it leaves at ``t_b``, ``C exp(A (t - t_b)) z``, ``z`` (2, D) free. The floor is

    .. math:: \\frac{1}{P}\\Big(\\sum_{t_k < t_a} \\lVert e_k \\rVert^2 +
       \\min_z \\sum_{t_k > t_b} \\lVert e_k - C e^{A (t_k - t_b)} z \\rVert^2\\Big),
       \\qquad e = y - y_{join}

    with the samples inside the support counted as exact: a lower bound of the MSE of any
    forcing whatever on ``[t_a, t_b]``, the re-learned kernels' lines included.

    Parameters
    ----------
    joined : DMPPlus
        From :func:`dmpplus.join` (``relearned_kernels_`` set, ``tau = 1``).
    t : array, shape (P,)
        Times from the start of the joined movement.
    y, y_join : array, shape (P, D)
        The concatenated demonstration and the joined model's rollout at ``t``.

    Returns
    -------
    float
    """
    free = joined.relearned_kernels_
    reach = joined.radii_[free] * (1.0 + TRUNCATION_SLACK)
    start, period = joined.phase_start_, joined.phase_period_
    t_a = float((start - joined.centers_[free] - reach).min() * period)
    t_b = float((start - joined.centers_[free] + reach).max() * period)
    e = np.asarray(y, float) - np.asarray(y_join, float)
    before = float(np.sum(e[t < t_a] ** 2))
    after = t > t_b
    if not after.any():
        return before / e.shape[0]
    phi = discretise(t[after] - t_b, joined.gains)[0]  # (n_after, 2, 2)
    response = phi[:, 0, :]  # position of the free response to each state component
    z, *_ = np.linalg.lstsq(response, e[after], rcond=None)
    return (before + float(np.sum((e[after] - response @ z) ** 2))) / e.shape[0]


def join_oracle(joined: dmpplus.DMPPlus, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The joined model with its re-learned kernels fitted to the demonstration itself.

    Eq. (10) of :mod:`dmpplus.relearning` without the jerk term, summed at the samples of the
    concatenated demonstration instead of the two reproductions: the least MSE any lines of
    the same kernels can reach (an oracle: join knows no demonstration).

    Parameters
    ----------
    joined : DMPPlus
        From :func:`dmpplus.join`.
    t : array, shape (P,)
        Times from the start of the joined movement.
    y : array, shape (P, D)
        The concatenated demonstration.

    Returns
    -------
    array, shape (P, D)
        The oracle's rollout at ``t``.
    """
    oracle = copy.deepcopy(joined)
    free = joined.relearned_kernels_
    w, b = fit_through_integrator(oracle, free, t, y, quadrature=False, smoothing=0.0)
    oracle.weights_[free], oracle.biases_[free] = w, b
    return oracle.rollout(t=t)


def join_pair(first: Demo, second: Demo, n_kernels: int = 10, models: tuple | None = None) -> dict:
    """Join two characters and batch-learn their concatenation.

    Parameters
    ----------
    first, second : Demo
    n_kernels : int
        Kernels of each single-character model.
    models : (DMPPlus, DMPPlus), optional
        Already fitted models of ``first`` and ``second``.

    Returns
    -------
    dict
        ``t``, ``y`` (the concatenation), ``y_join``, ``y_batch`` (rollouts at ``t``),
        ``mse_join``, ``mse_batch``, ``mse_batch_layout`` (batch learning on the joined
        model's own kernel layout, :class:`LaidOutDMPPlus`), ``mse_floor`` (the part of the
        join's MSE no re-learning of its re-learned kernels can change, :func:`join_floor`),
        ``mse_oracle`` (those kernels fitted to the demonstration, :func:`join_oracle`),
        ``n_kernels`` (of the joined model), ``relearned`` (number of kernels re-learned by
        the join), ``junction`` (sample index) and the :func:`junction_roughness` of both
        rollouts.
    """
    if models is None:
        models = tuple(
            dmpplus.DMPPlus(n_kernels=n_kernels, decay="linear").fit(d.t, d.y)
            for d in (first, second)
        )
    joined = dmpplus.join(*models)
    t, y = concatenate(first.t, first.y, second.t, second.y)
    n = n_kernels_of(joined)
    batch = dmpplus.DMPPlus(n_kernels=n, decay="linear").fit(t, y)
    y_join = joined.rollout(t=t)
    y_batch = batch.rollout()
    laid_out = LaidOutDMPPlus(joined.kernels_).fit(t, y)
    dt = float(t[1] - t[0])
    k = len(first.t) - 1
    return {
        "t": t,
        "y": y,
        "y_join": y_join,
        "y_batch": y_batch,
        "mse_join": float(dmpplus.mse(y, y_join)),
        "mse_batch": float(dmpplus.mse(y, y_batch)),
        "mse_batch_layout": float(dmpplus.mse(y, laid_out.rollout(t=t))),
        "mse_floor": join_floor(joined, t - t[0], y, y_join),
        "mse_oracle": float(dmpplus.mse(y, join_oracle(joined, t - t[0], y))),
        "n_kernels": n,
        "relearned": len(getattr(joined, "relearned_kernels_", [])),
        "junction": k,
        "rough_join": junction_roughness(y_join, dt, k),
        "rough_batch": junction_roughness(y_batch, dt, k),
    }


def random_pairs(n_chars: int, n_pairs: int, seed: int = 0) -> np.ndarray:
    """``n_pairs`` distinct ordered pairs (i, j), i != j, of character indices, shape (n, 2)."""
    if n_chars < 2:
        raise ValueError(f"need at least 2 characters to pair, got {n_chars}")
    rng = np.random.default_rng(seed)
    n_pairs = min(n_pairs, n_chars * (n_chars - 1))
    seen: set[tuple[int, int]] = set()
    while len(seen) < n_pairs:
        i, j = (int(v) for v in rng.choice(n_chars, size=2, replace=False))
        seen.add((i, j))
    return np.array(sorted(seen, key=lambda p: rng.random()), dtype=int).reshape(-1, 2)


def fig3(result: dict, first: Demo, second: Demo, path: Path) -> None:
    """Fig. 3: the path, and x position, velocity and acceleration over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, y = result["t"], result["y"]
    dt = float(t[1] - t[0])
    tj = t[result["junction"]]
    curves = {
        "demonstration": (y, "k-", 2.5),
        "join (Alg. 3)": (result["y_join"], "C3-", 1.3),
        "batch": (result["y_batch"], "C0--", 1.3),
    }
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    ax = axes[0][0]
    for name, (yy, style, lw) in curves.items():
        ax.plot(yy[:, 0] * 100, yy[:, 1] * 100, style, lw=lw, label=name)
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f'"{first.label}" ({first.key}) joined with "{second.label}" ({second.key})')
    ax.legend(fontsize=8)
    panels = [
        (axes[0][1], 0, "x [cm]", 100),
        (axes[1][0], 1, "ẋ [cm/s]", 100),
        (axes[1][1], 2, "ẍ [m/s²]", 1),
    ]
    for ax, order, ylabel, scale in panels:
        for name, (yy, style, lw) in curves.items():
            v = yy[:, 0]
            for _ in range(order):
                v = np.gradient(v, dt)
            ax.plot(t, v * scale, style, lw=lw, label=name)
        ax.axvline(tj, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[0][1].set_title(f"{result['n_kernels']} kernels (join and batch); junction at {tj:.2f} s")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def pick_pair(demos: Sequence[Demo], first: str = "a", second: str = "b") -> tuple[Demo, Demo]:
    """The first writer/session that wrote both labels in one stroke (else any two such)."""
    by_key = {d.key: d for d in demos}
    for d in demos:
        if d.label == first:
            other = by_key.get(d.key[: -len(first)] + second)
            if other is not None:
                return d, other
    a = next((d for d in demos if d.label == first), None)
    b = next((d for d in demos if d.label == second), None)
    if a is None or b is None:
        raise ValueError(f"no single-stroke {first!r} and {second!r} among {len(demos)} characters")
    return a, b


def joining_section(
    demos: Sequence[Demo],
    out_dir: Path,
    n_pairs: int = 500,
    n_kernels: int = 10,
    seed: int = 0,
    tick: Callable[[], None] | None = None,
    pair: tuple[Demo, Demo] | None = None,
) -> Section:
    """Fig. 3 for "a" + "b", then join vs batch over ``n_pairs`` random pairs of ``demos``.

    ``pair`` is the figure's pair (default :func:`pick_pair` of ``demos``).
    """
    a, b = pair if pair is not None else pick_pair(demos)
    fig_result = join_pair(a, b, n_kernels)
    fig3(fig_result, a, b, out_dir / "fig3_join.png")
    by_n = {}
    for n in RELEARN_NS:
        r = join_pair(a, b, n)
        by_n[n] = {
            "relearned": r["relearned"],
            "n_kernels": r["n_kernels"],
            "mse_join": r["mse_join"],
            "mse_batch": r["mse_batch"],
        }

    models = []
    for d in demos:
        models.append(dmpplus.DMPPlus(n_kernels=n_kernels, decay="linear").fit(d.t, d.y))
        if tick:
            tick()
    pairs = random_pairs(len(demos), n_pairs, seed)
    rows: dict[str, list[float]] = {
        k: []
        for k in (
            "mse_join",
            "mse_batch",
            "mse_batch_layout",
            "mse_oracle",
            "mse_floor",
            "relearned",
            "acc_join",
            "acc_batch",
            "jump_join",
            "jump_batch",
        )
    }
    failures = []
    for i, j in pairs:
        try:
            r = join_pair(demos[i], demos[j], n_kernels, (models[i], models[j]))
        except Exception as exc:  # reported in the section, not fatal
            failures.append((demos[i].key, demos[j].key, f"{type(exc).__name__}: {exc}"))
        else:
            for k in ("mse_join", "mse_batch", "mse_batch_layout", "mse_oracle", "mse_floor"):
                rows[k].append(r[k])
            rows["relearned"].append(r["relearned"])
            for who in ("join", "batch"):
                rows[f"acc_{who}"].append(r[f"rough_{who}"]["peak_acc"])
                rows[f"jump_{who}"].append(r[f"rough_{who}"]["peak_jump"])
        if tick:
            tick()
    if not rows["mse_join"]:
        raise RuntimeError(f"every join failed, e.g. {failures[:1]}")
    mse_ratio = paired_ratio(rows["mse_join"], rows["mse_batch"])
    test = wilcoxon_paired(rows["mse_join"], rows["mse_batch"])
    layout_ratio = paired_ratio(rows["mse_join"], rows["mse_batch_layout"])
    oracle_ratio = paired_ratio(rows["mse_oracle"], rows["mse_batch"])
    floor_ratio = paired_ratio(rows["mse_floor"], rows["mse_batch"])
    acc_ratio = paired_ratio(rows["acc_join"], rows["acc_batch"])
    jump_ratio = paired_ratio(rows["jump_join"], rows["jump_batch"])
    relearned = summary(rows["relearned"])
    n_ok = len(rows["mse_join"])
    meets = mse_ratio["median"] <= JOIN_TARGET
    smooth = acc_ratio["median"] <= JOIN_TARGET and jump_ratio["median"] <= JOIN_TARGET
    verdict = (
        f'For "a"+"b" ({a.key}, {b.key}; {fig_result["n_kernels"]} kernels) the join has MSE '
        f"{fmt(fig_result['mse_join'])} m² against {fmt(fig_result['mse_batch'])} m² for batch "
        f"learning. Over {n_ok} random pairs the median per-pair ratio join/batch is "
        f"{fmt(mse_ratio['median'])} (IQR {fmt(mse_ratio['q1'])}–{fmt(mse_ratio['q3'])}; "
        f"join better on {test['n_a_less']} of {test['n']}, Wilcoxon p = "
        f"{fmt(test['p_value'], 2)}): "
        + (
            f"**supported** — comparable to batch learning (target ≤ {JOIN_TARGET})"
            if meets
            else f"**not supported** — the join is less accurate than batch learning beyond the "
            f"target ratio {JOIN_TARGET}"
        )
        + (
            ", although batch learning is still significantly more accurate on most pairs."
            if meets and test["p_value"] < 0.05 and test["n_a_less"] < test["n"] / 2
            else "."
        )
        + f" Around the junction (±{WINDOW} samples) the median ratio join/batch of peak "
        f"acceleration is {fmt(acc_ratio['median'])} and of the peak change of acceleration "
        f"{fmt(jump_ratio['median'])}: "
        + (
            "no roughness beyond what the batch model shows."
            if smooth
            else "**the join is rougher at the junction than the batch model.**"
        )
        + f" Kernels re-learned per join: median {fmt(relearned['median'])} (range "
        f"{fmt(relearned['min'])}–{fmt(relearned['max'])}) of {fig_result['n_kernels']}; for "
        f'"a"+"b" with N = '
        + ", ".join(str(n) for n in RELEARN_NS)
        + " kernels each: "
        + ", ".join(str(v["relearned"]) for v in by_n.values())
        + (
            " — constant, whatever N."
            if len({v["relearned"] for v in by_n.values()}) == 1
            else " — **it grows with N**."
        )
    )
    table = md_table(
        ["quantity (join / batch)", "median", "Q1", "Q3"],
        [
            ["MSE ratio", mse_ratio["median"], mse_ratio["q1"], mse_ratio["q3"]],
            [
                "MSE ratio, batch on the joined model's kernel layout",
                layout_ratio["median"],
                layout_ratio["q1"],
                layout_ratio["q3"],
            ],
            [
                "MSE ratio oracle / batch (re-learned kernels fitted to the demonstration)",
                oracle_ratio["median"],
                oracle_ratio["q1"],
                oracle_ratio["q3"],
            ],
            [
                "MSE ratio floor / batch (what no re-learning of them can change)",
                floor_ratio["median"],
                floor_ratio["q1"],
                floor_ratio["q3"],
            ],
            [
                "peak |acceleration| ratio near junction",
                acc_ratio["median"],
                acc_ratio["q1"],
                acc_ratio["q3"],
            ],
            [
                "peak |Δ acceleration| ratio near junction",
                jump_ratio["median"],
                jump_ratio["q1"],
                jump_ratio["q3"],
            ],
            [
                "MSE join [m²]",
                summary(rows["mse_join"])["median"],
                summary(rows["mse_join"])["q1"],
                summary(rows["mse_join"])["q3"],
            ],
            [
                "MSE batch [m²]",
                summary(rows["mse_batch"])["median"],
                summary(rows["mse_batch"])["q1"],
                summary(rows["mse_batch"])["q3"],
            ],
        ],
    )
    numbers = {
        "fig3": {
            "first": a.key,
            "second": b.key,
            "n_kernels": fig_result["n_kernels"],
            "mse_join": fig_result["mse_join"],
            "mse_batch": fig_result["mse_batch"],
            "relearned": fig_result["relearned"],
            "rough_join": fig_result["rough_join"],
            "rough_batch": fig_result["rough_batch"],
            "by_n_kernels": by_n,
        },
        "n_pairs": n_ok,
        "n_kernels_each": n_kernels,
        "seed": seed,
        "mse_ratio": mse_ratio,
        "mse_ratio_layout": layout_ratio,
        "oracle_ratio": oracle_ratio,
        "floor_ratio": floor_ratio,
        "wilcoxon": test,
        "peak_acc_ratio": acc_ratio,
        "peak_jump_ratio": jump_ratio,
        "relearned": relearned,
        "supported": bool(meets),
        "smooth": bool(smooth),
        "failures": failures[:20],
        "n_failed": len(failures),
        "per_pair": {
            "pairs": [[demos[i].key, demos[j].key] for i, j in pairs],
            **{k: v for k, v in rows.items()},
        },
    }
    notes = [
        f"Each character is learned with N = {n_kernels} (DMP+ linear); the batch model "
        "has the joined model's number of kernels, laid out evenly (eq. 8); the second batch "
        "model learns the same way on the joined model's own kernels (each character's N over "
        "its own duration). The oracle fits the join's re-learned kernels to the "
        "demonstration (eq. 10 of dmpplus.relearning, no jerk term), which join does not "
        "know; the floor is the error before those kernels' support and after it up to the "
        "best free response of eq. (1), a lower bound for any forcing on the junction. "
        "Accelerations are finite differences of the rollouts."
    ]
    if failures:
        notes.append(f"{len(failures)} joins failed, e.g. {failures[0]}.")
    return Section(
        "joining",
        "Fig. 3 — joining (Algorithm 3) against batch learning",
        CLAIM,
        verdict,
        [table],
        ["fig3_join.png"],
        numbers,
        notes,
    )
