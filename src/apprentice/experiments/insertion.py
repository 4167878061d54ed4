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
from typing import Any

import numpy as np

import dmpplus
from apprentice.experiments.joining import n_kernels_of
from apprentice.experiments.report import Section, fmt, md_table
from apprentice.experiments.stats import paired_ratio, summary, wilcoxon_paired
from apprentice.experiments.uji import Demo
from apprentice.fileio import save_figure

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
CLAIM = (
    "Replacing a segment of a learned primitive by a new demonstration of any length (here "
    "almost twice as long) is as accurate as learning the edited trajectory at once, "
    "re-learning only a constant number of kernels."
)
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
    y_edit = np.vstack([y[:i1], y_new, y[i2 + 1 :]])
    t_edit = t[0] + np.arange(len(y_edit)) * (t[1] - t[0])
    return t_edit, y_edit


def insert_case(
    t, y, i1: int, i2: int, piece, n_kernels: int, n_new: int, reference: str = "learned"
) -> dict:
    """Learn ``(t, y)``, insert a new segment over samples ``i1..i2``, batch-learn the edit.

    Parameters
    ----------
    t : array, shape (P,)
    y : array, shape (P, 2)
    i1, i2 : int
        Replaced samples (see :func:`edit`).
    piece : array, shape (M, 2)
        The new segment, sampled at the step of ``t``; it is mapped by :func:`similarity_onto`
        onto the reference's points at ``i1`` and ``i2``.
    n_kernels : int
        Kernels of the original model.
    n_new : int
        Kernels given to the new segment (``dmpplus.insert``'s ``n_kernels``).
    reference : {"learned", "demonstration"}
        What the edit is made of around the new segment: the original model's reproduction
        (what Algorithm 4 keeps: the segment starts and ends on the learned trajectory) or the
        original demonstration (then ``dmpplus.insert`` blends the small offset between the
        demonstration and the learned trajectory at the segment's ends, and inherits the
        original model's error elsewhere).

    Returns
    -------
    dict
        ``t``, ``y`` (the edited reference), ``y_insert``, ``y_batch``, ``mse_insert``,
        ``mse_batch``, ``n_kernels`` (of the edited model), ``relearned``, ``i1`` and ``i2_new``
        (the new segment's last sample in the edited trajectory).
    """
    if reference not in ("learned", "demonstration"):
        raise ValueError(f"reference must be 'learned' or 'demonstration', got {reference!r}")
    model = dmpplus.DMPPlus(n_kernels=n_kernels, decay="linear").fit(t, y)
    base = model.rollout() if reference == "learned" else np.asarray(y, float)
    y_new = similarity_onto(np.asarray(piece, float), base[i1], base[i2])
    dt = float(t[1] - t[0])
    t_new = np.arange(len(y_new)) * dt
    edited = dmpplus.insert(
        model, float(t[i1] - t[0]), float(t[i2] - t[0]), t_new, y_new, n_kernels=n_new
    )
    t_edit, y_edit = edit(t, base, i1, i2, y_new)
    n = n_kernels_of(edited)
    batch = dmpplus.DMPPlus(n_kernels=n, decay="linear").fit(t_edit, y_edit)
    y_ins = edited.rollout(t=t_edit - t_edit[0])
    y_bat = batch.rollout()
    return {
        "t": t_edit,
        "y": y_edit,
        "y_insert": y_ins,
        "y_batch": y_bat,
        "mse_insert": float(dmpplus.mse(y_edit, y_ins)),
        "mse_batch": float(dmpplus.mse(y_edit, y_bat)),
        "n_kernels": n,
        "relearned": len(getattr(edited, "relearned_kernels_", [])),
        "i1": i1,
        "i2_new": i1 + len(y_new) - 1,
    }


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
    return {
        "t": t,
        "y": y,
        "i1": i1,
        "i2": i2,
        "y_new": y_new,
        "ratio": length(y_new) / length(y[i1 : i2 + 1]),
    }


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


def uji_cases(
    demos: Sequence[Demo], n_cases: int, seed: int = 0, ratios: Sequence[float] = LENGTH_RATIOS
):
    """Edits built from UJI characters: a middle segment of one replaced by a piece of another.

    The replaced segment runs from 30 % to 60 % of the character's samples; the new one is taken
    from a random other character at a random place, ``ratio`` times as many samples long, such
    that :func:`similarity_onto` maps it with a scale between 1/4 and 4 (otherwise another donor
    is drawn).

    Yields
    ------
    dict
        ``target`` (Demo), ``donor`` (key), ``ratio``, ``i1``, ``i2``, ``piece`` (M, 2): the
        donor's samples, to be mapped onto the target by :func:`insert_case`.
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
        piece = donor.y[j : j + m]
        chord_piece = np.linalg.norm(piece[-1] - piece[0])
        chord_target = np.linalg.norm(target.y[i2] - target.y[i1])
        if chord_piece == 0 or not 0.25 <= chord_target / chord_piece <= 4:
            continue
        made += 1
        yield {
            "target": target,
            "donor": donor.key,
            "ratio": float(ratio),
            "i1": i1,
            "i2": i2,
            "piece": piece,
        }


def fig6(result: dict, fig: dict, path: Path) -> None:
    """Fig. 6: the outline, its edit, insertion and batch learning."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_, axes = plt.subplots(1, 2, figsize=(11, 5))
    ax = axes[0]
    ax.plot(fig["y"][:, 0] * 100, fig["y"][:, 1] * 100, color="0.6", lw=4, label="original")
    ax.plot(result["y"][:, 0] * 100, result["y"][:, 1] * 100, "k-", lw=2, label="edited")
    ax.plot(
        result["y_insert"][:, 0] * 100,
        result["y_insert"][:, 1] * 100,
        "C3-",
        lw=1.2,
        label="insertion (Alg. 4)",
    )
    ax.plot(
        result["y_batch"][:, 0] * 100, result["y_batch"][:, 1] * 100, "C0--", lw=1.2, label="batch"
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f"head replaced by one {fig['ratio']:.2f}× as long")
    ax.legend(fontsize=8, loc="center")  # inside the body, clear of the outline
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
    save_figure(fig_, path, dpi=120)
    plt.close(fig_)


def _new_kernels(n_kernels: int, n_old: int, n_new: int) -> int:
    # the new segment gets kernels at the density of the original model, at least 3
    return max(3, round(n_kernels * n_new / n_old))


REFERENCES = ("learned", "demonstration")


def insertion_section(
    demos: Sequence[Demo],
    out_dir: Path,
    n_cases: int = 400,
    n_kernels: int = 10,
    figurine_kernels: int = 30,
    seed: int = 0,
    tick: Callable[[], None] | None = None,
) -> Section:
    """Fig. 6 on the figurine, then insertion vs batch over ``n_cases`` UJI edits.

    Every case is measured against both references of :func:`insert_case`; the verdict is
    drawn from the edited learned trajectory (Algorithm 4's premise), the edited
    demonstration is reported beside it.
    """
    fig = figurine()
    p = len(fig["t"])
    n_fig_new = _new_kernels(figurine_kernels, p, len(fig["y_new"]))
    fres = {
        ref: insert_case(
            fig["t"],
            fig["y"],
            fig["i1"],
            fig["i2"],
            fig["y_new"],
            figurine_kernels,
            n_fig_new,
            reference=ref,
        )
        for ref in REFERENCES
    }
    fig6(fres["learned"], fig, out_dir / "fig6_insert.png")

    per_ratio: dict[float, dict[str, list]] = {}
    failures = []
    for case in uji_cases(demos, n_cases, seed):
        d = case["target"]
        n_new = _new_kernels(n_kernels, len(d.t), len(case["piece"]))
        try:
            r = {
                ref: insert_case(
                    d.t, d.y, case["i1"], case["i2"], case["piece"], n_kernels, n_new, reference=ref
                )
                for ref in REFERENCES
            }
        except Exception as exc:  # reported in the section, not fatal
            failures.append((d.key, case["donor"], case["ratio"], f"{type(exc).__name__}: {exc}"))
        else:
            rows = per_ratio.setdefault(
                case["ratio"],
                {
                    **{f"{k}_{ref}": [] for k in ("insert", "batch") for ref in REFERENCES},
                    "relearned": [],
                    "cases": [],
                },
            )
            for ref in REFERENCES:
                rows[f"insert_{ref}"].append(r[ref]["mse_insert"])
                rows[f"batch_{ref}"].append(r[ref]["mse_batch"])
            rows["relearned"].append(r["learned"]["relearned"])
            rows["cases"].append([d.key, case["donor"]])
        if tick:
            tick()
    if not per_ratio:
        raise RuntimeError(f"every insertion failed, e.g. {failures[:1]}")

    def pooled(key: str) -> list[float]:
        return [v for rows in per_ratio.values() for v in rows[key]]

    overall = {
        ref: paired_ratio(pooled(f"insert_{ref}"), pooled(f"batch_{ref}")) for ref in REFERENCES
    }
    test = {
        ref: wilcoxon_paired(pooled(f"insert_{ref}"), pooled(f"batch_{ref}")) for ref in REFERENCES
    }
    by_ratio: dict[str, dict[str, Any]] = {
        f"{k:g}": {
            "n": len(v["relearned"]),
            **{
                f"mse_ratio_{ref}": paired_ratio(v[f"insert_{ref}"], v[f"batch_{ref}"])
                for ref in REFERENCES
            },
            "relearned": summary(v["relearned"]),
        }
        for k, v in sorted(per_ratio.items())
    }
    relearned = summary(pooled("relearned"))
    main, demo = overall["learned"], overall["demonstration"]
    meets = main["median"] <= INSERT_TARGET
    table = md_table(
        [
            "new / replaced length",
            "cases",
            "median MSE ratio insert/batch (learned edit)",
            "Q1",
            "Q3",
            "median ratio (demonstration edit)",
            "re-learned kernels (median)",
        ],
        [
            [
                k,
                v["n"],
                v["mse_ratio_learned"]["median"],
                v["mse_ratio_learned"]["q1"],
                v["mse_ratio_learned"]["q3"],
                v["mse_ratio_demonstration"]["median"],
                v["relearned"]["median"],
            ]
            for k, v in by_ratio.items()
        ]
        + [
            [
                "all",
                main["n"],
                main["median"],
                main["q1"],
                main["q3"],
                demo["median"],
                relearned["median"],
            ]
        ],
    )
    worst = max(by_ratio.items(), key=lambda kv: kv[1]["mse_ratio_learned"]["median"])
    fl, fd = fres["learned"], fres["demonstration"]
    t_main = test["learned"]
    verdict = (
        f"Figurine ({p} samples, {figurine_kernels} kernels; head replaced by one "
        f"{fig['ratio']:.2f}× as long; edited model {fl['n_kernels']} kernels): insertion MSE "
        f"{fmt(fl['mse_insert'])} m² against {fmt(fl['mse_batch'])} m² for batch learning of the "
        f"edited learned trajectory (ratio {fmt(fl['mse_insert'] / fl['mse_batch'])}). Over "
        f"{main['n']} UJI edits the median per-case ratio insert/batch is {fmt(main['median'])} "
        f"(IQR {fmt(main['q1'])}–{fmt(main['q3'])}; insertion better on {t_main['n_a_less']} of "
        f"{t_main['n']}, Wilcoxon p = {fmt(t_main['p_value'], 2)}): "
        + (
            f"**supported** — comparable to batch learning (target ≤ {INSERT_TARGET})"
            if meets
            else f"**not supported** — insertion is less accurate than batch learning beyond "
            f"the target ratio {INSERT_TARGET}"
        )
        + f"; the worst length ratio is {worst[0]} (median "
        f"{fmt(worst[1]['mse_ratio_learned']['median'])}). Measured against the edited "
        f"demonstration instead (insertion keeps the original model's error outside the "
        f"segment, batch learning does not), the median ratio is {fmt(demo['median'])} (figurine "
        f"{fmt(fd['mse_insert'] / fd['mse_batch'])})."
        + f" Kernels re-learned per insertion: median {fmt(relearned['median'])} (range "
        f"{fmt(relearned['min'])}–{fmt(relearned['max'])})."
    )
    numbers = {
        "figurine": {
            "n_samples": p,
            "n_kernels": figurine_kernels,
            "new_segment_kernels": n_fig_new,
            "length_ratio": fig["ratio"],
            **{
                ref: {
                    "edited_kernels": fres[ref]["n_kernels"],
                    "mse_insert": fres[ref]["mse_insert"],
                    "mse_batch": fres[ref]["mse_batch"],
                    "relearned": fres[ref]["relearned"],
                }
                for ref in REFERENCES
            },
        },
        "n_cases": main["n"],
        "n_kernels": n_kernels,
        "seed": seed,
        "mse_ratio": overall,
        "wilcoxon": test,
        "by_length_ratio": by_ratio,
        "relearned": relearned,
        "supported": bool(meets),
        "n_failed": len(failures),
        "failures": failures[:20],
        "per_case": {f"{k:g}": v for k, v in sorted(per_ratio.items())},
    }
    notes = [
        f"UJI edits: each target character learned with N = {n_kernels}; samples 30 %–60 % "
        "replaced by a piece of another character, 0.5–2× as many samples, mapped by a "
        "similarity onto the reference's points at the ends of the replaced stretch; the "
        "new segment gets kernels at the original density (at least 3); batch learning "
        "uses the edited model's number of kernels. The learned edit is the original "
        "model's reproduction with the new segment in place of the stretch (what "
        "Algorithm 4 is asked to produce); the demonstration edit uses the original "
        "demonstration instead. Fig. 6 shows the learned edit."
    ]
    if failures:
        notes.append(f"{len(failures)} insertions failed, e.g. {failures[0]}.")
    return Section(
        "insertion",
        "Fig. 6 — insertion of any length (Algorithm 4) against batch learning",
        CLAIM,
        verdict,
        [table],
        ["fig6_insert.png"],
        numbers,
        notes,
    )
