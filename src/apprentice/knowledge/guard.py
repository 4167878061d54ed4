"""What the REST face refuses to run: SPARQL too large, too deeply nested, too long a chain of
operators, or reaching outside the store (``SERVICE``, ``LOAD``).

Oxigraph's parser and planner recurse once per level of nesting and per operator of a chain; a
4.5 KB query of 2,234 nested braces overflowed the server's stack and killed it (segmentation
fault), and so do 600 path steps (``^ap:p/^ap:p/...``) or a few hundred nested collections. The
limits below are far above what the cell's own queries need (they nest at most 4 deep, with at
most 40 operators) and far below what crashes a 64 MiB worker stack (checked in
``tests/knowledge/test_rest_attacks.py``). The text is scanned by a small lexer that skips strings,
IRIs and comments, so ``"{{{"`` in a literal or ``<urn:load>`` is not counted.
"""

from __future__ import annotations

import re

from apprentice.knowledge.backends import SparqlError

__all__ = [
    "MAX_DEPTH",
    "MAX_OPERATORS",
    "MAX_QUERY_BYTES",
    "MAX_UPDATE_BYTES",
    "SparqlRefused",
    "check_sparql",
]

#: largest query text accepted, bytes
MAX_QUERY_BYTES = 64 * 1024
#: largest update text accepted, bytes (an INSERT DATA of a few thousand triples)
MAX_UPDATE_BYTES = 1024 * 1024
#: deepest nesting of ``{ ( [`` accepted
MAX_DEPTH = 32
#: most grouping, path and logical operators (``{ ( [ / | ^ ! & +``, UNION, OPTIONAL, MINUS)
MAX_OPERATORS = 500

#: keywords that make the server fetch an address of the client's choosing
FORBIDDEN = ("SERVICE", "LOAD")

_OPERATORS = set("{([/|^!&+")
_GROUP_KEYWORDS = {"UNION", "OPTIONAL", "MINUS"}
_OPEN, _CLOSE = set("{(["), set("})]")
_IRI = re.compile(r"<[^<>\"{}|^`\\\s]*>")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")


class SparqlRefused(SparqlError):
    """A SPARQL text refused before it runs; ``status`` is the HTTP status to answer with."""

    def __init__(self, message: str, status: int = 400) -> None:
        super().__init__(message)
        self.status = status


def check_sparql(text: str, *, update: bool = False) -> None:
    """Refuse ``text`` if it is too large, nested too deeply, or uses SERVICE or LOAD.

    Parameters
    ----------
    text : str
        A SPARQL query, or an update if ``update``.
    update : bool
        Whether ``text`` is an update (allowed up to :data:`MAX_UPDATE_BYTES`).

    Raises
    ------
    SparqlRefused
        With ``status`` 413 for a text over the size limit, 400 otherwise; the message says which
        limit and where.
    """
    limit = MAX_UPDATE_BYTES if update else MAX_QUERY_BYTES
    size = len(text.encode())
    if size > limit:
        raise SparqlRefused(f"the SPARQL text is {size} bytes; at most {limit} are accepted", 413)
    depth = operators = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end + 1
            continue
        if c in "'\"":
            i = _skip_string(text, i)
            continue
        if c == "<":
            m = _IRI.match(text, i)
            if m:
                i = m.end()
                continue
        if c in _OPERATORS:
            operators += 1
        if c in _OPEN:
            depth += 1
            if depth > MAX_DEPTH:
                raise SparqlRefused(
                    f"the SPARQL text nests deeper than {MAX_DEPTH} levels (at character {i})"
                )
        elif c in _CLOSE:
            depth = max(depth - 1, 0)
        elif c.isalpha() or c == "_":
            m = _WORD.match(text, i)
            assert m is not None  # a letter or "_" always starts a word
            word = m.group().upper()
            before = text[i - 1] if i else " "
            after = text[m.end()] if m.end() < n else " "
            if before not in "?$:@" and after != ":":  # not a variable, prefixed name or tag
                if word in FORBIDDEN:
                    raise SparqlRefused(
                        f"{word} is not allowed here: the knowledge base does not fetch other "
                        "addresses"
                    )
                if word in _GROUP_KEYWORDS:
                    operators += 1
            i = m.end()
            continue
        if operators > MAX_OPERATORS:
            raise SparqlRefused(
                f"the SPARQL text has more than {MAX_OPERATORS} operators (at character {i})"
            )
        i += 1


def _skip_string(text: str, i: int) -> int:
    """The index just past the string literal starting at ``text[i]`` (or the end of the text)."""
    quote = text[i] * 3 if text.startswith(text[i] * 3, i) else text[i]
    j = i + len(quote)
    while j < len(text):
        if text[j] == "\\":
            j += 2
            continue
        if text.startswith(quote, j):
            return j + len(quote)
        if len(quote) == 1 and text[j] == "\n":
            return j  # an unterminated short string: the parser will say so
        j += 1
    return j
