"""Where the apprentice keeps per-user data (knowledge base, learned models, rebuilt speech
models): never inside the source tree or the installed package."""

from __future__ import annotations

import os
from pathlib import Path


def default_home() -> Path:
    """The per-user directory of the apprentice's data.

    ``$APPRENTICE_HOME`` if set, else ``$XDG_DATA_HOME/apprentice``, else
    ``~/.local/share/apprentice``. Never inside the source tree.
    """
    if os.environ.get("APPRENTICE_HOME"):
        return Path(os.environ["APPRENTICE_HOME"]).expanduser()
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base).expanduser() / "apprentice"
