"""The token that authorises writes to the cell's servers (the knowledge base's REST face, the
station).

One random token per user, made at the first start of a server and kept in
``$APPRENTICE_HOME/token`` (see :func:`apprentice.home.default_home`), readable by its owner only
(mode 0600). A client sends it as ``Authorization: Bearer TOKEN``; a process of the same user
reads it with :func:`load_or_create_token`. A web page of another site cannot read the file, and
cannot send the header without a CORS preflight, which the servers never grant.

>>> token = load_or_create_token()  # doctest: +SKIP
>>> httpx.put(url, json=body, headers=auth_header(token))  # doctest: +SKIP
"""

from __future__ import annotations

import hmac
import os
import secrets
import stat
from pathlib import Path

from apprentice.home import default_home

__all__ = ["auth_header", "load_or_create_token", "token_matches", "token_path"]

#: the HTTP authorisation scheme of the token
SCHEME = "Bearer"


def token_path(home: str | os.PathLike | None = None) -> Path:
    """Where the token is kept: ``home/token`` (``home`` defaults to ``$APPRENTICE_HOME``)."""
    return Path(home if home is not None else default_home()) / "token"


def load_or_create_token(home: str | os.PathLike | None = None) -> str:
    """The user's token, made (32 random bytes, URL-safe text) and saved on first use.

    The file is created with mode 0600 under a temporary name and linked into place, so two
    servers starting at once agree on one token and a crash never leaves an empty token file.

    Parameters
    ----------
    home : path-like, optional
        The directory holding the token (default: :func:`apprentice.home.default_home`).

    Returns
    -------
    str
        The token.

    Raises
    ------
    PermissionError
        If the token file can be read or written by other users (its mode is not 0600): the
        message says how to fix it.
    ValueError
        If the token file is empty or not a token.
    """
    path = token_path(home)
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        _create(path, secrets.token_urlsafe(32))
    mode = stat.S_IMODE(path.stat().st_mode)
    if mode & 0o077:
        raise PermissionError(
            f"{path} is open to other users (mode {mode:04o}); run: chmod 600 {path}"
        )
    token = path.read_text(encoding="ascii").strip()
    if len(token) < 16 or not token.isascii() or any(c.isspace() for c in token):
        raise ValueError(f"{path} does not hold a token; delete it and a new one is made")
    return token


def _create(path: Path, token: str) -> None:
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(token + "\n")
        try:
            os.link(tmp, path)  # fails if another process made the token meanwhile: keep that one
        except FileExistsError:
            pass
    finally:
        tmp.unlink(missing_ok=True)


def auth_header(token: str) -> dict[str, str]:
    """The HTTP header that carries ``token``: ``{"Authorization": "Bearer TOKEN"}``."""
    return {"Authorization": f"{SCHEME} {token}"}


def token_matches(authorization: str | None, token: str) -> bool:
    """Whether an ``Authorization`` header value carries ``token`` (compared in constant time)."""
    if not authorization:
        return False
    scheme, _, presented = authorization.partition(" ")
    if scheme.lower() != SCHEME.lower():
        return False
    return hmac.compare_digest(presented.strip().encode(), token.encode())
