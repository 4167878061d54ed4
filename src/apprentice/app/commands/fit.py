"""``apprentice fit``: learn a DMP+ from a demonstration CSV, save it, and plot it.

The CSV has a header row naming its columns, one of them the time in seconds (``t`` or
``time``), the others the positions to learn (or those chosen with ``--columns``); lines that
start with ``#`` are comments. Example::

    t,x,y
    0.00,0.0,0.0
    0.02,0.1,0.3
"""

from __future__ import annotations

import argparse
import csv
import logging
from pathlib import Path

import numpy as np

import dmpplus
from apprentice.fileio import save_figure

logger = logging.getLogger(__name__)

TIME_COLUMNS = ("t", "time")


def read_demonstration_csv(path, columns: list[str] | None = None):
    """Read ``(t, y, names)`` from a CSV file, naming the line of any bad value.

    Returns
    -------
    t : ndarray, shape (n_samples,)
    y : ndarray, shape (n_samples, n_dims)
    names : list of str, the n_dims column names
    """
    path = Path(path)
    with path.open(newline="") as fh:
        rows = [
            (n, row)
            for n, row in enumerate(csv.reader(fh), start=1)
            if row and not row[0].lstrip().startswith("#")
        ]
    if not rows:
        raise ValueError(f"{path}: no header row and no data")
    header_line, header = rows[0]
    header = [h.strip() for h in header]
    time_col = next((i for i, h in enumerate(header) if h.lower() in TIME_COLUMNS), None)
    if time_col is None:
        raise ValueError(
            f"{path}:{header_line}: no time column; name one of the columns {TIME_COLUMNS}"
        )
    if columns:
        unknown = [c for c in columns if c not in header]
        if unknown:
            raise ValueError(f"{path}: no column named {unknown}; the columns are {header}")
        value_cols = [header.index(c) for c in columns]
    else:
        value_cols = [i for i in range(len(header)) if i != time_col]
    if not value_cols:
        raise ValueError(f"{path}:{header_line}: no position columns besides the time")
    data = np.empty((len(rows) - 1, 1 + len(value_cols)))
    for k, (line, row) in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError(
                f"{path}:{line}: expected {len(header)} values (as the header), got {len(row)}"
            )
        for j, col in enumerate([time_col, *value_cols]):
            try:
                data[k, j] = float(row[col])
            except ValueError:
                raise ValueError(
                    f"{path}:{line}: column {header[col]!r} holds {row[col]!r}, not a number"
                ) from None
    return data[:, 0], data[:, 1:], [header[i] for i in value_cols]


def plot_reproduction(model, t, y, names, path) -> None:
    """PNG of demonstration against reproduction: position, velocity, acceleration per column."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sim = model.simulate()
    dt = model.dt_
    demo_v = np.gradient(y, dt, axis=0)
    demo_a = np.gradient(demo_v, dt, axis=0)
    rel = t - t[0]
    fig, axes = plt.subplots(
        3, len(names), figsize=(4.2 * len(names), 7.5), squeeze=False, sharex=True
    )
    for d, name in enumerate(names):
        panels = (
            (y, sim.y, "position"),
            (demo_v, sim.yd, "velocity"),
            (demo_a, sim.ydd, "acceleration"),
        )
        for row, (demo, rep, what) in enumerate(panels):
            ax = axes[row, d]
            ax.plot(rel, demo[:, d], color="0.55", lw=2.5, label="demonstration")
            ax.plot(rel, rep[:, d], color="tab:red", lw=1.2, label="DMP+ reproduction")
            ax.set_ylabel(f"{name} {what}")
            ax.grid(alpha=0.3)
        axes[-1, d].set_xlabel("time (s)")
    axes[0, 0].legend(loc="best", fontsize=8)
    mse = dmpplus.mse(y, sim.y)
    fig.suptitle(f"{type(model).__name__} ({model.decay}, N = {model.n_kernels_}): MSE {mse:.3g}")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.split("\n\n")[0] + ". " + __doc__.split("\n\n")[1]
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("csv", type=Path, metavar="FILE.csv", help="the demonstration")
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--kernels",
        type=int,
        metavar="N",
        help="number of kernels (default: the fewest reaching --phi)",
    )
    group.add_argument(
        "--phi",
        type=float,
        default=1e-6,
        help="MSE threshold for choosing N, section IV-B, relative to the square of the movement's "
        "extent, so that metres and millimetres give the same N (default: 1e-6, an RMS error of "
        "about 0.1%% of the extent)",
    )
    parser.add_argument(
        "--decay",
        choices=("linear", "exponential"),
        default="linear",
        help="canonical system (default: linear)",
    )
    parser.add_argument("--columns", help="comma-separated position columns (default: all)")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="MODEL.json",
        help="where to write the model (default: FILE.model.json)",
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="OUT.png",
        help="write a PNG of demonstration against reproduction",
    )


def run(args: argparse.Namespace) -> int:
    columns = args.columns.split(",") if args.columns else None
    t, y, names = read_demonstration_csv(args.csv, columns)
    if args.kernels is not None:
        model = dmpplus.DMPPlus(n_kernels=args.kernels, decay=args.decay).fit(t, y)
    else:
        model = dmpplus.select_n_kernels(t, y, phi=args.phi, decay=args.decay)
    mse = dmpplus.mse(y, model.rollout())
    out = args.out or args.csv.with_suffix(".model.json")
    model.save(out)
    logger.info(
        "fitted %s with %d kernels on %d samples x %d dims: MSE %.3g; wrote %s",
        args.decay,
        model.n_kernels_,
        len(t),
        len(names),
        mse,
        out,
    )
    if args.plot:
        plot_reproduction(model, t, y, names, args.plot)
        logger.info("wrote %s", args.plot)
    return 0
