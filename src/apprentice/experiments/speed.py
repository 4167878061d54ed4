"""Experiment 6: speed — fit and reproduce every character with each formulation and peer.

The times come from the accuracy loop (:func:`apprentice.experiments.accuracy.measure`), which
fits and rolls out every method on every character in turn, so all methods are timed side by side
in the same run, on the same machine load. Only the ``fit`` and ``rollout`` calls are timed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from apprentice.experiments.accuracy import Measurement
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import summary

__all__ = ["CLAIM", "SPEEDUP_TARGET", "speed_section"]

#: what experiment 6 checks
CLAIM = (
    "(Issue 2) DMP+ fits and reproduces a trajectory at least 10× faster than "
    "movement_primitives; here measured side by side on all the characters."
)

#: the issue's target: DMP+ fit + rollout at least this many times faster than movement_primitives
SPEEDUP_TARGET = 10.0


def speed_section(
    results: Sequence[Measurement],
    rate_hz: float,
    missing_peers: Sequence[str] = (),
    equal_n: dict[str, Measurement] | None = None,
) -> Section:
    """Median time per character of fit, rollout and both; ratio to DMP+ linear.

    Parameters
    ----------
    results : sequence of Measurement
        The accuracy loop's measurements (one per method, all characters).
    rate_hz : float
        Their sampling rate.
    missing_peers : sequence of str
        Peers that are not installed.
    equal_n : dict, optional
        Method name -> Measurement with one and the same N for every method (from the MSE-vs-N
        sweep), for a ratio at equal numbers of kernels.
    """
    ref = next(r for r in results if r.method.name == "dmpplus_linear")
    ref_total = np.nanmedian(ref.fit_s + ref.rollout_s)
    stats: dict[str, dict[str, Any]] = {}
    rows = []
    for r in results:
        total = r.fit_s + r.rollout_s
        ok = np.isfinite(total)
        s: dict[str, Any] = {
            "label": r.method.label,
            "n_kernels": r.n_kernels,
            "fit_ms": summary(r.fit_s[ok] * 1e3),
            "rollout_ms": summary(r.rollout_s[ok] * 1e3),
            "total_ms": summary(total[ok] * 1e3),
            "sum_all_characters_s": float(np.sum(total[ok])),
            "ratio_to_dmpplus_linear": float(np.median(total[ok]) / ref_total),
        }
        stats[r.method.name] = s
        rows.append(
            [
                r.label,
                s["fit_ms"]["median"],
                s["rollout_ms"]["median"],
                s["total_ms"]["median"],
                s["sum_all_characters_s"],
                s["ratio_to_dmpplus_linear"],
            ]
        )
    table = md_table(
        [
            "method",
            "fit [ms]",
            "rollout [ms]",
            "fit + rollout [ms]",
            "all characters [s]",
            "time / DMP+ linear",
        ],
        rows,
    )
    sentences = [
        f"DMP+ linear takes {fmt(stats['dmpplus_linear']['total_ms']['median'])} ms per "
        f"character (median, fit + rollout) at {rate_hz:g} Hz."
    ]
    for name, s in stats.items():
        if name == "dmpplus_linear":
            continue
        sentences.append(
            f"{s['label']}: {fmt(s['total_ms']['median'])} ms, "
            f"{fmt(s['ratio_to_dmpplus_linear'])}× as long."
        )
    mp = stats.get("movement_primitives")
    if mp:
        ok = mp["ratio_to_dmpplus_linear"] >= SPEEDUP_TARGET
        sentences.append(
            f"Against movement_primitives the speed-up is {fmt(mp['ratio_to_dmpplus_linear'])}×: "
            + (
                f"**meets** the target of ≥ {SPEEDUP_TARGET:g}×."
                if ok
                else f"**misses** the target of ≥ {SPEEDUP_TARGET:g}× on these short trajectories."
            )
        )
    same_n = {}
    if equal_n and "dmpplus_linear" in equal_n:
        ref_n = equal_n["dmpplus_linear"]
        ref_t = float(np.nanmedian(ref_n.fit_s + ref_n.rollout_s))
        for name, m in equal_n.items():
            same_n[name] = {
                "n_kernels": m.n_kernels,
                "n_chars": len(m.keys),
                "total_ms": float(np.nanmedian(m.fit_s + m.rollout_s) * 1e3),
                "ratio_to_dmpplus_linear": float(np.nanmedian(m.fit_s + m.rollout_s) / ref_t),
            }
        others = [
            f"{m.method.label} {fmt(same_n[name]['ratio_to_dmpplus_linear'])}×"
            for name, m in equal_n.items()
            if name != "dmpplus_linear"
        ]
        sentences.append(
            f"With the same N = {ref_n.n_kernels} for every method (the sweep's "
            f"{len(ref_n.keys)} characters), DMP+ linear takes "
            f"{fmt(same_n['dmpplus_linear']['total_ms'])} ms; time relative to it: "
            + ", ".join(others)
            + "."
        )
    if missing_peers:
        sentences.append("Not installed, so not measured: " + ", ".join(missing_peers) + ".")
    numbers = {
        "rate_hz": rate_hz,
        "n_chars": len(ref.keys),
        "methods": stats,
        "equal_n": same_n,
        "missing_peers": list(missing_peers),
    }
    return Section(
        "speed",
        "Speed — fit and reproduce every single-stroke character",
        CLAIM,
        " ".join(sentences),
        [table],
        [],
        numbers,
        [
            "Wall-clock times of the fit and rollout calls only (model construction "
            "excluded), medians over characters; the machine is shared, so absolute "
            "times vary between runs, the ratios less."
        ],
    )
