"""Reading a fitted attribute, or using a model, before fit: NotFittedError, as scikit-learn's."""

import copy
import pickle

import numpy as np
import pytest

import dmpplus

MODELS = [
    dmpplus.DMPPlus(),
    dmpplus.DMPPlus(decay="exponential"),
    dmpplus.ClassicDMP(),
    dmpplus.QuaternionDMPPlus(),
    dmpplus.CartesianDMPPlus(),
]


def test_not_fitted_error_is_both_value_and_attribute_error():
    assert issubclass(dmpplus.NotFittedError, ValueError)
    assert issubclass(dmpplus.NotFittedError, AttributeError)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: repr(m)[:30])
@pytest.mark.parametrize("name", ["weights_", "goal_", "y0_", "n_kernels_", "duration_"])
def test_fitted_attributes_before_fit(model, name):
    with pytest.raises(dmpplus.NotFittedError, match=f"not fitted yet: {name} is set by fit"):
        getattr(model, name)
    assert not hasattr(model, name)


@pytest.mark.parametrize("model", MODELS[:3], ids=lambda m: repr(m)[:30])
def test_using_a_model_before_fit(model):
    for use in (model.rollout, model.simulate, model.integrator):
        with pytest.raises(dmpplus.NotFittedError, match="not fitted yet"):
            use()


def test_other_missing_attributes_stay_plain_attribute_errors():
    with pytest.raises(AttributeError) as info:
        dmpplus.DMPPlus().colour  # noqa: B018
    assert not isinstance(info.value, dmpplus.NotFittedError)


def test_models_copy_and_pickle_before_and_after_fit():
    t = np.linspace(0, 1, 51)
    for m in (dmpplus.DMPPlus(5), dmpplus.DMPPlus(5).fit(t, t**2)):
        for clone in (copy.deepcopy(m), pickle.loads(pickle.dumps(m))):
            assert clone.get_params() == m.get_params()
            assert hasattr(clone, "weights_") == hasattr(m, "weights_")
