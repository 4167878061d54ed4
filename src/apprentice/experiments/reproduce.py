"""The paper's experiments on the UJI Pen Characters, all in one run (``apprentice reproduce``).

Runs, on the 925 single-stroke characters (each scaled into 1 cm x 1 cm, sampled at 100 Hz):

1. Fig. 2 accuracy: DMP+ linear (N=10), DMP+ exponential (N=10), original DMP (N=20), with paired
   Wilcoxon tests, repeated at a second sampling rate;
2. the peers movement_primitives and pydmps (N=20) in the same table, and MSE as N grows;
3. Fig. 3 joining "a" and "b", then join vs batch over random pairs;
4. Fig. 6 insertion of a segment almost twice as long, then insertion vs batch on UJI edits;
5. the N that ``select_n_kernels`` picks for several thresholds;
6. speed of every formulation and peer, timed side by side.

Writes ``DIR/report.md`` (tables, PNG figures, one verdict paragraph per experiment, generated
from the numbers) and ``DIR/results.json`` (every number of the report). The command's arguments
are read by :mod:`apprentice.app.commands.reproduce`.
"""

from __future__ import annotations

import logging
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from apprentice.experiments import accuracy, continuous, insertion, joining, kernels, speed
from apprentice.experiments.methods import METHODS, available_methods
from apprentice.experiments.report import Section, render_report, write_results
from apprentice.experiments.uji import DEFAULT_RATE_HZ, load_uji, single_stroke_demos
from apprentice.fileio import write_text_atomic

__all__ = [
    "ACCURACY_KERNELS",
    "EQUAL_N",
    "SECTIONS",
    "SWEEP_KERNELS",
    "Reproduction",
    "reproduce",
]

log = logging.getLogger(__name__)

#: kernels per method in the accuracy comparison (the paper's Fig. 2; peers as the original DMP)
ACCURACY_KERNELS = {
    "dmpplus_linear": 10,
    "dmpplus_exponential": 10,
    "classic": 20,
    "movement_primitives": 20,
    "pydmps": 20,
}
#: numbers of kernels of the MSE-vs-N sweep
SWEEP_KERNELS = (4, 6, 10, 15, 20, 30, 40)
#: the sweep's N at which the speed experiment also compares every method
EQUAL_N = 20
#: the experiments' keys, in the report's order; each with the others it needs
SECTIONS = {
    "accuracy": (),
    "kernels_sweep": (),
    "joining": (),
    "insertion": (),
    "continuous": (),
    "choosing_n": (),
    "speed": ("accuracy", "kernels_sweep"),
}


@dataclass(frozen=True)
class Reproduction:
    """What one run of :func:`reproduce` wrote.

    Attributes
    ----------
    report, results : Path
        ``report.md`` and ``results.json``.
    elapsed_s : float
        Wall seconds of the whole run.
    failed : list of str
        Keys of the experiments that could not run (their sections say why).
    """

    report: Path
    results: Path
    elapsed_s: float
    failed: list[str] = field(default_factory=list)


def _spread(items: list, limit: int | None) -> list:
    """``limit`` items evenly spread over ``items`` (all when ``limit`` is None)."""
    if limit is None or limit >= len(items):
        return list(items)
    if limit < 1:
        raise ValueError(f"limit must be >= 1, got {limit}")
    idx = np.unique(np.linspace(0, len(items) - 1, limit).round().astype(int))
    return [items[i] for i in idx]


def _guarded(key: str, title: str, claim: str, work: Callable[[], Section]) -> Section:
    """Run one experiment; a failure becomes a section that says so instead of ending the run."""
    started = time.perf_counter()
    try:
        section = work()
    except Exception as exc:  # one experiment's failure must not lose the others
        log.exception("experiment %s failed", key)
        section = Section(
            key,
            title,
            claim,
            f"**Could not be run here**: {type(exc).__name__}: {exc}",
            numbers={"error": f"{type(exc).__name__}: {exc}"},
        )
    section.numbers["elapsed_s"] = time.perf_counter() - started
    log.info("experiment %s took %.1f s", key, section.numbers["elapsed_s"])
    return section


def _wanted(only: Sequence[str] | None) -> set[str]:
    """The experiments to run: ``only`` (all by default) and those they need."""
    if only is None:
        return set(SECTIONS)
    unknown = [k for k in only if k not in SECTIONS]
    if unknown:
        raise ValueError(
            f"--only: no experiment {unknown[0]!r}; the experiments are {', '.join(SECTIONS)}"
        )
    return set(only).union(*(SECTIONS[k] for k in only))


def _versions(missing: list[str]) -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for dist in ("numpy", "scipy", "apprentice", "movement-primitives", "pydmps"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def reproduce(
    out: Path,
    *,
    data: Path | None = None,
    rates: Sequence[float] = (DEFAULT_RATE_HZ, 50.0),
    limit: int | None = None,
    pairs: int = 500,
    cases: int = 400,
    sweep_chars: int = 100,
    phis: Sequence[float] = kernels.DEFAULT_PHIS,
    seed: int = 0,
    progress: bool = True,
    command: str | None = None,
    only: Sequence[str] | None = None,
) -> Reproduction:
    """Run the experiments and write ``out/report.md`` and ``out/results.json``.

    Parameters
    ----------
    out : Path
        Output directory (created).
    data : Path, optional
        Directory of the UJIpenchars-wNN files (default: ``data/uji/v1``).
    rates : sequence of float
        Sampling rates assumed for the characters, Hz; the first is the main one, the others
        repeat the accuracy comparison. Must differ from each other.
    limit : int, optional
        Use only ``limit`` characters spread over all writers.
    pairs, cases, sweep_chars : int
        Random pairs joined, UJI insertion cases, characters of the MSE-vs-N sweep.
    phis : sequence of float
        MSE thresholds for choosing N, m².
    seed : int
        Seed of the random pairs and cases.
    progress : bool
        Show a progress bar on stderr.
    command : str, optional
        The command line, for the report's preamble.
    only : sequence of str, optional
        Run only these experiments (keys of :data:`SECTIONS`) and those they need; all by
        default.
    """
    from tqdm import tqdm

    started = time.perf_counter()
    wanted = _wanted(only)
    rates = list(rates)
    out.mkdir(parents=True, exist_ok=True)
    if len(set(rates)) != len(rates):
        raise ValueError(f"--rates must be different from each other, got {rates}")
    characters = load_uji(data)
    every = {r: single_stroke_demos(characters, rate_hz=r) for r in rates}
    per_rate = {r: _spread(every[r], limit) for r in rates}
    main_rate = rates[0]
    demos = per_rate[main_rate]
    methods, missing = available_methods()
    for name in missing:
        log.warning("peer %s is not installed: the report goes on without it", name)
    sweep_demos = _spread(demos, sweep_chars)
    specs = [(m, ACCURACY_KERNELS[m.name]) for m in methods]
    n_pairs = pairs
    n_cases = cases
    work = {
        "accuracy": len(demos) * len(specs) * len(rates),
        "kernels_sweep": len(sweep_demos) * len(methods) * len(SWEEP_KERNELS),
        "joining": len(demos) + n_pairs,
        "insertion": n_cases,
        "choosing_n": len(demos) * len(phis),
        "continuous": 5,
    }
    total = sum(v for k, v in work.items() if k in wanted)
    log.info(
        "%d single-stroke characters at %s Hz; methods: %s",
        len(demos),
        " and ".join(f"{r:g}" for r in rates),
        ", ".join(m.name for m in methods),
    )
    bar = tqdm(
        total=total,
        desc="reproduce",
        unit="fit",
        disable=not progress,
        file=sys.stderr,
        smoothing=0.05,
    )
    sections: list[Section] = []
    measured: dict[float, list[accuracy.Measurement]] = {}

    def step(name: str) -> Callable[[], None]:
        bar.set_postfix_str(name)
        return bar.update

    def run_accuracy() -> Section:
        for rate in rates:
            measured[rate] = accuracy.measure(per_rate[rate], specs, step(f"accuracy {rate:g} Hz"))
        return accuracy.accuracy_section(measured, out)

    def add(key: str, title: str, claim: str, work: Callable[[], Section]) -> None:
        if key in wanted:
            sections.append(_guarded(key, title, claim, work))

    add("accuracy", "Fig. 2 — accuracy", accuracy.CLAIM, run_accuracy)

    swept: dict[str, dict[int, accuracy.Measurement]] = {}

    def run_sweep() -> Section:
        swept.update(accuracy.sweep_kernels(sweep_demos, methods, SWEEP_KERNELS, step("MSE vs N")))
        return accuracy.kernels_sweep_section(swept, methods, len(sweep_demos), out)

    add("kernels_sweep", "MSE as N grows", accuracy.SWEEP_CLAIM, run_sweep)
    add(
        "joining",
        "Fig. 3 — joining",
        joining.CLAIM,
        lambda: joining.joining_section(
            demos,
            out,
            n_pairs=n_pairs,
            seed=seed,
            tick=step("joining"),
            pair=joining.pick_pair(every[main_rate]),
        ),
    )
    add(
        "insertion",
        "Fig. 6 — insertion",
        insertion.CLAIM,
        lambda: insertion.insertion_section(
            demos, out, n_cases=n_cases, seed=seed, tick=step("insertion")
        ),
    )
    add(
        "continuous",
        "A curve in time, and nothing after the end",
        continuous.CLAIM,
        lambda: continuous.continuous_section(demos, tick=step("continuous time")),
    )
    add(
        "choosing_n",
        "Choosing N",
        kernels.CLAIM,
        lambda: kernels.choosing_n_section(
            kernels.choose_n(demos, phis, tick=step("choosing N")), out
        ),
    )
    add(
        "speed",
        "Speed",
        speed.CLAIM,
        lambda: speed.speed_section(
            measured[main_rate],
            main_rate,
            missing,
            {name: per_n[EQUAL_N] for name, per_n in swept.items() if EQUAL_N in per_n},
        ),
    )
    bar.close()

    elapsed = time.perf_counter() - started
    budget = 180.0
    versions = _versions(missing)
    preamble = [
        f"Generated {datetime.now(UTC):%Y-%m-%d %H:%M} UTC by "
        f"`{command or 'apprentice reproduce --out ' + str(out)}`"
        f" in **{elapsed:.0f} s** ({'within' if elapsed <= budget else 'over'} the "
        f"{budget:.0f} s budget) on {os.cpu_count()} cores ({platform.machine()}, shared); "
        "per experiment: "
        + ", ".join(f"{s.key} {s.numbers['elapsed_s']:.0f} s" for s in sections)
        + ".",
        f"Data: UJI Pen Characters v1, {len(demos)} single-stroke characters"
        + (
            f" (a --limit subset of {sum(len(c.strokes) == 1 for c in characters)})"
            if limit
            else ""
        )
        + f", each scaled to fit 1 cm × 1 cm (metres), points taken as sampled at "
        f"{main_rate:g} Hz"
        + (
            " (accuracy repeated at " + ", ".join(f"{r:g}" for r in rates[1:]) + " Hz)"
            if len(rates) > 1 and "accuracy" in wanted
            else ""
        )
        + ". MSE is eq. (7) in m².",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + ".",
        (
            "Peers not installed (skipped): " + ", ".join(missing) + "."
            if missing
            else "Both peer libraries are installed and measured."
        ),
    ]
    results = {
        "generated_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "elapsed_s": elapsed,
        "budget_s": budget,
        "within_budget": elapsed <= budget,
        "cpu_count": os.cpu_count(),
        "versions": versions,
        "missing_peers": missing,
        "n_characters": len(demos),
        "rates_hz": rates,
        "limit": limit,
        "seed": seed,
        "methods": {
            m.name: {"label": m.label, "n_kernels": ACCURACY_KERNELS[m.name], "ours": m.ours}
            for m in METHODS.values()
        },
        **{
            s.key: {"title": s.title, "claim": s.claim, "verdict": s.verdict, **s.numbers}
            for s in sections
        },
    }
    write_results(out / "results.json", results)
    write_text_atomic(
        out / "report.md",
        render_report(
            "Reproducing DMP+ with linear decay on the UJI Pen Characters", preamble, sections
        ),
    )
    failed = [s.key for s in sections if "error" in s.numbers]
    return Reproduction(out / "report.md", out / "results.json", elapsed, failed)
