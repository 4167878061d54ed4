"""The station's access token: who may write over the station (publish, call, post).

The token is a random secret kept in ``$APPRENTICE_HOME/token`` (mode 0600, made on the first
start): the same file, and the same format, as the knowledge base's REST face uses for its writes
(issue 18, being added on another branch as ``apprentice.auth``; once it is on main this module
gives way to it). ``apprentice station`` prints the page's address with the token in its fragment
(``http://127.0.0.1:8080/#token=...``): the fragment never leaves the browser in a request, the
page keeps it for the session and proves it to the rosbridge endpoint with the rosauth digest
(:func:`apprentice.station.rosbridge.mac`) and to the HTTP endpoints as a bearer token.
"""

from __future__ import annotations

import hmac
import os
import secrets
from pathlib import Path

__all__ = ["TOKEN_FILE", "bearer_ok", "load_token"]

TOKEN_FILE = "token"


def load_token(home: str | os.PathLike) -> str:
    """The token in ``home``, made (atomically, readable by the owner only) if there is none.

    Raises
    ------
    ValueError
        If the token file exists but holds no token.
    """
    path = Path(home) / TOKEN_FILE
    if path.exists():
        token = path.read_text(encoding="utf-8").strip()
        if not token:
            raise ValueError(f"{path} is empty: delete it and a new token will be made")
        return token
    path.parent.mkdir(parents=True, exist_ok=True)
    token = secrets.token_urlsafe(24)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(token + "\n")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return token


def bearer_ok(header: str | None, token: str | None) -> bool:
    """Whether an ``Authorization`` header carries ``Bearer <token>`` (always, if no token)."""
    if token is None:
        return True
    if not header or not header.startswith("Bearer "):
        return False
    return hmac.compare_digest(header[len("Bearer ") :].strip(), token)
