"""The UJI Pen Characters dataset (version 1): parser, loader and the paper's demonstrations.

The files are UNIPEN-like (see ``data/uji/v1/uji.names``)::

    .LEXICON "a" "b" ...            the labels that may occur
    .COMMENT ...                    free text (after a .SEGMENT: ``Class [A]``)
    .HIERARCHY CHARACTER
    .SEGMENT CHARACTER 9-10 ? "j"   one character; 9-10 are the indices of its strokes in the file
    .PEN_DOWN                       a stroke starts
     557  844                       one ``x y`` point a line (tablet units, y grows downwards)
    .PEN_UP                         the stroke ends
    .DT 100                         artificial inter-stroke delay (no timing was recorded)

:func:`parse_uji` checks the whole grammar and raises :class:`UJIFormatError` (a ``ValueError``)
naming the file, the line and why. :func:`load_uji` reads the eleven writer files;
:func:`single_stroke_demos` turns the single-stroke characters into demonstrations ``(t, y)`` as the
paper uses them: each scaled to fit within 1 cm x 1 cm, in metres, at a chosen sampling rate.

Sampling rate
-------------
The dataset carries no timestamps. We assume the points are uniformly sampled at
:data:`DEFAULT_RATE_HZ` = 100 Hz: pen digitisers of tablet PCs like the recording Toshiba
Portégé M400 report positions on the order of 100 times a second (the upstream notes give no
rate), and at 100 Hz the median single-stroke character (about 50 points) takes 0.5 s, a normal
handwriting speed. ``apprentice reproduce`` repeats the accuracy comparison at a second rate
(50 Hz, i.e. characters written twice as slowly) to show the conclusions do not depend on this
choice.

Runs of identical consecutive points, which the upstream notes report as frequent, are kept, as
those notes leave that choice to the user: under uniform sampling they are moments in which the
pen stands still.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "CHARACTER_SIZE_M",
    "DEFAULT_RATE_HZ",
    "Character",
    "Demo",
    "UJIFormatError",
    "default_data_dir",
    "load_uji",
    "parse_uji",
    "read_uji_file",
    "single_stroke_demos",
    "to_demo",
]

#: Side of the square every character is scaled to fit in, metres (1 cm, as in the paper).
CHARACTER_SIZE_M = 0.01
#: Assumed sampling rate of the tablet, Hz (see the module docstring for why).
DEFAULT_RATE_HZ = 100.0

_SEGMENT = re.compile(r'^\.SEGMENT\s+CHARACTER\s+(\d+)(?:-(\d+))?\s+\?\s+"(.)"$')
_POINT = re.compile(r"^\s*(-?\d+)\s+(-?\d+)\s*$")
_DT = re.compile(r"^\.DT\s+(\d+)$")
_CLASS = re.compile(r"^\.COMMENT\s+Class\s+\[(.+)\]$")
_LEXICON_ITEM = re.compile(r'"(.)"')
_WRITER_FILE = re.compile(r"^UJIpenchars-w(\d+)$")


class UJIFormatError(ValueError):
    """A UJI file that does not follow the format; names the file, the line and why."""

    def __init__(self, source: str, line: int, why: str) -> None:
        super().__init__(f"{source}:{line}: {why}")
        self.source = source
        self.line = line
        self.why = why


@dataclass(frozen=True, eq=False)
class Character:
    """One handwritten character as it is stored in the file.

    Attributes
    ----------
    writer : int
        Writer number 1..11, from the file name (``UJIpenchars-w07`` is writer 7), or 0 if the
        name does not say.
    session : int
        1 or 2: each writer wrote every character once per session, sessions in file order, so
        the first occurrence of a label in a file is session 1 and the second session 2.
    label : str
        The character, one of the 62 of the lexicon.
    class_name : str
        The recognition class (``"A"`` for both "a" and "A"; ``"O"`` also holds "0"), or "".
    strokes : tuple of array, each shape (n_points, 2)
        Pen-down point sequences in tablet units (int), x to the right, y downwards.
    source : str
        File the character came from.
    line : int
        Line number of its ``.SEGMENT`` line.
    """

    writer: int
    session: int
    label: str
    class_name: str
    strokes: tuple[np.ndarray, ...]
    source: str
    line: int

    @property
    def key(self) -> str:
        """Unique name, e.g. ``"w01-s2-a"``."""
        return f"w{self.writer:02d}-s{self.session}-{self.label}"


@dataclass(frozen=True, eq=False)
class Demo:
    """A single-stroke character as a demonstration for movement learning.

    Attributes
    ----------
    key : str
        ``"w01-s2-a"``: writer, session and label.
    label : str
        The character.
    writer, session : int
        As in :class:`Character`.
    t : array, shape (n_samples,)
        Sample times, seconds from 0, uniform at ``rate_hz``.
    y : array, shape (n_samples, 2)
        Pen position, metres; x to the right, y upwards (the tablet's y flipped), the bounding
        box's lower-left corner at the origin and its longer side :data:`CHARACTER_SIZE_M`.
    rate_hz : float
        Sampling rate used for ``t``.
    """

    key: str
    label: str
    writer: int
    session: int
    t: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    rate_hz: float


def parse_uji(lines: Iterable[str], source: str = "<string>") -> list[Character]:
    """Parse the text of one UJI Pen Characters file.

    Parameters
    ----------
    lines : iterable of str
        The file's lines (with or without line endings).
    source : str
        Name used in error messages and stored on every character; a name of the form
        ``UJIpenchars-wNN`` also gives the writer number.

    Returns
    -------
    list of Character
        In file order.

    Raises
    ------
    UJIFormatError
        On the first line that breaks the format: an unknown directive, a point outside a
        stroke, a stroke outside a character, an empty stroke, a ``.SEGMENT`` whose stroke
        indices do not follow on from the previous one or do not match the number of strokes
        that follow, a label missing from the ``.LEXICON``, a label written more than twice by
        one writer, or a file that ends inside a stroke or with no character at all.
    """
    match = _WRITER_FILE.match(Path(source).name)
    writer = int(match.group(1)) if match else 0
    lexicon: set[str] | None = None
    seen: Counter[str] = Counter()
    characters: list[Character] = []
    # the character being read: its header, strokes so far, and the open stroke
    current: dict | None = None
    stroke: list[tuple[int, int]] | None = None
    stroke_line = 0
    next_stroke = 0
    lineno = 0

    def fail(why: str, at: int | None = None) -> UJIFormatError:
        return UJIFormatError(source, lineno if at is None else at, why)

    def close_character() -> None:
        nonlocal current
        if current is None:
            return
        expected = current["last"] - current["first"] + 1
        got = len(current["strokes"])
        if got != expected:
            raise fail(
                f"character {current['label']!r} declares strokes "
                f"{current['first']}-{current['last']} ({expected}) but has {got}",
                current["line"],
            )
        characters.append(
            Character(
                writer=writer,
                session=current["session"],
                label=current["label"],
                class_name=current["class_name"],
                strokes=tuple(current["strokes"]),
                source=source,
                line=current["line"],
            )
        )
        current = None

    for lineno, raw in enumerate(lines, start=1):
        text = raw.rstrip("\r\n").rstrip()
        if not text.strip():
            continue
        if not text.startswith("."):
            point = _POINT.match(text)
            if point is None:
                raise fail(f"expected a point 'x y' (two integers), got {text.strip()!r}")
            if stroke is None:
                raise fail("point outside a stroke (no .PEN_DOWN before it)")
            stroke.append((int(point.group(1)), int(point.group(2))))
            continue
        directive = text.split(maxsplit=1)[0]
        if stroke is not None and directive != ".PEN_UP":
            raise fail(
                f"{directive} inside a stroke (the .PEN_DOWN of line {stroke_line} has no .PEN_UP)"
            )
        if directive == ".LEXICON":
            lexicon = set(_LEXICON_ITEM.findall(text))
            if not lexicon:
                raise fail(".LEXICON lists no labels")
        elif directive == ".COMMENT":
            cls = _CLASS.match(text)
            if cls and current is not None and not current["strokes"]:
                current["class_name"] = cls.group(1)
        elif directive in (".HIERARCHY", ".DT"):
            if directive == ".DT" and not _DT.match(text):
                raise fail(f"malformed .DT line {text!r} (expected '.DT <integer>')")
        elif directive == ".SEGMENT":
            close_character()
            seg = _SEGMENT.match(text)
            if seg is None:
                raise fail(
                    f"malformed .SEGMENT line {text!r} "
                    "(expected '.SEGMENT CHARACTER n[-m] ? \"c\"')"
                )
            first = int(seg.group(1))
            last = int(seg.group(2)) if seg.group(2) else first
            label = seg.group(3)
            if first != next_stroke or last < first:
                raise fail(
                    f"stroke indices {first}-{last} do not follow on from the previous "
                    f"character (expected to start at {next_stroke})"
                )
            if lexicon is not None and label not in lexicon:
                raise fail(f"label {label!r} is not in the .LEXICON")
            seen[label] += 1
            if seen[label] > 2:
                raise fail(
                    f"label {label!r} occurs {seen[label]} times (at most 2: one per session)"
                )
            next_stroke = last + 1
            current = {
                "label": label,
                "session": seen[label],
                "class_name": "",
                "first": first,
                "last": last,
                "strokes": [],
                "line": lineno,
            }
        elif directive == ".PEN_DOWN":
            if current is None:
                raise fail(".PEN_DOWN before any .SEGMENT")
            stroke, stroke_line = [], lineno
        elif directive == ".PEN_UP":
            if stroke is None or current is None:
                raise fail(".PEN_UP without a .PEN_DOWN")
            if not stroke:
                raise fail(f"empty stroke (the .PEN_DOWN of line {stroke_line} has no points)")
            current["strokes"].append(np.asarray(stroke, dtype=np.int64).reshape(-1, 2))
            stroke = None
        else:
            raise fail(f"unknown directive {directive!r}")
    if stroke is not None:
        raise fail(f"file ends inside the stroke opened by .PEN_DOWN at line {stroke_line}")
    close_character()
    if not characters:
        raise fail("no .SEGMENT CHARACTER found")
    return characters


def read_uji_file(path: str | os.PathLike) -> list[Character]:
    """Parse one UJI file from disk (see :func:`parse_uji`)."""
    path = Path(path)
    with path.open(encoding="ascii", errors="strict") as fh:
        try:
            return parse_uji(fh, source=str(path))
        except UnicodeDecodeError as exc:
            raise UJIFormatError(str(path), 0, f"not ASCII text ({exc.reason})") from exc


def default_data_dir() -> Path:
    """``$APPRENTICE_UJI_DIR`` if set, else the project's ``data/uji/v1``."""
    env = os.environ.get("APPRENTICE_UJI_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "data" / "uji" / "v1"


def load_uji(data_dir: str | os.PathLike | None = None) -> list[Character]:
    """Load every character of the eleven writer files.

    Parameters
    ----------
    data_dir : path, optional
        Directory holding ``UJIpenchars-w01`` ... ``UJIpenchars-w11``
        (default :func:`default_data_dir`).

    Returns
    -------
    list of Character
        1364 characters for the complete version 1, ordered by writer then file order.

    Raises
    ------
    FileNotFoundError
        If the directory holds no writer file.
    UJIFormatError
        If a file is damaged.
    """
    data_dir = Path(data_dir) if data_dir is not None else default_data_dir()
    files = sorted(p for p in data_dir.glob("UJIpenchars-w*") if _WRITER_FILE.match(p.name))
    if not files:
        raise FileNotFoundError(f"no UJIpenchars-wNN files in {data_dir}")
    return [c for f in files for c in read_uji_file(f)]


def to_demo(
    points: np.ndarray,
    rate_hz: float = DEFAULT_RATE_HZ,
    size: float = CHARACTER_SIZE_M,
) -> tuple[np.ndarray, np.ndarray]:
    """Scale one stroke to fit in a ``size`` x ``size`` square and give it sample times.

    Parameters
    ----------
    points : array, shape (n_points, 2)
        Tablet coordinates, y downwards.
    rate_hz : float
        Sampling rate, Hz (> 0).
    size : float
        Side of the square, metres (> 0).

    Returns
    -------
    t : array, shape (n_points,)
        ``arange(n_points) / rate_hz``.
    y : array, shape (n_points, 2)
        Metres, y upwards, bounding box from the origin, longer side ``size``, aspect kept.

    Raises
    ------
    ValueError
        If ``rate_hz`` or ``size`` is not positive, or the stroke has fewer than 3 points or
        does not move.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
    if not size > 0:
        raise ValueError(f"size must be > 0, got {size!r}")
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3:
        raise ValueError(f"points must have shape (n >= 3, 2), got {xy.shape}")
    xy = xy * np.array([1.0, -1.0])  # tablet y grows downwards
    lo = xy.min(axis=0)
    extent = float((xy.max(axis=0) - lo).max())
    if extent == 0:
        raise ValueError("points do not move: a stroke of one repeated point")
    y = (xy - lo) * (size / extent)
    t = np.arange(len(y)) / float(rate_hz)
    return t, y


def single_stroke_demos(
    characters: Sequence[Character] | None = None,
    rate_hz: float = DEFAULT_RATE_HZ,
    size: float = CHARACTER_SIZE_M,
) -> list[Demo]:
    """The single-stroke characters as demonstrations, as in the paper.

    Parameters
    ----------
    characters : sequence of Character, optional
        Default: :func:`load_uji` of the project's data (925 single-stroke characters).
    rate_hz : float
        Sampling rate for the time stamps, Hz.
    size : float
        Side of the square each character is scaled to fit in, metres.

    Returns
    -------
    list of Demo
        In the order of ``characters``.
    """
    if characters is None:
        characters = load_uji()
    demos = []
    for c in characters:
        if len(c.strokes) != 1:
            continue
        t, y = to_demo(c.strokes[0], rate_hz=rate_hz, size=size)
        demos.append(
            Demo(
                key=c.key,
                label=c.label,
                writer=c.writer,
                session=c.session,
                t=t,
                y=y,
                rate_hz=float(rate_hz),
            )
        )
    return demos
