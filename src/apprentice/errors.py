"""Turning an exception into the one line a user reads (``apprentice: error: ...``).

Errors of the input (a bad value, a missing or unreadable file) are said as they are; their
messages name the file and line where there is one. Anything else is a fault of the program and
is said as such, with the hint that ``--debug`` shows the traceback.
"""

from __future__ import annotations

__all__ = ["UserError", "one_line"]


class UserError(Exception):
    """Base of errors a user can put right (a store locked by another process, a server down):
    said as they are, like bad values and missing files."""


#: exceptions that mean "the input or the setting is wrong", said without calling them internal
_INPUT_ERRORS = (ValueError, OSError, LookupError, UserError)


def one_line(exc: BaseException) -> str:
    """``exc`` as one line of text naming what was wrong (and the file, where there is one).

    Examples
    --------
    >>> one_line(FileNotFoundError(2, "No such file or directory", "demo.csv"))
    'demo.csv: No such file or directory'
    >>> one_line(ValueError("demo.csv:3: column 'x' holds 'oops', not a number"))
    "demo.csv:3: column 'x' holds 'oops', not a number"
    >>> one_line(ZeroDivisionError("division by zero"))
    'internal error (ZeroDivisionError: division by zero); run with --debug for the traceback'
    """
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        target = f" -> {exc.filename2}" if exc.filename2 is not None else ""
        return f"{exc.filename}{target}: {exc.strerror}"
    if isinstance(exc, MemoryError):
        return "out of memory" + (f" ({_text(exc)})" if str(exc) else "")
    if isinstance(exc, UnicodeDecodeError):
        return f"the text is not {exc.encoding}: {exc.reason} at byte {exc.start}"
    if isinstance(exc, _INPUT_ERRORS):
        return _text(exc)
    return (
        f"internal error ({type(exc).__name__}: {_text(exc)}); run with --debug for the traceback"
    )


def _text(exc: BaseException) -> str:
    """The message of ``exc`` on one line (a multi-line message's lines joined by "; ")."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return "; ".join(lines) if lines else type(exc).__name__
