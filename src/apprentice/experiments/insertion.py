"""Experiment 4 (Fig. 6): inserting a segment of any length (Algorithm 4) against batch learning.

An edited trajectory is the learned one up to ``t_start``, the new segment, then the learned one
from ``t_end`` on, sampled at the original rate. Insertion edits the fitted model with
``dmpplus.insert``; batch learning fits a fresh DMP+ (linear decay) with the edited model's number
of kernels to the edited trajectory. Both are rolled out at its times and scored with eq. (7).

Fig. 6 uses a synthetic closed outline (a "figurine": a round body and a head) whose head is
replaced by one almost twice as long; the statistics use UJI characters whose middle segment is
replaced by a segment of another character, mapped by a similarity transform onto the replaced
segment's end points, of 0.5 to 2 times its length.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

import dmpplus
from apprentice.experiments.joining import n_kernels_of
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import paired_ratio, summary, wilcoxon_paired
from apprentice.experiments.uji import Demo

__all__ = [
    "CLAIM",
    "INSERT_TARGET",
    "edit",
    "figurine",
    "insert_case",
    "insertion_section",
    "similarity_onto",
    "uji_cases",
]

#: the issue's target for the median MSE ratio insertion / batch
INSERT_TARGET = 1.5
#: what experiment 4 checks
CLAIM = ("Replacing a segment of a learned primitive by a new demonstration of any length (here "
         "almost twice as long) is as accurate as learning the edited trajectory at once, "
         "re-learning only a constant number of kernels.")
#: lengths of the new segment relative to the one it replaces, for the UJI cases
LENGTH_RATIOS = (0.5, 1.0, 1.5, 2.0)


def edit(t, y, i1: int, i2: int, y_new) -> tuple[np.ndarray, np.ndarray]:
    """Replace samples ``i1..i2`` of ``y`` by ``y_new``, keeping the sampling step.

    Parameters
    ----------
    t : array, shape (P,)
        Uniform times.
    y : array, shape (P, D)
    i1, i2 : int
        First and last replaced samples, ``0 < i1 < i2 < P - 1``.
    y_new : array, shape (M, D)
        The new segment; its first and last samples take the places of ``y[i1]`` and ``y[i2]``.

    Returns
    -------
    t_edit : array, shape (P - (i2 - i1 + 1) + M,)
        Uniform at the step of ``t``, from ``t[0]``.
    y_edit : array, shape (P - (i2 - i1 + 1) + M, D)
    """
    if not 0 < i1 < i2 < len(y) - 1:
        raise ValueError(f"need 0 < i1 < i2 < {len(y) - 1}, got i1={i1}, i2={i2}")
    y_edit = np.vstack([y[:i1], y_new, y[i2 + 1:]])
    t_edit = t[0] + np.arange(len(y_edit)) * (t[1] - t[0])
    return t_edit, y_edit


def insert_case(t, y, i1: int, i2: int, y_new, n_kernels: int, n_new: int) -> dict:
    """Learn ``(t, y)``, insert ``y_new`` over samples ``i1..i2`` and batch-learn the edit.

    Parameters
    ----------
    t : array, shape (P,)
    y : array, shape (P, D)
    i1, i2 : int
        Replaced samples (see :func:`edit`).
    y_new : array, shape (M, D)
        The new segment, sampled at the step of ``t``.
    n_kernels : int
        Kernels of the original model.
    n_new : int
        Kernels given to the new segment (``dmpplus.insert``'s ``n_kernels``).

    Returns
    -------
    dict
        ``t``, ``y`` (the edited trajectory), ``y_insert``, ``y_batch``, ``mse_insert``,
        ``mse_batch``, ``n_kernels`` (of the edited model), ``relearned``, ``i1`` and ``i2_new``
        (the new segment's last sample in the edited trajectory).
    """
    model = dmpplus.DMPPlus(n_kernels=n_kernels, decay="linear").fit(t, y)
    dt = float(t[1] - t[0])
    t_new = np.arange(len(y_new)) * dt
    edited = dmpplus.insert(model, float(t[i1] - t[0]), float(t[i2] - t[0]), t_new, y_new,
                            n_kernels=n_new)
    t_edit, y_edit = edit(t, y, i1, i2, y_new)
    n = n_kernels_of(edited)
    batch = dmpplus.DMPPlus(n_kernels=n, decay="linear").fit(t_edit, y_edit)
    y_ins = edited.rollout(t=t_edit - t_edit[0])
    y_bat = batch.rollout()
    return {"t": t_edit, "y": y_edit, "y_insert": y_ins, "y_batch": y_bat,
            "mse_insert": float(dmpplus.mse(y_edit, y_ins)),
            "mse_batch": float(dmpplus.mse(y_edit, y_bat)), "n_kernels": n,
            "relearned": len(getattr(edited, "relearned_kernels_", [])),
            "i1": i1, "i2_new": i1 + len(y_new) - 1}


def _resample_by_arclength(points: np.ndarray, step: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(round(s[-1] / step), 2)
    s_new = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(s_new, s, points[:, d]) for d in range(points.shape[1])])


def _outline(head: float, theta: np.ndarray, radius: float, width: float) -> np.ndarray:
    # a round body with a smooth bump (the head) of relative height `head` around the top
    u = (theta - np.pi / 2) / width
    bump = np.where(np.abs(u) < 1, np.cos(np.pi * u / 2) ** 2, 0.0)
    r = radius * (1 + head * bump)
    return np.column_stack([r * np.cos(theta), r * np.sin(theta) + radius])


def figurine(
    rate_hz: float = 100.0,
    speed: float = 0.05,
    radius: float = 0.04,
    width: float = 0.6,
    head: float = 0.6,
    length_ratio: float = 1.9,
) -> dict:
    """A closed outline whose head segment is to be replaced by one ``length_ratio`` times longer.

    Parameters
    ----------
    rate_hz : float
        Sampling rate, Hz.
    speed : float
        Constant tool speed along the outline, m/s.
    radius : float
        Body radius, m.
    width : float
        Half-width of the head, radians of the body.
    head : float
        Head height relative to the radius.
    length_ratio : float
        Wanted arc length of the new head over the old one (bisection on the new head's height).

    Returns
    -------
    dict
        ``t`` (P,), ``y`` (P, 2) the closed outline from the bottom, counter-clockwise;
        ``i1``, ``i2`` the replaced samples; ``y_new`` (M, 2) the new head; ``ratio`` its
        measured arc-length ratio.
    """
    step = speed / rate_hz
    th_lo, th_hi = np.pi / 2 - width, np.pi / 2 + width

    def seg(h: float) -> np.ndarray:
        return _outline(h, np.linspace(th_lo, th_hi, 2000), radius, width)

    def length(p: np.ndarray) -> float:
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    before = _outline(head, np.linspace(-np.pi / 2, th_lo, 2000), radius, width)
    after = _outline(head, np.linspace(th_hi, 1.5 * np.pi, 2000), radius, width)
    parts = [_resample_by_arclength(p, step) for p in (before, seg(head), after)]
    y = np.vstack([parts[0], parts[1][1:], parts[2][1:]])
    i1 = len(parts[0]) - 1
    i2 = i1 + len(parts[1]) - 1
    old_len = length(seg(head))
    lo, hi = head, 20 * head + 20
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if length(seg(mid)) < length_ratio * old_len else (lo, mid)
    y_new = _resample_by_arclength(seg(0.5 * (lo + hi)), step)
    y_new[0], y_new[-1] = y[i1], y[i2]
    t = np.arange(len(y)) / rate_hz
    return {"t": t, "y": y, "i1": i1, "i2": i2, "y_new": y_new,
            "ratio": length(y_new) / length(y[i1:i2 + 1])}


def similarity_onto(segment: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Rotate, scale and translate a 2-D ``segment`` so its end points land on ``start``/``end``.

    Parameters
    ----------
    segment : array, shape (M, 2)
    start, end : array, shape (2,)

    Returns
    -------
    array, shape (M, 2)
        Exactly ``start`` first and ``end`` last.
    """
    a, b = complex(*segment[0]), complex(*segment[-1])
    if a == b:
        raise ValueError("segment starts and ends at the same point: no similarity maps it")
    s, e = complex(*start), complex(*end)
    k = (e - s) / (b - a)
    z = (segment[:, 0] + 1j * segment[:, 1] - a) * k + s
    out = np.column_stack([z.real, z.imag])
    out[0], out[-1] = start, end
    return out


def uji_cases(demos: Sequence[Demo], n_cases: int, seed: int = 0,
              ratios: Sequence[float] = LENGTH_RATIOS):
    """Edits built from UJI characters: a middle segment of one replaced by a piece of another.

    The replaced segment runs from 30 % to 60 % of the character's samples; the new one is taken
    from a random other character at a random place, ``ratio`` times as many samples long, mapped
    by :func:`similarity_onto` with a scale between 1/4 and 4 (otherwise another donor is drawn).

    Yields
    ------
    dict
        ``target``, ``donor`` (Demo keys), ``ratio``, ``i1``, ``i2``, ``y_new`` (M, 2).
    """
    rng = np.random.default_rng(seed)
    made = 0
    attempts = 0
    while made < n_cases and attempts < 50 * n_cases:
        attempts += 1
        ratio = ratios[made % len(ratios)]
        target = demos[int(rng.integers(len(demos)))]
        p = len(target.t)
        i1, i2 = round(0.3 * (p - 1)), round(0.6 * (p - 1))
        m = round(ratio * (i2 - i1)) + 1
        donor = demos[int(rng.integers(len(demos)))]
        if donor.key == target.key or len(donor.t) < m or m < 3 or i2 - i1 < 2:
            continue
        j = int(rng.integers(len(donor.t) - m + 1))
        piece = donor.y[j:j + m]
        chord_piece = np.linalg.norm(piece[-1] - piece[0])
        chord_target = np.linalg.norm(target.y[i2] - target.y[i1])
        if chord_piece == 0 or not 0.25 <= chord_target / chord_piece <= 4:
            continue
        made += 1
        yield {"target": target, "donor": donor.key, "ratio": float(ratio), "i1": i1, "i2": i2,
               "y_new": similarity_onto(piece, target.y[i1], target.y[i2])}


def fig6(result: dict, fig: dict, path: Path) -> None:
    """Fig. 6: the outline, its edit, insertion and batch learning."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_, axes = plt.subplots(1, 2, figsize=(11, 5))
    ax = axes[0]
    ax.plot(fig["y"][:, 0] * 100, fig["y"][:, 1] * 100, color="0.6", lw=4, label="original")
    ax.plot(result["y"][:, 0] * 100, result["y"][:, 1] * 100, "k-", lw=2, label="edited")
    ax.plot(result["y_insert"][:, 0] * 100, result["y_insert"][:, 1] * 100, "C3-", lw=1.2,
            label="insertion (Alg. 4)")
    ax.plot(result["y_batch"][:, 0] * 100, result["y_batch"][:, 1] * 100, "C0--", lw=1.2,
            label="batch")
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f"head replaced by one {fig['ratio']:.2f}× as long")
    ax.legend(fontsize=8)
    ax = axes[1]
    t = result["t"]
    for name, key, style in (("insertion", "y_insert", "C3-"), ("batch", "y_batch", "C0--")):
        err = np.linalg.norm(result[key] - result["y"], axis=1) * 1000
        ax.plot(t, err, style, label=name)
    for i in (result["i1"], result["i2_new"]):
        ax.axvline(t[i], color="grey", lw=0.8, ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error [mm]")
    ax.set_title(f"{result['n_kernels']} kernels (insertion and batch)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig_.tight_layout()
    fig_.savefig(path, dpi=120)
    plt.close(fig_)


def _new_kernels(n_kernels: int, n_old: int, n_new: int) -> int:
    # the new segment gets kernels at the density of the original model, at least 3
    return max(3, round(n_kernels * n_new / n_old))


def insertion_section(
    demos: Sequence[Demo],
    out_dir: Path,
    n_cases: int = 400,
    n_kernels: int = 10,
    figurine_kernels: int = 30,
    seed: int = 0,
    tick: Callable[[], None] | None = None,
) -> Section:
    """Fig. 6 on the figurine, then insertion vs batch over ``n_cases`` UJI edits."""
    fig = figurine()
    p = len(fig["t"])
    fres = insert_case(fig["t"], fig["y"], fig["i1"], fig["i2"], fig["y_new"], figurine_kernels,
                       _new_kernels(figurine_kernels, p, len(fig["y_new"])))
    fig6(fres, fig, out_dir / "fig6_insert.png")

    per_ratio: dict[float, dict[str, list]] = {}
    failures = []
    for case in uji_cases(demos, n_cases, seed):
        d = case["target"]
        try:
            r = insert_case(d.t, d.y, case["i1"], case["i2"], case["y_new"], n_kernels,
                            _new_kernels(n_kernels, len(d.t), len(case["y_new"])))
        except Exception as exc:  # reported in the section, not fatal
            failures.append((d.key, case["donor"], case["ratio"], f"{type(exc).__name__}: {exc}"))
        else:
            rows = per_ratio.setdefault(case["ratio"], {"insert": [], "batch": [],
                                                        "relearned": [], "cases": []})
            rows["insert"].append(r["mse_insert"])
            rows["batch"].append(r["mse_batch"])
            rows["relearned"].append(r["relearned"])
            rows["cases"].append([d.key, case["donor"]])
        if tick:
            tick()
    if not per_ratio:
        raise RuntimeError(f"every insertion failed, e.g. {failures[:1]}")
    all_ins = [v for rows in per_ratio.values() for v in rows["insert"]]
    all_bat = [v for rows in per_ratio.values() for v in rows["batch"]]
    overall = paired_ratio(all_ins, all_bat)
    test = wilcoxon_paired(all_ins, all_bat)
    by_ratio = {f"{k:g}": {"n": len(v["insert"]), "mse_ratio": paired_ratio(v["insert"],
                                                                            v["batch"]),
                           "relearned": summary(v["relearned"])}
                for k, v in sorted(per_ratio.items())}
    relearned = summary([v for rows in per_ratio.values() for v in rows["relearned"]])
    meets = overall["median"] <= INSERT_TARGET
    table = md_table(
        ["new / replaced length", "cases", "median MSE ratio insert/batch", "Q1", "Q3",
         "re-learned kernels (median)"],
        [[k, v["n"], v["mse_ratio"]["median"], v["mse_ratio"]["q1"], v["mse_ratio"]["q3"],
          v["relearned"]["median"]] for k, v in by_ratio.items()]
        + [["all", overall["n"], overall["median"], overall["q1"], overall["q3"],
            relearned["median"]]])
    worst = max(by_ratio.items(), key=lambda kv: kv[1]["mse_ratio"]["median"])
    verdict = (
        f"Figurine ({p} samples, {figurine_kernels} kernels; head replaced by one "
        f"{fig['ratio']:.2f}× as long; edited model {fres['n_kernels']} kernels): insertion MSE "
        f"{fmt(fres['mse_insert'])} m² against {fmt(fres['mse_batch'])} m² for batch learning "
        f"(ratio {fmt(fres['mse_insert'] / fres['mse_batch'])}). Over {overall['n']} UJI edits "
        f"the median per-case ratio insert/batch is {fmt(overall['median'])} (IQR "
        f"{fmt(overall['q1'])}–{fmt(overall['q3'])}; insertion better on {test['n_a_less']} of "
        f"{test['n']}, Wilcoxon p = {fmt(test['p_value'], 2)}): "
        + (f"**supported** — comparable to batch learning (target ≤ {INSERT_TARGET})" if meets
           else f"**not supported** — insertion is less accurate than batch learning beyond "
                f"the target ratio {INSERT_TARGET}")
        + f"; the worst length ratio is {worst[0]} (median {fmt(worst[1]['mse_ratio']['median'])})."
        + f" Kernels re-learned per insertion: median {fmt(relearned['median'])} (range "
        f"{fmt(relearned['min'])}–{fmt(relearned['max'])}).")
    numbers = {"figurine": {"n_samples": p, "n_kernels": figurine_kernels,
                            "edited_kernels": fres["n_kernels"], "length_ratio": fig["ratio"],
                            "mse_insert": fres["mse_insert"], "mse_batch": fres["mse_batch"],
                            "relearned": fres["relearned"]},
               "n_cases": overall["n"], "n_kernels": n_kernels, "seed": seed,
               "mse_ratio": overall, "wilcoxon": test, "by_length_ratio": by_ratio,
               "relearned": relearned, "supported": bool(meets),
               "n_failed": len(failures), "failures": failures[:20],
               "per_case": {f"{k:g}": v for k, v in sorted(per_ratio.items())}}
    notes = [f"UJI edits: each target character learned with N = {n_kernels}; samples 30 %–60 % "
             "replaced by a piece of another character, 0.5–2× as many samples, mapped by a "
             "similarity onto the replaced end points; the new segment gets kernels at the "
             "original density (at least 3); batch learning uses the edited model's number of "
             "kernels."]
    if failures:
        notes.append(f"{len(failures)} insertions failed, e.g. {failures[0]}.")
    return Section("insertion", "Fig. 6 — insertion of any length (Algorithm 4) against batch "
                   "learning", CLAIM, verdict, [table], ["fig6_insert.png"], numbers, notes)
