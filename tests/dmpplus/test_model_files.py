"""Hand-edited model files never load silently: every field is checked and named."""

import copy
import json
import math
import os
import stat

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dmpplus
from dmpplus import quaternion, serialization

from .conftest import smooth_curve

T, Y = smooth_curve(n_samples=41)
Q = quaternion.exp(np.c_[T, np.sin(T), 0.5 * T**2] / 2)


def _models():
    linear = dmpplus.DMPPlus(6).fit(T, Y)
    return {
        "linear": linear,
        "exponential": dmpplus.DMPPlus(6, decay="exponential").fit(T, Y),
        "classic": dmpplus.ClassicDMP(8).fit(T, Y),
        "joined": dmpplus.join(linear, linear),
        "selected": dmpplus.select_n_kernels(T, Y, phi=1e-3),
        "quaternion": dmpplus.QuaternionDMPPlus(6).fit(T, Q),
    }


MODELS = _models()
DICTS = {name: serialization.to_dict(m) for name, m in MODELS.items()}

#: field -> what makes it invalid (besides a wrong type, None, NaN and a wrong shape)
POSITIVE_ARRAYS = {"widths_", "radii_", "amplitude_"}
ORDERED = {"centers_"}
POSITIVE_SCALARS = {"dt_", "phase_period_", "phase_start_"}
COUNTS = {"n_samples_", "n_dims_"}


def _leaves(d, path=()):
    """(path, value) of every field of a model dict's ``fitted`` part, nested models too."""
    for key, value in d["fitted"].items():
        if isinstance(value, dict):
            yield from _leaves(value, (*path, "fitted", key))
        else:
            yield (*path, "fitted", key), value


def _corruptions(name, value):
    """Invalid replacements for a field, as functions of an index."""
    if isinstance(value, list):
        out = [
            lambda i: "abc",
            lambda i: None,
            lambda i: [],
            lambda i: _set(value, i, float("nan")),
            lambda i: _set(value, i, "x"),
            lambda i: _set(value, i, math.inf),
        ]
        if name in POSITIVE_ARRAYS:
            out.append(lambda i: _set(value, i, -abs(_flat(value)[i % len(_flat(value))]) - 1))
        if name in ORDERED:
            out.append(lambda i: value[::-1])
        if name.endswith("kernels_"):
            out = [lambda i: [10**6], lambda i: [0.5], lambda i: "abc"]
        if name.endswith("quaternion_"):
            out.append(lambda i: [2 * v for v in value])
        return out
    out = [lambda i: "abc", lambda i: None, lambda i: True, lambda i: float("nan")]
    if name in POSITIVE_SCALARS:
        out += [lambda i: -1.0, lambda i: 0.0]
    if name == "phase_start_":
        out.append(lambda i: 1.5)
    if name in COUNTS:
        out += [lambda i: 1e12, lambda i: 10**12, lambda i: 0, lambda i: 2.5]
    if name == "mse_":
        out.append(lambda i: -1.0)
    return out


def _flat(value):
    return list(np.ravel(np.asarray(value, dtype=float)))


def _set(value, i, new):
    """A copy of a (nested) list with its ``i``-th number (modulo the size) replaced."""
    a = np.asarray(value, dtype=object)
    flat = a.reshape(-1)
    flat[i % flat.size] = new
    return flat.reshape(a.shape).tolist()


def _put(d, path, new):
    d = copy.deepcopy(d)
    target = d
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = new
    return d


CASES = [
    (model, path, k)
    for model, d in DICTS.items()
    for path, value in _leaves(d)
    for k in range(len(_corruptions(path[-1], value)))
]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(CASES), st.integers(0, 10**6))
def test_every_corrupted_field_is_refused_with_its_name(case, index):
    model, path, k = case
    d = DICTS[model]
    value = dict(_leaves(d))[path]
    corrupted = _put(d, path, _corruptions(path[-1], value)[k](index))
    text = json.dumps(corrupted)  # NaN and Infinity as JSON's extensions, as a hand edit gives
    with pytest.raises(ValueError) as info:
        serialization.from_dict(json.loads(text), source="m.json")
    message = str(info.value)
    assert message.startswith("m.json: ")
    assert f"{path[-2]}.{path[-1]}" in message, message
    assert "\n" not in message


PARAMS = {
    "n_kernels": ["abc", 1, 2.5, None],
    "decay": ["cubic", 3],
    "p": [-1.0, float("nan"), 5.0],
    "q": [0.0, "x"],
    "alpha_z": [0.0, -3.0],
    "beta_z": [-1.0, "x"],
    "alpha_x": [-1.0, float("inf")],
}


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(["linear", "exponential", "quaternion"]), st.data())
def test_every_bad_constructor_argument_is_refused_with_its_name(model, data):
    d = DICTS[model]
    name = data.draw(st.sampled_from([n for n in PARAMS if n in d["params"]]))
    bad = data.draw(st.sampled_from(PARAMS[name]))
    corrupted = json.loads(json.dumps(_put(d, ("params", name), bad)))
    with pytest.raises(ValueError, match=r"^m\.json: params: .*" + name):
        serialization.from_dict(corrupted, source="m.json")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["params"].update(decay="cubic"), "params: decay must be one of"),
        (lambda d: d["fitted"].update(phase_period_=0), "fitted.phase_period_ must be > 0"),
        (lambda d: d["fitted"].update(phase_period_=-2.0), "fitted.phase_period_ must be > 0"),
        (lambda d: d["fitted"].update(widths_=[-1.0] * 6), r"fitted.widths_\[0\] is -1"),
        (
            lambda d: d["fitted"].update(centers_=d["fitted"]["centers_"][::-1]),
            "fitted.centers_ must be strictly increasing",
        ),
        (lambda d: d["fitted"].update(biases_=[[0.0]] * 6), r"fitted.biases_ must have shape"),
        (lambda d: d["fitted"].update(n_samples_=1e12), "fitted.n_samples_ must be a whole"),
        (lambda d: d["fitted"].update(n_samples_=10**12), r"fitted.n_samples_ must lie in"),
        (lambda d: d["fitted"].update(colour=1), "unknown field fitted.colour"),
        (lambda d: d.update(extra=1), "unknown field extra"),
    ],
)
def test_the_hand_edits_of_the_review_are_refused(tmp_path, edit, message):
    d = copy.deepcopy(DICTS["linear"])
    edit(d)
    path = tmp_path / "m.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=message):
        dmpplus.load(path)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_kind_round_trips(tmp_path, name):
    model = MODELS[name]
    model.save(tmp_path / "m.json")
    loaded = dmpplus.load(tmp_path / "m.json")
    assert type(loaded) is type(model)
    np.testing.assert_array_equal(loaded.rollout(), model.rollout())


def test_model_files_get_the_users_normal_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        MODELS["linear"].save(tmp_path / "m.json")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m.json").stat().st_mode) == 0o644


def test_a_file_that_is_not_utf8_is_named(tmp_path):
    path = tmp_path / "m.json"
    path.write_bytes(b'{"format": "dmpplus-model\xe9"}')
    with pytest.raises(ValueError, match=r"m\.json: not a model file, not UTF-8"):
        dmpplus.load(path)
