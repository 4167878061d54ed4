"""``apprentice reproduce --out DIR``: the paper's experiments on the UJI Pen Characters.

The experiments are :func:`apprentice.experiments.reproduce.reproduce`; this module reads the
command's arguments and says what was written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from apprentice.experiments.kernels import DEFAULT_PHIS
from apprentice.experiments.uji import DEFAULT_RATE_HZ

__all__ = ["add_arguments", "run"]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``apprentice reproduce``."""
    parser.description = (
        "Reproduce the DMP+ paper's experiments (Fig. 2 accuracy, Fig. 3 joining, Fig. 6 "
        "insertion, choosing N) on the UJI Pen Characters, beside the peer libraries "
        "movement_primitives and pydmps when installed, and time them all. Writes "
        "OUT/report.md, OUT/results.json and PNG figures."
    )
    parser.add_argument("--out", type=Path, required=True, help="output directory (created)")
    parser.add_argument(
        "--data",
        type=Path,
        default=None,
        help="directory of the UJIpenchars-wNN files (default: data/uji/v1)",
    )
    parser.add_argument(
        "--rates",
        type=_positive_float,
        nargs="+",
        default=[DEFAULT_RATE_HZ, 50.0],
        metavar="HZ",
        help="sampling rates assumed for the characters; the first is the main "
        "one, the others repeat the accuracy comparison (default: 100 50)",
    )
    parser.add_argument(
        "--limit",
        type=_positive_int,
        default=None,
        metavar="N",
        help="use only N characters spread over all writers (quick runs)",
    )
    parser.add_argument(
        "--pairs", type=_positive_int, default=500, help="random pairs joined (500)"
    )
    parser.add_argument(
        "--cases", type=_positive_int, default=400, help="UJI insertion cases (400)"
    )
    parser.add_argument(
        "--sweep-chars",
        type=_positive_int,
        default=100,
        help="characters in the MSE-vs-N sweep (100)",
    )
    parser.add_argument(
        "--phis",
        type=_positive_float,
        nargs="+",
        default=list(DEFAULT_PHIS),
        metavar="PHI",
        help="MSE thresholds for choosing N, m² (1e-7 1e-8 1e-9)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the random pairs and cases")
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="EXPERIMENT",
        help="run only these experiments, e.g. --only joining, and those they need (speed "
        "needs accuracy and kernels_sweep); the experiments are accuracy, kernels_sweep, "
        "joining, insertion, continuous, choosing_n and speed",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run every experiment and write the report; returns the exit status."""
    from apprentice.experiments.reproduce import reproduce

    if sys.argv[1:2] == ["reproduce"]:
        command = "apprentice reproduce " + " ".join(sys.argv[2:])
    else:
        command = f"apprentice reproduce --out {args.out}"
    done = reproduce(
        args.out,
        data=args.data,
        rates=args.rates,
        limit=args.limit,
        pairs=args.pairs,
        cases=args.cases,
        sweep_chars=args.sweep_chars,
        phis=args.phis,
        seed=args.seed,
        progress=not args.no_progress,
        command=command,
        only=args.only,
    )
    failed = f"; experiments that could not run: {done.failed}" if done.failed else ""
    print(
        f"apprentice reproduce: wrote {done.report} and {done.results} in "
        f"{done.elapsed_s:.1f} s{failed}"
    )
    return 1 if done.failed else 0
