"""The token that authorises writes to the cell's servers (the knowledge base's REST face, the
station).

One random token per user, made at the first start of a server and kept in
``$APPRENTICE_HOME/token`` (see :func:`apprentice.home.default_home`), readable by its owner only
(mode 0600). A client sends it as ``Authorization: Bearer TOKEN``; a process of the same user
reads it with :func:`load_or_create_token`. A web page of another site cannot read the file, and
cannot send the header without a CORS preflight, which the servers never grant.

>>> token = load_or_create_token()  # doctest: +SKIP
>>> httpx.put(url, json=body, headers=auth_header(token))  # doctest: +SKIP

A bus request carries no header, and a token sent in the clear over a network can be taken and
replayed. A request that writes over the bus is therefore *signed* with the token as the shared
secret (:func:`sign`): an HMAC-SHA256 over what it is for, a timestamp, a random nonce and the
request's bytes. The receiver (:class:`RequestVerifier`) recomputes it, refuses a timestamp
outside its window and a nonce it has seen inside it, so a signature proves the sender knows the
token, a tampered request fails, and a request heard on the wire cannot be sent again.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from apprentice.home import default_home

__all__ = [
    "AuthenticationError",
    "RequestVerifier",
    "Signature",
    "auth_header",
    "load_or_create_token",
    "sign",
    "token_matches",
    "token_path",
]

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


class AuthenticationError(PermissionError):
    """A signed request was refused: no signature, a wrong one, too old, or replayed."""


@dataclass(frozen=True)
class Signature:
    """The credential of one signed request.

    Attributes
    ----------
    timestamp_ms : int
        When it was signed, milliseconds since the epoch (the sender's clock).
    nonce : str
        32 random hex digits, never used twice.
    mac : str
        HMAC-SHA256 (hex) of :func:`signed_text` under the token.
    """

    timestamp_ms: int
    nonce: str
    mac: str


def signed_text(purpose: str, timestamp_ms: int, nonce: str, body: bytes) -> bytes:
    """The bytes a :class:`Signature` covers: ``purpose``, time, nonce and the request body.

    ``purpose`` names what the request is for (the service), so a signature made for one
    service is worthless for another.
    """
    return f"{purpose}\n{timestamp_ms}\n{nonce}\n".encode() + body


def _mac(token: str, text: bytes) -> str:
    return hmac.new(token.encode(), text, hashlib.sha256).hexdigest()


def sign(token: str, purpose: str, body: bytes, *, now: float | None = None) -> Signature:
    """Sign one request with the shared ``token``.

    Parameters
    ----------
    token : str
        The user's token (:func:`load_or_create_token`).
    purpose : str
        What the request is for (the service's name).
    body : bytes
        The request's canonical bytes (the receiver computes the same from what it received).
    now : float, optional
        The time, s since the epoch (default: the clock).

    Returns
    -------
    Signature
    """
    stamp = round((time.time() if now is None else now) * 1000)
    nonce = secrets.token_hex(16)
    return Signature(stamp, nonce, _mac(token, signed_text(purpose, stamp, nonce, body)))


class RequestVerifier:
    """Checks signed requests: the MAC, the time window and that no nonce comes twice.

    Parameters
    ----------
    token : str
        The shared secret.
    window_s : float
        Largest difference between the signature's time and the receiver's clock, s; a nonce
        is remembered for twice as long, so a replay is refused whenever it comes.
    clock : callable
        The time, s since the epoch (a test passes its own).

    Notes
    -----
    Thread-safe. At most one request per nonce is ever accepted.
    """

    def __init__(
        self, token: str, window_s: float = 30.0, clock: Callable[[], float] = time.time
    ) -> None:
        if not window_s > 0:
            raise ValueError(f"window_s must be > 0, got {window_s!r}")
        self._token = token
        self.window_s = float(window_s)
        self._clock = clock
        self._seen: dict[str, float] = {}
        self._lock = threading.Lock()

    def verify(self, purpose: str, body: bytes, signature: Signature | None) -> None:
        """Accept the request or raise.

        Raises
        ------
        AuthenticationError
            Saying why: unsigned, a signature that does not match (a wrong token, or the
            request changed after it was signed), outside the time window, or replayed.
        """
        if signature is None or not signature.mac:
            raise AuthenticationError("the request is not signed (it needs the user's token)")
        expected = _mac(
            self._token, signed_text(purpose, signature.timestamp_ms, signature.nonce, body)
        )
        if not hmac.compare_digest(expected, signature.mac):
            raise AuthenticationError(
                "the request's signature does not match: another token, or the request was "
                "changed on the way"
            )
        now = self._clock()
        age = now - signature.timestamp_ms / 1000
        if abs(age) > self.window_s:
            raise AuthenticationError(
                f"the request was signed {age:+.0f} s from now, outside the {self.window_s:g} s "
                "window (a replay, or the clocks differ)"
            )
        with self._lock:
            for nonce, seen in list(self._seen.items()):
                if now - seen > 2 * self.window_s:
                    del self._seen[nonce]
            if signature.nonce in self._seen:
                raise AuthenticationError("the request was replayed (its nonce was used before)")
            self._seen[signature.nonce] = now
