"""What the examples share: a command line with ``--out`` and a headless figure."""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt


def output(doc: str, default: str) -> Path:
    """The figure's path from ``--out`` (default ``default`` in the current folder)."""
    parser = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(default), help=f"PNG ({default})")
    return parser.parse_args().out


def save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"wrote {path}")
