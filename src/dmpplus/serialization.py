"""Saving and loading fitted models as versioned JSON, checked field by field.

The file is one JSON object::

    {"format": "dmpplus-model", "version": 2, "kind": "DMPPlus",
     "params": {...constructor arguments...}, "fitted": {...attributes, arrays as lists...}}

:func:`save` writes to a temporary file beside the target and renames it into place, so a
crash never leaves a half-written file where a good one was; the file gets the permissions the
user's umask gives new files. :func:`load` checks every field against the schema of its kind
before building anything: the constructor arguments as :meth:`fit` checks them, every fitted
array's shape, finiteness and range (widths and radii > 0, centres strictly ordered the way
the layout orders them, the phase's period > 0 and start in (0, 1], a sample count that is a
whole number no larger than :data:`MAX_SAMPLES`), and refuses a field it does not know. Each
refusal is one :class:`ValueError` naming the file and the field, e.g.
``model.json: fitted.widths_[3] is -0.5, must be > 0``.

**Versions.** Version 2 changed one field: a :class:`ClassicDMP` stores ``amplitude_``, the
constant that scales its learned term (Hoffmann et al.'s fix of the ``g - y0`` scaling),
where version 1 stored ``amplitude_scaled_``, per dimension whether the learned term was
scaled by ``g - y0`` (else by 1). A version-1 file is read by :func:`_migrate_classic_v1`,
which gives the same forcing for the file's own start and goal; every other kind's fields are
the same in both versions.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._base import MovementPrimitive
from .classic import ClassicDMP
from .dmp_plus import DMPPlus
from .orientation import CartesianDMPPlus, QuaternionDMPPlus, _ChartPrimitive

__all__ = ["FORMAT", "MAX_SAMPLES", "VERSION", "from_dict", "load", "save", "to_dict"]

FORMAT = "dmpplus-model"
VERSION = 2
#: Versions :func:`load` reads (older ones are migrated, see the module notes).
READABLE = (1, 2)

#: Largest ``n_samples_`` a file may ask for (2.8 hours at 1 kHz): the default reproduction
#: allocates arrays of that length.
MAX_SAMPLES = 10**7
#: Largest number of dimensions a file may declare.
MAX_DIMS = 10_000


class _Invalid(ValueError):
    """A field that does not match its schema; ``str`` is the reason after the field's name."""


# -- checks of one field ------------------------------------------------------------------


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _Invalid(f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise _Invalid(f"must be finite, got {value!r}")
    return float(value)


def _positive(value: Any) -> float:
    v = _number(value)
    if v <= 0:
        raise _Invalid(f"must be > 0, got {value!r}")
    return v


def _phase_start(value: Any) -> float:
    v = _number(value)
    if not 0.0 < v <= 1.0:
        raise _Invalid(f"must lie in (0, 1], got {value!r}")
    return v


def _count(lo: int, hi: int) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Invalid(f"must be a whole number, got {value!r}")
        if not lo <= value <= hi:
            raise _Invalid(f"must lie in [{lo}, {hi}], got {value}")
        return value

    return check


def _array(value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (None: any length)."""
    if not isinstance(value, list):
        raise _Invalid(f"must be a list of numbers, got {type(value).__name__}")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _Invalid("is not a numeric array") from None
    if a.dtype == object or a.ndim != len(shape):
        raise _Invalid(f"must be a {len(shape)}-d array, got {a.ndim}-d")
    if any(want is not None and got != want for got, want in zip(a.shape, shape, strict=True)):
        want = str(tuple("n" if s is None else s for s in shape)).replace("'", "")
        raise _Invalid(f"must have shape {want}, got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        where = ", ".join(map(str, bad[0]))
        raise _Invalid(f"[{where}] is {a[tuple(bad[0])]}, must be finite")
    return a


def _all_positive(a: np.ndarray) -> np.ndarray:
    bad = np.flatnonzero(a <= 0)
    if bad.size:
        raise _Invalid(f"[{bad[0]}] is {a[bad[0]]:g}, must be > 0")
    return a


def _ordered(a: np.ndarray, decreasing: bool) -> np.ndarray:
    if a.shape[0] < 2:
        raise _Invalid(f"must hold at least 2 kernel centres, got {a.shape[0]}")
    steps = -np.diff(a) if decreasing else np.diff(a)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0])
        way = "decreasing" if decreasing else "increasing"
        raise _Invalid(f"must be strictly {way}: [{i}] is {a[i]:g}, [{i + 1}] is {a[i + 1]:g}")
    return a


def _indices(a: np.ndarray, n: int) -> np.ndarray:
    if not np.array_equal(a, np.round(a)) or (a.size and (a.min() < 0 or a.max() >= n)):
        raise _Invalid(f"must hold kernel indices in [0, {n}), got {a.tolist()}")
    return a.astype(int)


def _unit_quaternion(a: np.ndarray) -> np.ndarray:
    if abs(float(np.linalg.norm(a)) - 1.0) > 1e-9:
        raise _Invalid(f"must be a unit quaternion, has norm {np.linalg.norm(a):.6g}")
    return a


# -- the schemas --------------------------------------------------------------------------

#: kind -> class
_KINDS: dict[str, type] = {
    "DMPPlus": DMPPlus,
    "ClassicDMP": ClassicDMP,
    "QuaternionDMPPlus": QuaternionDMPPlus,
    "CartesianDMPPlus": CartesianDMPPlus,
}
_SCALARS: dict[str, Callable[[Any], Any]] = {
    "dt_": _positive,
    "n_samples_": _count(2, MAX_SAMPLES),
    "n_dims_": _count(1, MAX_DIMS),
    "phase_period_": _positive,
    "phase_start_": _phase_start,
}
_PRIMITIVE_FIELDS = {
    "DMPPlus": (
        "dt_",
        "n_samples_",
        "n_dims_",
        "phase_period_",
        "phase_start_",
        "centers_",
        "widths_",
        "radii_",
        "weights_",
        "biases_",
        "y0_",
        "goal_",
        "yd0_",
    ),
    "ClassicDMP": (
        "dt_",
        "n_samples_",
        "n_dims_",
        "centers_",
        "widths_",
        "weights_",
        "amplitude_",
        "y0_",
        "goal_",
        "yd0_",
    ),
}
#: Attributes that only some fitted models carry (set by selection or surgery).
_OPTIONAL = ("mse_", "relearned_kernels_", "new_kernels_")


def _primitive_fields(model: MovementPrimitive, kind: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in (*_PRIMITIVE_FIELDS[kind], *_OPTIONAL):
        if name not in model.__dict__:
            continue
        value = getattr(model, name)
        out[name] = np.asarray(value).tolist() if isinstance(value, np.ndarray) else value
    return out


def to_dict(model: MovementPrimitive | _ChartPrimitive) -> dict[str, Any]:
    """The JSON-ready description of a fitted model."""
    kind = type(model).__name__
    if kind not in _KINDS:
        raise TypeError(f"cannot serialise a {kind}; known kinds: {sorted(_KINDS)}")
    if isinstance(model, _ChartPrimitive):
        fitted: dict[str, Any] = {
            "start_quaternion_": model.start_quaternion_.tolist(),
            "goal_quaternion_": model.goal_quaternion_.tolist(),
            "dmp_": to_dict(model.dmp_),
        }
    else:
        model._check_fitted()
        fitted = _primitive_fields(model, kind)
    return {
        "format": FORMAT,
        "version": VERSION,
        "kind": kind,
        "params": model.get_params(),
        "fitted": fitted,
    }


def from_dict(data: Any, source: str = "model") -> MovementPrimitive | _ChartPrimitive:
    """Rebuild a fitted model from :func:`to_dict`'s output, checking every field.

    ``source`` names the file in error messages.

    Raises
    ------
    ValueError
        Naming the first field that does not match the schema, and why.
    """
    try:
        model: MovementPrimitive | _ChartPrimitive = _build(data, "")
        return model
    except _Invalid as exc:
        raise ValueError(f"{source}: {exc}") from None


def _build(data: Any, prefix: str) -> Any:
    if not isinstance(data, dict):
        raise _Invalid(f"{prefix or 'the file'} must be a JSON object, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise _Invalid(f"not a dmpplus model file ({prefix}format={data.get('format')!r})")
    version = data.get("version")
    if isinstance(version, bool) or version not in READABLE:
        raise _Invalid(
            f"unsupported version {version!r}; this dmpplus reads versions "
            + " and ".join(map(str, READABLE))
        )
    kind = data.get("kind")
    if kind not in _KINDS:
        raise _Invalid(f"unknown model kind {prefix}kind={kind!r}; known: {sorted(_KINDS)}")
    extra = sorted(set(data) - {"format", "version", "kind", "params", "fitted"})
    if extra:
        raise _Invalid(f"unknown field {prefix}{extra[0]}")
    params, fitted = data.get("params"), data.get("fitted")
    for name, value in (("params", params), ("fitted", fitted)):
        if not isinstance(value, dict):
            raise _Invalid(f"{prefix}{name} must be a JSON object, got {type(value).__name__}")
    assert isinstance(params, dict) and isinstance(fitted, dict)  # for the type checker
    model = _with_params(_KINDS[kind], params, f"{prefix}params")
    if isinstance(model, _ChartPrimitive):
        return _fill_chart(model, fitted, f"{prefix}fitted.")
    if kind == "ClassicDMP" and version == 1:
        fitted = _migrate_classic_v1(fitted, model, f"{prefix}fitted.")
    return _fill_primitive(model, kind, fitted, f"{prefix}fitted.")


def _migrate_classic_v1(fitted: dict[str, Any], model: Any, where: str) -> dict[str, Any]:
    """A version-1 :class:`ClassicDMP`'s fields in version 2, with the same forcing.

    Version 1's forcing was ``f = (sum psi w / sum psi) x a`` with ``a = g - y0`` where
    ``amplitude_scaled_`` is true and 1 elsewhere (``g``, ``y0`` the file's goal and start).
    Version 2's is ``f = (sum psi w' / sum psi) x A - alpha_z beta_z (g - y0) x``. A constant
    added to every weight adds that constant to the normalised mixture, so

    .. math:: A = |a|, \\qquad w' = \\frac{w a + \\alpha_z \\beta_z (g - y_0)}{A}

    gives the same forcing for the file's own start and goal; a new goal then moves the
    movement as version 2 does (not rescaling it). The file does not record the extent that
    version 2 would store as ``A``; ``|g - y0|`` (or 1) stands for it, which changes nothing
    the model reproduces.
    """
    fitted = dict(fitted)
    scaled = _field(fitted, "amplitude_scaled_", where, _booleans)
    y0 = _field(fitted, "y0_", where, lambda v: _array(v, (scaled.shape[0],)))
    goal = _field(fitted, "goal_", where, lambda v: _array(v, (scaled.shape[0],)))
    weights = _field(fitted, "weights_", where, lambda v: _array(v, (None, scaled.shape[0])))
    a = np.where(scaled, goal - y0, 1.0)
    amplitude = np.where(np.abs(a) > 0, np.abs(a), 1.0)
    gains = model.gains
    shift = gains.alpha_z * gains.beta_z * (goal - y0)
    del fitted["amplitude_scaled_"]
    fitted["amplitude_"] = amplitude.tolist()
    fitted["weights_"] = ((weights * a + shift) / amplitude).tolist()
    return fitted


def _booleans(value: Any) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(v, bool) for v in value) or not value:
        raise _Invalid(f"must be a non-empty list of true/false, got {value!r}")
    return np.array(value, dtype=bool)


def _with_params(cls: type, params: dict[str, Any], where: str) -> Any:
    """An instance of ``cls`` from ``params``, checked as ``fit`` checks them."""
    try:
        model = cls(**params)
    except TypeError as exc:
        raise _Invalid(f"{where}: {exc}") from None
    check = getattr(model, "_check_params", None) or DMPPlus(**model.get_params())._check_params
    try:
        check()
    except (TypeError, ValueError) as exc:
        raise _Invalid(f"{where}: {exc}") from None
    return model


def _field(fitted: dict[str, Any], name: str, where: str, check: Callable[[Any], Any]) -> Any:
    if name not in fitted:
        raise _Invalid(f"incomplete model, missing {where}{name}")
    try:
        return check(fitted[name])
    except _Invalid as exc:
        sep = "" if str(exc).startswith("[") else " "
        raise _Invalid(f"{where}{name}{sep}{exc}") from None


def _fill_primitive(
    model: MovementPrimitive, kind: str, fitted: dict[str, Any], where: str
) -> MovementPrimitive:
    names = _PRIMITIVE_FIELDS[kind]
    unknown = sorted(set(fitted) - set(names) - set(_OPTIONAL))
    if unknown:
        raise _Invalid(f"unknown field {where}{unknown[0]}")
    for name in names:
        if name in _SCALARS:
            setattr(model, name, _field(fitted, name, where, _SCALARS[name]))
    decreasing = kind == "ClassicDMP" or getattr(model, "decay", "linear") == "exponential"
    centers = _field(fitted, "centers_", where, lambda v: _ordered(_array(v, (None,)), decreasing))
    n, d = centers.shape[0], model.n_dims_
    model.centers_ = centers  # type: ignore[attr-defined]  # DMPPlus and ClassicDMP have it
    shapes: dict[str, tuple[int, ...]] = {"widths_": (n,), "radii_": (n,), "amplitude_": (d,)}
    shapes.update({"weights_": (n, d), "biases_": (n, d), "y0_": (d,), "goal_": (d,), "yd0_": (d,)})
    for name in names:
        if name in shapes:
            positive = name in ("widths_", "radii_", "amplitude_")

            def check(v: Any, shape: tuple[int, ...] = shapes[name], pos: bool = positive) -> Any:
                a = _array(v, shape)
                return _all_positive(a) if pos else a

            setattr(model, name, _field(fitted, name, where, check))
    if "mse_" in fitted:
        model.mse_ = _field(fitted, "mse_", where, _nonnegative)
    for name in ("relearned_kernels_", "new_kernels_"):
        if name in fitted:
            value = _field(fitted, name, where, lambda v: _indices(_array(v, (None,)), n))
            setattr(model, name, value)
    return model


def _nonnegative(value: Any) -> float:
    v = _number(value)
    if v < 0:
        raise _Invalid(f"must be >= 0, got {value!r}")
    return v


def _fill_chart(model: _ChartPrimitive, fitted: dict[str, Any], where: str) -> _ChartPrimitive:
    names = ("start_quaternion_", "goal_quaternion_", "dmp_")
    unknown = sorted(set(fitted) - set(names))
    if unknown:
        raise _Invalid(f"unknown field {where}{unknown[0]}")
    for name in names[:2]:
        value = _field(fitted, name, where, lambda v: _unit_quaternion(_array(v, (4,))))
        setattr(model, name, value)
    inner = _field(fitted, "dmp_", where, lambda v: _build(v, f"{where}dmp_."))
    want = model.n_position + 3
    if not isinstance(inner, DMPPlus) or inner.decay != "linear" or inner.n_dims_ != want:
        raise _Invalid(
            f"{where}dmp_ must be a linear-decay DMPPlus of {want} dimensions for a "
            f"{type(model).__name__}"
        )
    model.dmp_ = inner
    return model


# -- files --------------------------------------------------------------------------------


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def save(model: MovementPrimitive | _ChartPrimitive, path: str | os.PathLike[str]) -> None:
    """Write ``model`` to ``path`` as JSON, atomically (temporary file, then rename).

    The file gets the permissions of any new file of the user (``0o666`` less the umask).
    """
    path = Path(path)
    text = json.dumps(to_dict(model), indent=1)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path: str | os.PathLike[str]) -> MovementPrimitive | _ChartPrimitive:
    """Read a model written by :func:`save`, checking every field (see the module notes).

    Raises
    ------
    ValueError
        If the file is not valid JSON, not a dmpplus model, of another version, or any field
        does not match its schema; the message names the file and the field.

    Examples
    --------
    >>> import json, pathlib, tempfile, numpy as np, dmpplus
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "m.json"
    >>> t = np.linspace(0, 1, 51)
    >>> dmpplus.DMPPlus(5).fit(t, t**2).save(path)
    >>> data = json.loads(path.read_text())
    >>> data["fitted"]["widths_"][2] = -0.5  # a hand edit
    >>> _ = path.write_text(json.dumps(data))
    >>> dmpplus.load(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ValueError: .../m.json: fitted.widths_[2] is -0.5, must be > 0
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}: damaged model file, not valid JSON (line {exc.lineno}, column {exc.colno})"
        ) from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a model file, not UTF-8 text ({exc.reason})") from None
    return from_dict(data, source=str(path))
