"""``apprentice fit``: learn a DMP+ from a demonstration CSV, save it, and plot it.

The CSV (UTF-8, a byte-order mark is allowed) has a header row naming its columns, exactly one of
them the time in seconds (``t`` or ``time``), evenly spaced (absolute clock times such as Unix
time stamps are fine: they are counted from the first), the others the positions to learn (or
those chosen with ``--columns``); lines that start with ``#`` are comments. Numbers are plain
decimals (``12``, ``-0.5``, ``1e-3``); ``1_000``, ``nan`` and ``inf`` are refused. Example::

    t,x,y
    0.00,0.0,0.0
    0.02,0.1,0.3

Without ``--kernels``, N is searched: doubled from 2 until the reproduction's MSE is below
``--phi``, then bisected, trying at most ``--max-kernels`` (default 1000) kernels, so about
2 log2(N) fits whatever the length of the demonstration. The MSE is close to monotone in N, so
this gives the fewest N in practice; ``dmpplus.select_n_kernels`` tries every N in turn.
"""

from __future__ import annotations

import argparse
import csv
import io
import logging
import math
import re
from decimal import Decimal
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from apprentice.fileio import save_figure

if TYPE_CHECKING:
    import dmpplus

logger = logging.getLogger(__name__)

TIME_COLUMNS = ("t", "time")

#: a plain decimal number: what a spreadsheet or numpy writes (no ``_``, no ``nan``/``inf``)
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

#: relative tolerance on the time steps (as ``dmpplus``'s check of a uniform time grid)
_STEP_RTOL = 1e-6

#: default bound of the kernel search
MAX_KERNELS = 1000


def read_demonstration_csv(path, columns: list[str] | None = None):
    """Read ``(t, y, names)`` from a CSV file, naming the file and line of anything wrong.

    The time is returned counted from its first sample (exactly, from the decimal text, so that
    evenly spaced clock times like ``1700000000.02`` stay evenly spaced).

    Returns
    -------
    t : ndarray, shape (n_samples,)
        Seconds since the first sample.
    y : ndarray, shape (n_samples, n_dims)
    names : list of str, the n_dims column names

    Raises
    ------
    ValueError
        If the file is not UTF-8 text, or its header, a value or the time steps are wrong; the
        message starts with ``path:line:``.
    """
    path = Path(path)
    rows = _rows(path)
    if not rows:
        raise ValueError(f"{path}: no header row and no data")
    header_line, header = rows[0]
    header = [h.strip() for h in header]
    time_col, value_cols = _columns(path, header_line, header, columns)
    lines = np.array([line for line, _ in rows[1:]])
    data = np.empty((len(rows) - 1, len(value_cols)))
    times: list[Decimal] = []
    for k, (line, row) in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError(
                f"{path}:{line}: expected {len(header)} values (as the header), got {len(row)}"
            )
        times.append(Decimal(_number(path, line, header[time_col], row[time_col])))
        for j, col in enumerate(value_cols):
            data[k, j] = float(_number(path, line, header[col], row[col]))
    if not np.isfinite(data).all():
        k, j = np.argwhere(~np.isfinite(data))[0]
        raise ValueError(
            f"{path}:{lines[k]}: column {header[value_cols[j]]!r} holds "
            f"{rows[1 + k][1][value_cols[j]].strip()!r}, too large for a float"
        )
    if len(rows) < 4:
        found = {1: "no samples", 2: "one sample"}.get(len(rows), f"{len(rows) - 1} samples")
        raise ValueError(f"{path}: {found} after the header; a demonstration needs at least 3")
    t = np.array([float(x - times[0]) for x in times])
    _check_steps(path, lines, header[time_col], times, t)
    return t, data, [header[i] for i in value_cols]


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    """The non-empty, non-comment rows of the CSV at ``path`` with their line numbers."""
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ValueError(
            f"{path}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}); save the file as UTF-8"
        ) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise ValueError(f"{path}:{line}: a NUL byte: this is a binary file, not CSV text")
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    rows = []
    try:
        for row in reader:
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#"):
                rows.append((reader.line_num, row))
    except csv.Error as exc:
        raise ValueError(f"{path}:{reader.line_num}: not valid CSV: {exc}") from None
    return rows


def _columns(
    path: Path, line: int, header: list[str], columns: list[str] | None
) -> tuple[int, list[int]]:
    """The index of the time column and those of the position columns."""
    where = f"{path}:{line}"
    if all(_NUMBER.fullmatch(h) for h in header):
        raise ValueError(f"{where}: the first row holds numbers; add a header row such as t,x,y")
    if "" in header:
        raise ValueError(f"{where}: column {header.index('') + 1} of the header has no name")
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:
        raise ValueError(f"{where}: the header names {twice[0]!r} twice")
    times = [i for i, h in enumerate(header) if h.lower() in TIME_COLUMNS]
    if not times:
        hint = "; the file seems to use ';' between values" if ";" in header[0] else ""
        raise ValueError(
            f"{where}: no time column (the header is {','.join(header)}); name one of the "
            f"columns {' or '.join(TIME_COLUMNS)}{hint}"
        )
    if len(times) > 1:
        named = " and ".join(repr(header[i]) for i in times)
        raise ValueError(f"{where}: {named} are both time columns; keep one")
    time_col = times[0]
    if columns is not None:
        if not any(columns):
            raise ValueError("--columns is empty; name the position columns, e.g. --columns x,y")
        unknown = [c for c in columns if c not in header]
        if unknown:
            raise ValueError(
                f"--columns: no column named {unknown[0]!r} in {path}; "
                f"the columns are {', '.join(header)}"
            )
        if header[time_col] in columns:
            raise ValueError(f"--columns: {header[time_col]!r} is the time, not a position")
        return time_col, [header.index(c) for c in columns]
    value_cols = [i for i in range(len(header)) if i != time_col]
    if not value_cols:
        raise ValueError(f"{where}: no position columns besides the time")
    return time_col, value_cols


def _number(path: Path, line: int, column: str, text: str) -> str:
    """``text`` stripped if it is a plain decimal number, else a ValueError naming the line."""
    value = text.strip()
    if not _NUMBER.fullmatch(value):
        why = "is empty" if not value else f"holds {value!r}, not a plain number"
        raise ValueError(f"{path}:{line}: column {column!r} {why}")
    return value


def _check_steps(
    path: Path, lines: np.ndarray, name: str, times: list[Decimal], t: np.ndarray
) -> None:
    """Strictly increasing, evenly spaced times, or a ValueError naming the line."""
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"{path}:{lines[k + 1]}: the time {name!r} is {times[k + 1]} after {times[k]} on line "
            f"{lines[k]}; it must increase"
        )
    dt = (t[-1] - t[0]) / (len(t) - 1)
    k = int(np.argmax(np.abs(steps - dt)))
    if abs(steps[k] - dt) > _STEP_RTOL * dt:
        raise ValueError(
            f"{path}:{lines[k + 1]}: uneven time step of {steps[k]:.6g} s (the mean step is "
            f"{dt:.6g} s); DMP+ needs evenly spaced samples: resample the demonstration first"
        )


def fit_once(t, y, n_kernels: int, decay: str, source: Path | str | None = None) -> dmpplus.DMPPlus:
    """A DMP+ with ``n_kernels`` fitted to ``(t, y)``, with ``mse_`` set to its reproduction MSE.

    ``source`` (the demonstration's file) prefixes the message of a demonstration that
    :meth:`dmpplus.DMPPlus.fit` refuses.

    Raises
    ------
    ValueError
        From :meth:`dmpplus.DMPPlus.fit`, e.g. positions too large to integrate in floating
        point.
    """
    import dmpplus  # imported here: SciPy takes seconds to load, a bad input is said at once

    try:
        model = dmpplus.DMPPlus(n_kernels=n_kernels, decay=decay).fit(t, y)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}" if source is not None else str(exc)) from None
    model.mse_ = dmpplus.mse(y, model.rollout())
    return model


def search_kernels(
    t, y, phi: float, decay: str, max_kernels: int = MAX_KERNELS, source: Path | str | None = None
):
    """The DMP+ with about the fewest kernels whose reproduction MSE, eq. (7), is below ``phi``.

    N is doubled from 2 until the MSE is below ``phi``, then bisected between the last N that
    failed and the first that succeeded, so at most about ``2 log2(max_kernels)`` fits.

    Parameters
    ----------
    t : ndarray, shape (n_samples,)
    y : ndarray, shape (n_samples, n_dims)
    phi : float
        MSE threshold, in squared units of ``y``.
    decay : {"linear", "exponential"}
    max_kernels : int
        The largest N tried (at most ``2 n_samples`` are tried in any case).
    source : Path or str, optional
        The demonstration's file, named in the message of a demonstration dmpplus refuses.

    Returns
    -------
    DMPPlus
        Fitted, with ``mse_`` set.

    Raises
    ------
    ValueError
        If no N up to ``max_kernels`` reaches ``phi`` (the message gives the best MSE found).
    """
    if not (math.isfinite(phi) and phi > 0):
        raise ValueError(f"--phi must be a finite number > 0, got {phi!r}")
    if max_kernels < 2:
        raise ValueError(f"--max-kernels must be at least 2, got {max_kernels}")
    top = min(max_kernels, 2 * len(t))
    tried: dict[int, dmpplus.DMPPlus] = {}

    def attempt(n: int) -> bool:
        model = fit_once(t, y, n, decay, source)
        tried[n] = model
        logger.info(
            "N = %d: MSE %.3g (%s phi = %g)",
            n,
            model.mse_,
            "<" if model.mse_ < phi else ">=",
            phi,
        )
        return model.mse_ < phi

    low, n = 1, 2
    while not attempt(n):
        if n == top:
            best = min(tried.values(), key=lambda m: m.mse_)
            raise ValueError(
                f"no number of kernels up to {top} reaches MSE below --phi {phi:g} (the best was "
                f"{best.mse_:.3g} with {best.n_kernels_} kernels); raise --phi or --max-kernels, "
                "or give --kernels"
            )
        low, n = n, min(2 * n, top)
    high = n
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if attempt(mid) else (mid, high)
    return tried[high]


def plot_reproduction(model, t, y, names, path) -> None:
    """PNG of demonstration against reproduction: position, velocity, acceleration per column."""
    import matplotlib

    import dmpplus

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
        help="MSE threshold for choosing N, section IV-B (default: 1e-6)",
    )
    parser.add_argument(
        "--max-kernels",
        type=int,
        default=MAX_KERNELS,
        metavar="N",
        help=f"the largest N the search tries (default: {MAX_KERNELS})",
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
    columns = [c.strip() for c in args.columns.split(",")] if args.columns is not None else None
    out = args.out or args.csv.with_suffix(".model.json")
    _check_outputs(args.csv, out, args.plot)
    if args.kernels is not None and args.kernels < 2:
        raise ValueError(f"--kernels must be at least 2, got {args.kernels}")
    t, y, names = read_demonstration_csv(args.csv, columns)
    if args.kernels is not None and args.kernels > 2 * len(t):
        raise ValueError(
            f"--kernels {args.kernels} is more than twice the {len(t)} samples of {args.csv}"
        )
    if args.kernels is not None:
        model = fit_once(t, y, args.kernels, args.decay, source=args.csv)
    else:
        model = search_kernels(t, y, args.phi, args.decay, args.max_kernels, source=args.csv)
    mse = model.mse_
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


def _check_outputs(demo: Path, out: Path, plot: Path | None) -> None:
    """Refuse outputs that cannot be written, or would overwrite the demonstration, up front."""
    for option, path in (("--out", out), ("--plot", plot)):
        if path is None:
            continue
        if path.resolve() == demo.resolve():
            raise ValueError(f"{option} {path} is the demonstration itself; choose another file")
        if path.is_dir():
            raise ValueError(f"{option} {path} is a directory; give a file name")
        if not path.parent.is_dir():
            raise ValueError(f"{option} {path}: the directory {path.parent} does not exist")
    if plot is not None and plot.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise ValueError(f"--plot {plot}: give a .png (or .svg, .pdf) file name")
