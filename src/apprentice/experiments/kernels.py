"""Experiment 5: choosing N (section IV-B) — the N that ``select_n_kernels`` picks for each phi."""

from __future__ import annotations

import itertools
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import dmpplus
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import summary
from apprentice.experiments.uji import Demo
from apprentice.fileio import save_figure

__all__ = ["CLAIM", "DEFAULT_PHIS", "MAX_KERNELS_PER_SAMPLE", "choose_n", "choosing_n_section"]

#: what experiment 5 checks
CLAIM = (
    "The number of kernels can be chosen per demonstration as the smallest N whose "
    "reproduction MSE is below a threshold φ."
)

#: search N up to this many kernels per sample: with overlapping truncated kernels an exact
#: reproduction can need more kernels than samples (``select_n_kernels`` stops at one per sample)
MAX_KERNELS_PER_SAMPLE = 2
#: MSE thresholds, m²: RMS errors of about 0.32 mm, 0.1 mm and 0.03 mm on a 1 cm character
DEFAULT_PHIS = (1e-7, 1e-8, 1e-9)


def choose_n(
    demos: Sequence[Demo],
    phis: Sequence[float],
    decay: str = "linear",
    tick: Callable[[], None] | None = None,
    max_per_sample: int | None = None,
) -> dict[float, dict[str, list]]:
    """Run ``dmpplus.select_n_kernels`` on every demonstration for every threshold.

    Parameters
    ----------
    demos : sequence of Demo
    phis : sequence of float
        Thresholds, m².
    decay : {"linear", "exponential"}
    tick : callable, optional
        Called once per character and threshold.
    max_per_sample : int, optional
        N is searched up to this many kernels per sample of the demonstration
        (``select_n_kernels``' ``n_max``); default :data:`MAX_KERNELS_PER_SAMPLE`.

    Returns
    -------
    dict
        phi -> {``"n"``: picked N per character (None where no N up to ``n_max`` reaches phi),
        ``"keys"``: character keys}.
    """
    per_sample = MAX_KERNELS_PER_SAMPLE if max_per_sample is None else max_per_sample
    out: dict[float, dict[str, list[Any]]] = {
        phi: {"n": [], "keys": [d.key for d in demos]} for phi in phis
    }
    for d in demos:
        n_max = per_sample * len(d.t)
        n_min = 2
        # loosest threshold first: the smallest N for a tighter phi is at least the smallest N
        # for a looser one (its MSE is below both), so each search may start where the last
        # one ended and still returns exactly what a search from N = 2 would
        for phi in sorted(phis, reverse=True):
            n = None
            if n_min <= n_max:
                try:
                    with warnings.catch_warnings():
                        # this experiment reports N itself, more kernels than samples included
                        warnings.simplefilter("ignore", UserWarning)
                        n = int(
                            dmpplus.select_n_kernels(
                                d.t,
                                d.y,
                                phi=phi,
                                decay=decay,
                                n_min=n_min,
                                n_max=n_max,
                                relative=False,
                            ).n_kernels
                        )
                except ValueError:
                    n = None
            out[phi]["n"].append(n)
            n_min = n if n is not None else n_max + 1
            if tick:
                tick()
    return out


def choosing_n_section(
    picked: dict[float, dict[str, list]], out_dir: Path, decay: str = "linear"
) -> Section:
    """Histogram per phi, table of quantiles, and a verdict on how N follows phi."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    phis = sorted(picked, reverse=True)
    stats: dict[float, dict[str, Any]] = {}
    for phi in phis:
        ns = [n for n in picked[phi]["n"] if n is not None]
        stats[phi] = {
            "summary": summary(ns) if ns else None,
            "n_unreached": sum(n is None for n in picked[phi]["n"]),
            "n_chars": len(picked[phi]["n"]),
        }
    fig, ax = plt.subplots(figsize=(7, 4.5))
    top = max((s["summary"]["max"] for s in stats.values() if s["summary"]), default=10)
    bins = np.arange(1.5, top + 2.5, max(1, int(top // 40)))
    for phi in phis:
        ns = [n for n in picked[phi]["n"] if n is not None]
        ax.hist(
            ns,
            bins=list(bins),
            histtype="step",
            lw=1.5,
            label=f"φ = {phi:g} m² (RMS {np.sqrt(phi) * 1000:.2g} mm)",
        )
    ax.set_xlabel("N chosen by select_n_kernels")
    ax.set_ylabel("characters")
    ax.set_title(f"Choosing N, DMP+ {decay} ({stats[phis[0]]['n_chars']} characters)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out_dir / "choosing_n.png", dpi=120)
    plt.close(fig)
    rows = []
    for phi in phis:
        s = stats[phi]["summary"] or {}
        rows.append(
            [
                f"{phi:g}",
                f"{np.sqrt(phi) * 1000:.2g}",
                s.get("median"),
                s.get("q1"),
                s.get("q3"),
                s.get("min"),
                s.get("max"),
                stats[phi]["n_unreached"],
            ]
        )
    table = md_table(
        ["φ [m²]", "RMS [mm]", "median N", "Q1", "Q3", "min", "max", "not reachable"], rows
    )
    medians = [stats[phi]["summary"]["median"] if stats[phi]["summary"] else np.inf for phi in phis]
    monotone = all(b >= a for a, b in itertools.pairwise(medians))
    parts = [
        f"φ = {phi:g}: median {fmt(stats[phi]['summary']['median'])} (IQR "
        f"{fmt(stats[phi]['summary']['q1'])}–{fmt(stats[phi]['summary']['q3'])})"
        for phi in phis
        if stats[phi]["summary"]
    ]
    unreached = {}
    for phi in phis:
        labels = Counter(
            key.rsplit("-", 1)[1]
            for key, n in zip(picked[phi]["keys"], picked[phi]["n"], strict=True)
            if n is None
        )
        if labels:
            common = ", ".join(f'"{c}" {k}' for c, k in labels.most_common(3))
            unreached[f"{phi:g}"] = f"{sum(labels.values())} (most: {common})"
    tight = stats[phis[-1]]["summary"]
    spread = tight["q3"] / tight["q1"] if tight and tight["q1"] > 0 else None
    verdict = (
        "The threshold picks N per character: "
        + "; ".join(parts)
        + ". "
        + (
            "A tighter threshold asks for more kernels."
            if monotone
            else "**The median N does not grow as φ tightens.**"
        )
        + (
            f" At φ = {phis[-1]:g} the upper quartile of N is {fmt(spread)}× the lower "
            + (
                "one, so no single N suits every character: choosing N per demonstration pays."
                if spread >= 1.5
                else "one: a single N would suit most characters."
            )
            if spread
            else ""
        )
        + (
            f" Characters for which no N up to {MAX_KERNELS_PER_SAMPLE} kernels per sample "
            "reaches φ: " + "; ".join(f"φ = {k}: {v}" for k, v in unreached.items()) + "."
            if unreached
            else " Every character reached every threshold."
        )
    )
    numbers = {
        "decay": decay,
        "phis": phis,
        "max_kernels_per_sample": MAX_KERNELS_PER_SAMPLE,
        "stats": {f"{phi:g}": stats[phi] for phi in phis},
        "per_character": {f"{phi:g}": picked[phi] for phi in phis},
        "median_grows_as_phi_tightens": bool(monotone),
        "quartile_spread": spread,
    }
    return Section(
        "choosing_n",
        "Choosing N from an MSE threshold φ (section IV-B)",
        CLAIM,
        verdict,
        [table],
        ["choosing_n.png"],
        numbers,
    )
