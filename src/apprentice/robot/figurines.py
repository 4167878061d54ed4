"""The two figurines of the gluing task: outlines in millimetres on the workpiece plane.

Both figurines share the same body and differ only in the head: ``figurine_one`` is a bear (a
round head with two small round ears), ``figurine_two`` a rabbit (the same head with two long
ears). The rabbit's ear height is solved for (by root finding, so the result is deterministic) so
that its head segment is exactly :data:`HEAD_LENGTH_RATIO` times as long as the bear's: traced at
the same speed, it takes twice as long.

Geometry (workpiece frame, mm; the figurine stands upright along +y, centred on the origin):

* **body**: the ellipse :math:`x = 60 \\cos\\theta,\\; y = -60 + 70 \\sin\\theta`, from the bottom
  (:math:`\\theta = -90°`) up to the neck on either side, where the body is 56 mm wide;
* **head**: the circle of radius 45 mm through both neck points, from the right neck point over
  the top to the left one, with ears as smooth radial bumps
  :math:`r(\\varphi) = R + h \\cos^2(\\tfrac{\\pi}{2} (\\varphi - \\varphi_e)/w)` for
  :math:`|\\varphi - \\varphi_e| < w` at :math:`\\varphi_e = 90° \\pm 38°`
  (bear: :math:`h = 12` mm, :math:`w = 14°`; rabbit: :math:`w = 9°`, :math:`h` solved).

The outline is one closed path, traced counter-clockwise from the bottom centre: three named
segments, in order, ``body_right`` (bottom to right neck), ``head`` (right neck over the top to
left neck) and ``body_left`` (left neck back to the bottom). The parts that a task can name map on
them (:data:`PARTS`): ``outline`` is all three, ``head`` the head, ``body`` both body segments.
The nozzle tip follows the outline at :data:`GLUE_HEIGHT_MM` above the workpiece surface.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "FIGURINES",
    "GLUE_HEIGHT_MM",
    "HEAD_LENGTH_RATIO",
    "PARTS",
    "Figurine",
    "Segment",
    "describe",
    "figurine",
]

#: How much longer the rabbit's head segment is than the bear's.
HEAD_LENGTH_RATIO = 2.0
#: Nozzle tip above the workpiece surface while gluing, mm.
GLUE_HEIGHT_MM = 3.0
#: Part name -> the segments it is made of, in tracing order.
PARTS: dict[str, tuple[str, ...]] = {
    "outline": ("body_right", "head", "body_left"),
    "head": ("head",),
    "body": ("body_right", "body_left"),
}
#: Figurine name -> (description, ear half-width in degrees); the bear's ears are 12 mm high.
FIGURINES: dict[str, tuple[str, float]] = {
    "figurine_one": ("bear: round head with two small round ears", 14.0),
    "figurine_two": ("rabbit: the same head with two long ears", 9.0),
}

_BODY_CENTRE_Y, _BODY_A, _BODY_B = -60.0, 60.0, 70.0
_NECK_HALF_WIDTH = 28.0
_HEAD_R = 45.0
_EAR_OFFSET = np.deg2rad(38.0)
_BEAR_EAR_HEIGHT = 12.0
_SPACING_MM = 0.5  # sample spacing of the outline
_DENSE = 4000  # samples per segment before resampling


@dataclass(frozen=True)
class Segment:
    """A named stretch of a figurine outline.

    Attributes
    ----------
    name : str
        ``"body_right"``, ``"head"`` or ``"body_left"``.
    start, stop : int
        Index range of its samples in :attr:`Figurine.points` (``stop`` inclusive: neighbouring
        segments share their junction sample).
    s_start, s_stop : float
        Arc length along the outline at the two ends, mm.
    """

    name: str
    start: int
    stop: int
    s_start: float
    s_stop: float

    @property
    def length(self) -> float:
        """Arc length of the segment, mm."""
        return self.s_stop - self.s_start


@dataclass(frozen=True, eq=False)
class Figurine:
    """One figurine outline, sampled every 0.5 mm of arc length.

    Attributes
    ----------
    name : str
        ``"figurine_one"`` or ``"figurine_two"``.
    description : str
        What it looks like.
    points : array, shape (n_points, 2)
        The closed outline in the workpiece plane, mm (first point == last point).
    arc_length : array, shape (n_points,)
        Arc length at each point, mm.
    segments : tuple of Segment
        The named segments, in tracing order.
    parts : mapping of str to tuple of str
        Part name -> the segments it is made of, in tracing order (:data:`PARTS` for the
        shipped figurines).
    """

    name: str
    description: str
    points: np.ndarray
    arc_length: np.ndarray
    segments: tuple[Segment, ...]
    parts: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: dict(PARTS))

    @classmethod
    def from_description(cls, name: str, description: Mapping) -> Figurine:
        """A workpiece's outline from its description (what the knowledge base stores).

        Parameters
        ----------
        name : str
        description : mapping
            ``{"segments": [{"name": str, "points": [[x, y], ...]}, ...], "parts": {part:
            [segment, ...]}}``: the segments of one closed path in tracing order, mm in the
            workpiece plane, each starting where the one before ends (within 1 mm) and the last
            ending where the first starts; ``parts`` names the parts (``"outline"``, all the
            segments, is added if missing). Resampled every 0.5 mm like the shipped figurines.

        Raises
        ------
        ValueError
            If the description is not of that form, the path is not closed, or a part names an
            unknown segment.
        """
        try:
            pieces = [
                (str(seg["name"]), np.asarray(seg["points"], float))
                for seg in description["segments"]
            ]
            parts = {
                str(k): tuple(str(x) for x in v) for k, v in description.get("parts", {}).items()
            }
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(
                f"{name}: an outline description needs 'segments' of 'name' and 'points' ({exc})"
            ) from None
        if not pieces or any(p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 for _, p in pieces):
            raise ValueError(f"{name}: every segment needs at least two points [x, y]")
        if not np.all([np.isfinite(p).all() for _, p in pieces]):
            raise ValueError(f"{name}: the outline has a point that is not a finite number")
        ends = [p[-1] for _, p in pieces]
        starts = [p[0] for _, p in pieces[1:]] + [pieces[0][1][0]]
        for (seg_name, _), end, start in zip(pieces, ends, starts, strict=True):
            if np.linalg.norm(end - start) > 1.0:
                raise ValueError(
                    f"{name}: segment {seg_name!r} does not end where the next one starts "
                    "(the path must be closed)"
                )
        names = [n for n, _ in pieces]
        parts.setdefault("outline", tuple(names))
        for part, segs in parts.items():
            unknown = sorted(set(segs) - set(names))
            if unknown or not segs:
                raise ValueError(
                    f"{name}: part {part!r} names unknown segments {unknown}; segments: {names}"
                )
        return _assemble(name, str(description.get("description", name)), pieces, parts)

    def part_lengths(self) -> dict[str, float]:
        """Part name -> length of its gluing path, mm."""
        return {p: sum(self.segment(s).length for s in segs) for p, segs in self.parts.items()}

    @property
    def length(self) -> float:
        """Total outline length, mm."""
        return float(self.arc_length[-1])

    def segment(self, name: str) -> Segment:
        """The segment called ``name``.

        Raises
        ------
        KeyError
            If there is no such segment (the message lists the known ones).
        """
        for seg in self.segments:
            if seg.name == name:
                return seg
        raise KeyError(
            f"{self.name} has no segment {name!r}; known: {[s.name for s in self.segments]}"
        )

    def part(self, name: str) -> list[np.ndarray]:
        """The polylines (mm, shape (n, 2) each) that make up a part, in tracing order.

        Contiguous segments are merged, so ``"outline"`` is one polyline and ``"body"`` two.

        Raises
        ------
        KeyError
            If ``name`` is not one of :attr:`parts`.
        """
        if name not in self.parts:
            raise KeyError(f"unknown part {name!r}; known parts: {sorted(self.parts)}")
        pieces: list[list[int]] = []
        for seg_name in self.parts[name]:
            seg = self.segment(seg_name)
            if pieces and pieces[-1][1] == seg.start:
                pieces[-1][1] = seg.stop
            else:
                pieces.append([seg.start, seg.stop])
        return [self.points[a : b + 1] for a, b in pieces]

    def path_3d(self, name: str = "outline") -> np.ndarray:
        """The (single-piece) part as nozzle tip positions, mm, shape (n, 3) at the glue height.

        Raises
        ------
        ValueError
            If the part is not one contiguous piece (``"body"``).
        """
        pieces = self.part(name)
        if len(pieces) != 1:
            raise ValueError(f"part {name!r} of {self.name} is {len(pieces)} pieces, not one path")
        xy = pieces[0]
        return np.column_stack([xy, np.full(len(xy), GLUE_HEIGHT_MM)])


def _ellipse(theta: np.ndarray) -> np.ndarray:
    return np.column_stack([_BODY_A * np.cos(theta), _BODY_CENTRE_Y + _BODY_B * np.sin(theta)])


def _neck() -> tuple[float, np.ndarray, float]:
    """Body angle at the right neck point, the head centre and the head angle at that point."""
    theta_neck = float(np.arccos(_NECK_HALF_WIDTH / _BODY_A))
    neck = _ellipse(np.array([theta_neck]))[0]
    centre = np.array([0.0, neck[1] + np.sqrt(_HEAD_R**2 - _NECK_HALF_WIDTH**2)])
    phi_neck = float(np.arctan2(neck[1] - centre[1], neck[0] - centre[0]))
    return theta_neck, centre, phi_neck


def _head(height: float, half_width_deg: float) -> np.ndarray:
    _, centre, phi_neck = _neck()
    phi = np.linspace(phi_neck, np.pi - phi_neck, _DENSE)
    w = np.deg2rad(half_width_deg)
    r = np.full_like(phi, _HEAD_R)
    for phi_e in (np.pi / 2 - _EAR_OFFSET, np.pi / 2 + _EAR_OFFSET):
        x = (phi - phi_e) / w
        inside = np.abs(x) < 1
        r[inside] += height * np.cos(np.pi / 2 * x[inside]) ** 2
    return centre + np.column_stack([r * np.cos(phi), r * np.sin(phi)])


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _resample(points: np.ndarray, spacing: float) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    n = max(int(np.ceil(s[-1] / spacing)), 1) + 1
    s_new = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(s_new, s, points[:, j]) for j in range(2)])


@cache
def figurine(name: str) -> Figurine:
    """Build a figurine outline (deterministic; cached).

    Parameters
    ----------
    name : {"figurine_one", "figurine_two"}

    Raises
    ------
    KeyError
        If ``name`` is not a known figurine.
    """
    if name not in FIGURINES:
        raise KeyError(f"unknown figurine {name!r}; known: {sorted(FIGURINES)}")
    description, half_width = FIGURINES[name]
    theta_neck, _, _ = _neck()
    if name == "figurine_one":
        height = _BEAR_EAR_HEIGHT
    else:
        bear_len = _length(_head(_BEAR_EAR_HEIGHT, FIGURINES["figurine_one"][1]))
        height = brentq(
            lambda h: _length(_head(h, half_width)) - HEAD_LENGTH_RATIO * bear_len, 0.0, 300.0
        )
    pieces = {
        "body_right": _ellipse(np.linspace(-np.pi / 2, theta_neck, _DENSE)),
        "head": _head(height, half_width),
        "body_left": _ellipse(np.linspace(np.pi - theta_neck, 1.5 * np.pi, _DENSE)),
    }
    return _assemble(name, description, [(n, pieces[n]) for n in PARTS["outline"]], dict(PARTS))


def _assemble(
    name: str,
    description: str,
    pieces: list[tuple[str, np.ndarray]],
    parts: Mapping[str, tuple[str, ...]],
) -> Figurine:
    """Resample the segments every 0.5 mm and join them into one outline."""
    chunks: list[np.ndarray] = []
    bounds: list[tuple[str, int, int]] = []
    n = 0
    for seg_name, seg_dense in pieces:
        seg_points = _resample(seg_dense, _SPACING_MM)
        if chunks:  # the junction sample belongs to both neighbouring segments
            seg_points = seg_points[1:]
            bounds.append((seg_name, n - 1, n - 1 + len(seg_points)))
        else:
            bounds.append((seg_name, 0, len(seg_points) - 1))
        chunks.append(seg_points)
        n += len(seg_points)
    all_points = np.vstack(chunks)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(all_points, axis=0), axis=1))])
    segments = tuple(Segment(nm, a, b, float(arc[a]), float(arc[b])) for nm, a, b in bounds)
    all_points.setflags(write=False)
    arc.setflags(write=False)
    return Figurine(name, description, all_points, arc, segments, dict(parts))


def describe(shape: Figurine) -> dict:
    """The outline description of ``shape`` (the inverse of :meth:`Figurine.from_description`,
    up to resampling): what to store in the knowledge base for a workpiece."""
    return {
        "description": shape.description,
        "segments": [
            {
                "name": seg.name,
                "points": np.round(shape.points[seg.start : seg.stop + 1], 3).tolist(),
            }
            for seg in shape.segments
        ],
        "parts": {p: list(segs) for p, segs in shape.parts.items()},
    }
