"""Where the ``apprentice`` command's log goes: a file, so that the terminal shows the conversation.

Every run appends to ``$APPRENTICE_LOG`` (default ``$APPRENTICE_HOME/logs/apprentice.log``, see
:func:`apprentice.home.default_home`), at INFO, or DEBUG with ``--verbose``; the file is rotated at
5 MB (three old files are kept). With ``--verbose`` the log is also written to stderr, through
``tqdm.write`` so that a progress bar is redrawn below the line instead of being cut by it.
Without it nothing but the conversation, the results and the command's own error lines reaches
the terminal.
"""

from __future__ import annotations

import logging
import logging.handlers
import os
import sys
from pathlib import Path

from apprentice.home import default_home

__all__ = ["FORMAT", "configure_logging", "log_path"]

#: one line per record: time, level, logger, message
FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"
_MAX_BYTES = 5 * 1024 * 1024
_BACKUPS = 3


def log_path() -> Path:
    """The log file: ``$APPRENTICE_LOG``, else ``$APPRENTICE_HOME/logs/apprentice.log``."""
    if os.environ.get("APPRENTICE_LOG"):
        return Path(os.environ["APPRENTICE_LOG"]).expanduser()
    return default_home() / "logs" / "apprentice.log"


class _TqdmStderr(logging.Handler):
    """Writes records to stderr above any progress bar (``tqdm.write``)."""

    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm

        try:
            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:
            self.handleError(record)


def configure_logging(verbose: bool = False, service: bool = False) -> Path | None:
    """Send the root logger to the log file (and to stderr if ``verbose`` or ``service``).

    A service (``apprentice serve``, ``ros-bridge``, ``station``) has no conversation on the
    screen: its log is its output, on stderr at INFO as well as in the file (as a unit run by
    systemd logs to the journal).

    The handlers of an earlier call are replaced, so calling it again (a second command in the
    same process) does not log twice.

    Returns
    -------
    Path or None
        The log file, or None if it cannot be written (the log then goes to stderr at WARNING,
        or at DEBUG if ``verbose``, and a line on stderr says why).
    """
    root = logging.getLogger()
    for handler in [h for h in root.handlers if getattr(h, "_apprentice", False)]:
        root.removeHandler(handler)
        handler.close()
    root.setLevel(logging.DEBUG if verbose else logging.INFO)
    formatter = logging.Formatter(FORMAT)
    handlers: list[logging.Handler] = []
    path = log_path()
    written: Path | None = path
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handlers.append(
            logging.handlers.RotatingFileHandler(
                path, maxBytes=_MAX_BYTES, backupCount=_BACKUPS, encoding="utf-8"
            )
        )
    except OSError as exc:
        print(f"apprentice: cannot write the log file {path}: {exc}", file=sys.stderr)
        written = None
    if verbose or service or written is None:
        stderr = _TqdmStderr()
        stderr.setLevel(logging.DEBUG if verbose else logging.INFO if service else logging.WARNING)
        handlers.append(stderr)
    for handler in handlers:
        handler.setFormatter(formatter)
        handler._apprentice = True  # type: ignore[attr-defined]
        root.addHandler(handler)
    return written
