"""Experiment 1-2 (Fig. 2): reproduction accuracy of every formulation and peer on the characters.

Each method is fitted to every single-stroke character and rolled out at the demonstration's
times; the error is the MSE of positional deviation, eq. (7) (``dmpplus.mse``), in m^2.
The same loop times ``fit`` and ``rollout`` for the speed experiment
(:mod:`apprentice.experiments.speed`).
"""

from __future__ import annotations

import itertools
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import dmpplus
from apprentice.experiments.methods import Method
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import paired_ratio, summary, wilcoxon_paired
from apprentice.experiments.uji import Demo
from apprentice.fileio import save_figure

__all__ = [
    "ALMOST_IDENTICAL",
    "CLAIM",
    "SWEEP_CLAIM",
    "Measurement",
    "accuracy_section",
    "kernels_sweep_section",
    "measure",
    "sweep_kernels",
]

log = logging.getLogger(__name__)

#: linear and exponential DMP+ count as "almost identical" when the median per-character MSE
#: ratio lies within this range
ALMOST_IDENTICAL = (0.8, 1.25)
#: significance level of the paired tests
ALPHA = 0.05
#: what experiments 1-2 check
CLAIM = (
    "DMP+ with linear and with exponential decay (N = 10) are almost identical, and both "
    "more accurate than the original DMP with twice the kernels (N = 20). Beyond the paper: "
    "movement_primitives' DMP and pydmps' DMPs_discrete with 20 kernels on the same "
    "characters."
)
SWEEP_CLAIM = (
    "(Issue 2) More kernels give a more accurate reproduction, with no floor from the "
    "integration scheme."
)


@dataclass
class Measurement:
    """Per-character results of one method with one number of kernels.

    Attributes
    ----------
    method : Method
    n_kernels : int
    keys : list of str
        Characters measured, in order (``Demo.key``).
    mse : array, shape (n_chars,)
        Eq. (7) MSE, m^2; NaN where the method failed.
    fit_s, rollout_s : array, shape (n_chars,)
        Wall-clock time of ``fit`` and of ``rollout``, seconds; NaN where it failed.
    failures : list of (str, str)
        (character key, error message) for every character the method failed on.
    """

    method: Method
    n_kernels: int
    keys: list[str]
    mse: np.ndarray
    fit_s: np.ndarray
    rollout_s: np.ndarray
    failures: list[tuple[str, str]] = field(default_factory=list)

    @property
    def label(self) -> str:
        return f"{self.method.label} (N={self.n_kernels})"


def measure(
    demos: Sequence[Demo],
    specs: Sequence[tuple[Method, int]],
    tick: Callable[[], None] | None = None,
) -> list[Measurement]:
    """Fit and roll out every ``(method, n_kernels)`` of ``specs`` on every demonstration.

    The methods take turns on each character, so that a change in the machine's load during the
    run affects them all alike.

    Parameters
    ----------
    demos : sequence of Demo
    specs : sequence of (Method, int)
    tick : callable, optional
        Called once per character and method (a progress bar's ``update``).

    Returns
    -------
    list of Measurement
        One per spec, in the order of ``specs``.
    """
    n = len(demos)
    out = [
        Measurement(
            m, k, [d.key for d in demos], np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        )
        for m, k in specs
    ]
    for i, demo in enumerate(demos):
        for res in out:
            try:
                model = res.method.make(res.n_kernels)
                t0 = time.perf_counter()
                model.fit(demo.t, demo.y)
                t1 = time.perf_counter()
                y_hat = model.rollout()
                t2 = time.perf_counter()
                err = float(dmpplus.mse(demo.y, y_hat))
                if not np.isfinite(err):
                    raise FloatingPointError(f"non-finite MSE {err}")
            except Exception as exc:  # a failure on one character is reported, not fatal
                res.failures.append((demo.key, f"{type(exc).__name__}: {exc}"))
                log.warning("%s failed on %s: %s", res.label, demo.key, exc)
            else:
                res.mse[i], res.fit_s[i], res.rollout_s[i] = err, t1 - t0, t2 - t1
            if tick is not None:
                tick()
    return out


def _paired(a: Measurement, b: Measurement) -> dict:
    ok = np.isfinite(a.mse) & np.isfinite(b.mse)
    return {
        "a": a.method.name,
        "b": b.method.name,
        "n_pairs": int(ok.sum()),
        "ratio": paired_ratio(a.mse[ok], b.mse[ok]),
        "wilcoxon": wilcoxon_paired(a.mse[ok], b.mse[ok]),
    }


def _p(p: float) -> str:
    return "p < 1e-300" if p == 0 else f"p = {fmt(p, 2)}"


def compare_accuracy(results: Sequence[Measurement]) -> dict:
    """Summaries of every method and the paired tests the report discusses.

    Returns
    -------
    dict
        ``methods``: name -> summary of MSE (finite values) and failure count; ``tests``:
        ``"linear_vs_exponential"``, ``"linear_vs_classic"``, ``"exponential_vs_classic"`` and
        ``"linear_vs_<peer>"`` for each peer present; ``verdict``: booleans.
    """
    by = {r.method.name: r for r in results}
    methods = {}
    for r in results:
        finite = r.mse[np.isfinite(r.mse)]
        methods[r.method.name] = {
            "label": r.method.label,
            "n_kernels": r.n_kernels,
            "mse": summary(finite) if finite.size else None,
            "n_failed": len(r.failures),
            "failures": r.failures[:20],
        }
    tests = {}
    lin, exp, cla = (by.get(k) for k in ("dmpplus_linear", "dmpplus_exponential", "classic"))
    if lin and exp:
        tests["linear_vs_exponential"] = _paired(lin, exp)
    if lin and cla:
        tests["linear_vs_classic"] = _paired(lin, cla)
    if exp and cla:
        tests["exponential_vs_classic"] = _paired(exp, cla)
    for r in results:
        if lin and not r.method.ours:
            tests[f"linear_vs_{r.method.name}"] = _paired(lin, r)
    verdict: dict[str, Any] = {}
    if "linear_vs_exponential" in tests:
        verdict["almost_identical"] = _identical(
            tests["linear_vs_exponential"]["ratio"]["median"],
            tests.get("linear_vs_classic", {}).get("ratio", {}).get("median"),
        )
    for key in ("linear_vs_classic", "exponential_vs_classic"):
        if key in tests:
            verdict[key.replace("_vs_classic", "_better_than_classic")] = _better(tests[key])
    return {"methods": methods, "tests": tests, "verdict": verdict}


def _identical(ratio_le: float, ratio_lc: float | None) -> str:
    """Grade "almost identical" from the median ratios linear/exponential and linear/classic.

    ``"supported"`` when linear/exponential lies in :data:`ALMOST_IDENTICAL`; ``"partly"`` when
    it lies within a factor of 2 and, on a log scale, less than half as far from 1 as the ratio
    to the original DMP (the two decays are much closer to each other than to the original);
    otherwise ``"not supported"``.
    """
    if ALMOST_IDENTICAL[0] <= ratio_le <= ALMOST_IDENTICAL[1]:
        return "supported"
    if (
        0.5 <= ratio_le <= 2
        and ratio_lc is not None
        and ratio_lc > 0
        and abs(np.log(ratio_le)) < 0.5 * abs(np.log(ratio_lc))
    ):
        return "partly"
    return "not supported"


def _better(test: dict) -> bool:
    """a significantly better than b: lower MSE on most pairs, median ratio < 1, p < ALPHA."""
    w = test["wilcoxon"]
    return bool(test["ratio"]["median"] < 1 and w["n_a_less"] > w["n"] / 2 and w["p_value"] < ALPHA)


def box_plot(per_rate: Mapping[float, Sequence[Measurement]], path: Path) -> None:
    """Fig. 2: box plots of the per-character MSE of each method, one panel per rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rates = list(per_rate)
    fig, axes = plt.subplots(
        1, len(rates), figsize=(6.5 * len(rates), 4.8), squeeze=False, sharey=True
    )
    for ax, rate in zip(axes[0], rates, strict=True):
        res = per_rate[rate]
        data = [r.mse[np.isfinite(r.mse)] for r in res]
        ax.boxplot(data, whis=(5, 95), showfliers=False)
        ax.set_xticks(range(1, len(res) + 1), [r.label.replace(" ", "\n") for r in res], fontsize=7)
        ax.set_yscale("log")
        ax.set_title(f"{len(res[0].keys)} single-stroke characters, {rate:g} Hz")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0][0].set_ylabel("MSE of position, eq. (7) [m$^2$] (whiskers 5-95 %)")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def _method_table(stats: dict) -> str:
    rows = []
    for s in stats["methods"].values():
        m = s["mse"] or {}
        rows.append(
            [s["label"], s["n_kernels"], m.get("median"), m.get("q1"), m.get("q3"), s["n_failed"]]
        )
    return md_table(["method", "N", "median MSE [m²]", "Q1", "Q3", "failed"], rows)


def _test_table(stats: dict, labels: dict[str, str]) -> str:
    rows = []
    for t in stats["tests"].values():
        rows.append(
            [
                f"{labels[t['a']]} vs {labels[t['b']]}",
                t["n_pairs"],
                t["ratio"]["median"],
                t["ratio"]["q1"],
                t["ratio"]["q3"],
                t["wilcoxon"]["n_a_less"],
                t["wilcoxon"]["p_value"],
            ]
        )
    return md_table(
        ["pair (a vs b)", "pairs", "median MSE ratio a/b", "Q1", "Q3", "a better on", "Wilcoxon p"],
        rows,
    )


def accuracy_section(per_rate: Mapping[float, Sequence[Measurement]], out_dir: Path) -> Section:
    """Fig. 2 and the beyond-the-paper peers, at each sampling rate.

    Parameters
    ----------
    per_rate : dict
        Sampling rate (Hz) -> measurements of :func:`measure` (the first rate is the main one).
    out_dir : Path
        Where ``fig2_accuracy.png`` is written.
    """
    rates = list(per_rate)
    stats = {f"{r:g}Hz": compare_accuracy(per_rate[r]) for r in rates}
    box_plot(per_rate, out_dir / "fig2_accuracy.png")
    labels = {r.method.name: r.method.label for r in per_rate[rates[0]]}
    tables = []
    for rate in rates:
        s = stats[f"{rate:g}Hz"]
        tables.append(f"**{rate:g} Hz** — per-character MSE\n\n" + _method_table(s))
        tables.append(
            f"**{rate:g} Hz** — paired comparisons (ratio < 1: a is more accurate)\n\n"
            + _test_table(s, labels)
        )
    main = stats[f"{rates[0]:g}Hz"]
    sentences = []
    t = main["tests"].get("linear_vs_exponential")
    if t:
        grade = main["verdict"]["almost_identical"]
        lo, hi = ALMOST_IDENTICAL
        which = "more" if t["ratio"]["median"] < 1 else "less"
        w = t["wilcoxon"]
        share = (w["n_a_less"] if which == "more" else w["n"] - w["n_a_less"]) / w["n"]
        how = "consistently" if share >= 0.9 else f"on {share:.0%} of the characters"
        sentences.append(
            f"At {rates[0]:g} Hz the median per-character MSE ratio DMP+ linear / exponential is "
            f"{fmt(t['ratio']['median'])} (IQR {fmt(t['ratio']['q1'])}–{fmt(t['ratio']['q3'])}; "
            f"Wilcoxon {_p(t['wilcoxon']['p_value'])}, linear lower on "
            f"{t['wilcoxon']['n_a_less']} of {t['wilcoxon']['n']}): "
            + {
                "supported": f"**supported** — the two decays are almost identical (median ratio "
                f"within {lo}–{hi})",
                "partly": f"**partly supported** — the two decays are far closer to each other "
                f"than to the original DMP, but not identical: the median ratio is "
                f"outside {lo}–{hi} and linear decay is {how} {which} accurate",
                "not supported": f"**not supported** — the median ratio is outside {lo}–{hi}: "
                "the two decays are not almost identical",
            }[grade]
            + (
                "; the difference is statistically detectable."
                if t["wilcoxon"]["p_value"] < ALPHA
                else "; the difference is not statistically significant."
            )
        )
    for key, name in (("linear_vs_classic", "linear"), ("exponential_vs_classic", "exponential")):
        t = main["tests"].get(key)
        if not t:
            continue
        ok = main["verdict"][f"{name}_better_than_classic"]
        n_cla = main["methods"]["classic"]["n_kernels"]
        sentences.append(
            f"DMP+ {name} (N={main['methods'][t['a']]['n_kernels']}) against the original DMP "
            f"(N={n_cla}): median ratio {fmt(t['ratio']['median'])}, better on "
            f"{t['wilcoxon']['n_a_less']} of {t['wilcoxon']['n']} characters, "
            f"{_p(t['wilcoxon']['p_value'])}: "
            + (
                "**supported** (more accurate with half the kernels)."
                if ok
                else "**not supported** (not significantly more accurate with half the kernels)."
            )
        )
    peers_present = [
        k
        for k in main["tests"]
        if k.startswith("linear_vs_") and k.split("linear_vs_")[1] not in ("exponential", "classic")
    ]
    for key in peers_present:
        t = main["tests"][key]
        sentences.append(
            f"Against {labels[t['b']]} (N={main['methods'][t['b']]['n_kernels']}), DMP+ linear "
            f"has a median MSE ratio of {fmt(t['ratio']['median'])} and is more accurate on "
            f"{t['wilcoxon']['n_a_less']} of {t['wilcoxon']['n']} characters "
            f"({_p(t['wilcoxon']['p_value'])})."
        )
    if len(rates) > 1:
        same = all(stats[f"{r:g}Hz"]["verdict"] == main["verdict"] for r in rates[1:])
        others = ", ".join(f"{r:g} Hz" for r in rates[1:])
        sentences.append(
            f"Repeated at {others}: "
            + (
                "every verdict above is the same, so the conclusions do not depend on the assumed "
                "sampling rate."
                if same
                else "**some verdicts change** ("
                + "; ".join(f"{r:g} Hz: {stats[f'{r:g}Hz']['verdict']}" for r in rates[1:])
                + "), so the conclusions depend on the assumed sampling rate."
            )
        )
    failures = [
        f"{r.label}: {len(r.failures)} failed, e.g. {r.failures[0][0]}: {r.failures[0][1]}"
        for r in per_rate[rates[0]]
        if r.failures
    ]
    notes = [
        "MSE is eq. (7), the mean over samples of the squared Euclidean distance between "
        "demonstration and reproduction, in m² (characters fit in 1 cm × 1 cm; "
        "1e-8 m² is an RMS error of 0.1 mm). Paired tests use the characters every "
        "method reproduced. pydmps runs every movement in its own unit of time, so its "
        "results do not change with the sampling rate."
    ]
    if failures:
        notes.append("Failures: " + " | ".join(failures))
    numbers = {
        "rates_hz": rates,
        "per_rate": stats,
        "per_character": {f"{r:g}Hz": {m.method.name: m.mse for m in per_rate[r]} for r in rates},
        "keys": per_rate[rates[0]][0].keys,
    }
    return Section(
        "accuracy",
        "Fig. 2 — accuracy on the single-stroke characters, with peers",
        CLAIM,
        " ".join(sentences),
        tables,
        ["fig2_accuracy.png"],
        numbers,
        notes,
    )


def sweep_kernels(
    demos: Sequence[Demo],
    methods: Sequence[Method],
    n_values: Sequence[int],
    tick: Callable[[], None] | None = None,
) -> dict[str, dict[int, Measurement]]:
    """Fit and roll out each method with each number of kernels (see :func:`measure`).

    Returns
    -------
    dict
        Method name -> {N: Measurement}.
    """
    out: dict[str, dict[int, Measurement]] = {}
    for n in n_values:
        for res in measure(demos, [(m, n) for m in methods], tick):
            out.setdefault(res.method.name, {})[n] = res
    return out


def kernels_sweep_section(
    measured: dict[str, dict[int, Measurement]],
    methods: Sequence[Method],
    n_chars: int,
    out_dir: Path,
) -> Section:
    """MSE of each formulation as N grows: table, log-log plot and a verdict on convergence."""
    sweep = {name: {n: m.mse for n, m in per_n.items()} for name, per_n in measured.items()}
    times_ms = {
        name: {
            n: float(np.nanmedian(m.fit_s + m.rollout_s) * 1e3)
            if np.isfinite(m.fit_s).any()
            else None
            for n, m in per_n.items()
        }
        for name, per_n in measured.items()
    }
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    labels = {m.name: m.label for m in methods}
    medians: dict[str, dict[int, float | None]] = {
        name: {
            n: (float(np.nanmedian(v)) if np.isfinite(v).any() else None) for n, v in per_n.items()
        }
        for name, per_n in sweep.items()
    }
    n_values = sorted(next(iter(sweep.values())))
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for name, per_n in sweep.items():
        med = [np.nan if (v := medians[name][n]) is None else v for n in n_values]
        q1 = [
            np.nanpercentile(per_n[n], 25) if np.isfinite(per_n[n]).any() else np.nan
            for n in n_values
        ]
        q3 = [
            np.nanpercentile(per_n[n], 75) if np.isfinite(per_n[n]).any() else np.nan
            for n in n_values
        ]
        (line,) = ax.plot(n_values, med, "o-", label=labels[name])
        ax.fill_between(n_values, q1, q3, color=line.get_color(), alpha=0.12)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(n_values, [str(n) for n in n_values])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("number of kernels N")
    ax.set_ylabel("median MSE [m$^2$] (band: quartiles)")
    ax.set_title(f"MSE as N grows ({n_chars} characters)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out_dir / "mse_vs_kernels.png", dpi=120)
    plt.close(fig)
    rows = [[labels[name]] + [medians[name][n] for n in n_values] for name in sweep]
    table = "Median MSE [m²]\n\n" + md_table(["method"] + [f"N={n}" for n in n_values], rows)
    rows = [[labels[name]] + [times_ms[name][n] for n in n_values] for name in sweep]
    time_table = "Median time of fit + rollout per character [ms]\n\n" + md_table(
        ["method"] + [f"N={n}" for n in n_values], rows
    )
    falls = {}
    for name in sweep:
        vals = [v for n in n_values if (v := medians[name][n]) is not None]
        ok = len(vals) == len(n_values)
        falls[name] = {
            "monotone": bool(ok and all(b <= a for a, b in itertools.pairwise(vals))),
            "fall_factor": (vals[0] / vals[-1]) if ok and vals[-1] > 0 else None,
        }
    parts = []
    for name in sweep:
        f = falls[name]
        parts.append(
            f"{labels[name]}: ×{fmt(f['fall_factor'])} from N={n_values[0]} to "
            f"N={n_values[-1]}" + ("" if f["monotone"] else " (not monotone)")
        )
    lin = falls.get("dmpplus_linear", {})
    verdict = (
        "The median MSE falls as N grows — "
        + "; ".join(parts)
        + ". "
        + (
            "DMP+ linear keeps improving up to the largest N with no floor from the "
            "integration scheme."
            if lin.get("monotone")
            else "DMP+ linear does not improve monotonically with N here."
        )
    )
    numbers = {
        "n_values": n_values,
        "n_chars": n_chars,
        "median_mse": medians,
        "trend": falls,
        "median_time_ms": times_ms,
        "per_character": sweep,
    }
    return Section(
        "kernels_sweep",
        "MSE as the number of kernels grows",
        SWEEP_CLAIM,
        verdict,
        [table, time_table],
        ["mse_vs_kernels.png"],
        numbers,
    )
