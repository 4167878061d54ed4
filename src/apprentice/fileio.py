"""Writing files so that a crash never leaves a half-written file where a good one was.

Everything is written to a temporary file beside its target and renamed over it only once
complete (``os.replace`` is atomic on one file system); on an error the temporary file is removed
and the old file, if any, stays as it was. ``dmpplus`` has its own copy of this for its model
files, since it does not depend on ``apprentice``.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["replacing", "save_figure", "write_text_atomic"]


@contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path``, moved over ``path`` when the block ends without error.

    The temporary name keeps the target's extension, so writers that pick a format from it
    (matplotlib, soundfile) write the right one.

    Examples
    --------
    >>> with replacing("out.png") as tmp:  # doctest: +SKIP
    ...     fig.savefig(tmp)
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix or ".tmp"
    )
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes the file private; give it an ordinary file's mode
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str, newline: str | None = None) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file and a rename."""
    with replacing(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline=newline)


def save_figure(fig, path: str | os.PathLike, **savefig_kwargs) -> Path:
    """``fig.savefig`` to ``path`` through a temporary file and a rename; returns ``path``."""
    with replacing(path) as tmp:
        fig.savefig(tmp, **savefig_kwargs)
    return Path(path)
