"""Saving and loading fitted models as versioned JSON.

The file is one JSON object::

    {"format": "dmpplus-model", "version": 1, "kind": "DMPPlus",
     "params": {...constructor arguments...}, "fitted": {...attributes, arrays as lists...}}

:func:`save` writes to a temporary file beside the target and renames it into place, so a
crash never leaves a half-written file where a good one was. :func:`load` refuses another
format, another version, an unknown kind, or a damaged or incomplete file, saying which.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ._base import MovementPrimitive
from .classic import ClassicDMP
from .dmp_plus import DMPPlus

FORMAT = "dmpplus-model"
VERSION = 1

#: For each kind: its class, its fitted arrays (name -> number of dimensions) and scalars.
_SCHEMA = {
    "DMPPlus": (
        DMPPlus,
        {
            "centers_": 1,
            "widths_": 1,
            "radii_": 1,
            "weights_": 2,
            "biases_": 2,
            "y0_": 1,
            "goal_": 1,
            "yd0_": 1,
        },
        ("phase_period_", "phase_start_", "dt_", "n_samples_", "n_dims_"),
    ),
    "ClassicDMP": (
        ClassicDMP,
        {
            "centers_": 1,
            "widths_": 1,
            "weights_": 2,
            "amplitude_scaled_": 1,
            "y0_": 1,
            "goal_": 1,
            "yd0_": 1,
        },
        ("dt_", "n_samples_", "n_dims_"),
    ),
}


def to_dict(model: MovementPrimitive) -> dict:
    """The JSON-ready description of a fitted model."""
    kind = type(model).__name__
    if kind not in _SCHEMA:
        raise TypeError(f"cannot serialise a {kind}; known kinds: {sorted(_SCHEMA)}")
    model._check_fitted()
    _, arrays, scalars = _SCHEMA[kind]
    fitted = {name: np.asarray(getattr(model, name)).tolist() for name in arrays}
    fitted.update({name: getattr(model, name) for name in scalars})
    for name, value in _optional(model).items():
        fitted[name] = value
    return {
        "format": FORMAT,
        "version": VERSION,
        "kind": kind,
        "params": model.get_params(),
        "fitted": fitted,
    }


def from_dict(data: dict, source: str = "model") -> MovementPrimitive:
    """Rebuild a fitted model from :func:`to_dict`'s output; ``source`` names it in errors."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a JSON object, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise ValueError(f"{source}: not a dmpplus model file (format={data.get('format')!r})")
    if data.get("version") != VERSION:
        raise ValueError(
            f"{source}: unsupported version {data.get('version')!r}; this dmpplus reads "
            f"version {VERSION}"
        )
    kind = data.get("kind")
    if kind not in _SCHEMA:
        raise ValueError(f"{source}: unknown model kind {kind!r}; known: {sorted(_SCHEMA)}")
    cls, arrays, scalars = _SCHEMA[kind]
    params, fitted = data.get("params"), data.get("fitted")
    if not isinstance(params, dict) or not isinstance(fitted, dict):
        raise ValueError(f"{source}: 'params' and 'fitted' must both be JSON objects")
    try:
        model = cls(**params)
    except TypeError as exc:
        raise ValueError(f"{source}: bad params: {exc}") from None
    missing = [n for n in (*arrays, *scalars) if n not in fitted]
    if missing:
        raise ValueError(f"{source}: incomplete model, missing {missing}")
    for name, ndim in arrays.items():
        dtype = bool if name == "amplitude_scaled_" else float
        try:
            value = np.asarray(fitted[name], dtype=dtype)
        except (TypeError, ValueError):
            raise ValueError(f"{source}: {name} is not a numeric array") from None
        if value.ndim != ndim or (dtype is float and not np.all(np.isfinite(value))):
            raise ValueError(f"{source}: {name} must be a finite {ndim}-d array")
        setattr(model, name, value)
    for name in scalars:
        value = fitted[name]
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ValueError(f"{source}: {name} must be a number, got {value!r}")
        setattr(model, name, value)
    for name in ("relearned_kernels_", "new_kernels_"):
        if name in fitted:
            setattr(model, name, np.asarray(fitted[name], dtype=int))
    if "mse_" in fitted:
        model.mse_ = float(fitted["mse_"])
    n, d = model.centers_.shape[0], model.n_dims_
    if model.weights_.shape != (n, d) or model.y0_.shape != (d,) or model.goal_.shape != (d,):
        raise ValueError(f"{source}: array shapes disagree with {n} kernels in {d} dimensions")
    return model


def _optional(model: MovementPrimitive) -> dict:
    """Attributes that only some fitted models carry (set by selection or surgery)."""
    out = {}
    for name in ("relearned_kernels_", "new_kernels_"):
        if hasattr(model, name):
            out[name] = np.asarray(getattr(model, name)).tolist()
    if hasattr(model, "mse_"):
        out["mse_"] = float(model.mse_)
    return out


def save(model: MovementPrimitive, path) -> None:
    """Write ``model`` to ``path`` as JSON, atomically (temporary file, then rename)."""
    path = Path(path)
    text = json.dumps(to_dict(model), indent=1)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path) -> MovementPrimitive:
    """Read a model written by :func:`save`.

    Raises
    ------
    ValueError
        If the file is not valid JSON, not a dmpplus model, of another version, or damaged.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}: damaged model file, not valid JSON (line {exc.lineno}, column {exc.colno})"
        ) from None
    return from_dict(data, source=str(path))
