"""The peer adapters reproduce a simple curve sensibly, at the demonstration's times."""

import importlib.util

import numpy as np
import pytest

from apprentice.experiments import peers


def curve(n=80, duration=0.8):
    t = np.linspace(0.0, duration, n)
    s = t / duration
    # minimum-jerk rise in x, a bump plus an offset in y: start != goal in both dimensions
    x = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = 0.5 * s + 0.3 * np.sin(np.pi * s) ** 2
    return t, np.column_stack([x, y])


def installed(name):
    return pytest.mark.skipif(
        importlib.util.find_spec(name) is None, reason=f"{name} is not installed"
    )


@pytest.mark.parametrize("name", [pytest.param(n, marks=installed(n)) for n in peers.PEERS])
def test_rollout_follows_a_simple_curve(name):
    t, y = curve()
    model = peers.make_peer(name, n_kernels=20).fit(t + 3.0, y)  # times need not start at 0
    Y = model.rollout()
    assert Y.shape == y.shape
    np.testing.assert_allclose(Y[0], y[0], atol=1e-12)
    err = np.mean(np.sum((Y - y) ** 2, axis=1))
    assert err < 5e-3, err  # amplitude 1: a sensible reproduction, not a flat line
    assert err < 0.05 * np.mean(np.sum((y - y.mean(axis=0)) ** 2, axis=1))


@pytest.mark.parametrize("name", [pytest.param(n, marks=installed(n)) for n in peers.PEERS])
def test_more_kernels_fit_better(name):
    t, y = curve()
    errs = [np.mean(np.sum((peers.fit_rollout(name, t, y, n) - y) ** 2, axis=1)) for n in (5, 30)]
    assert errs[1] < errs[0]


@pytest.mark.parametrize("name", [pytest.param(n, marks=installed(n)) for n in peers.PEERS])
def test_one_dimensional_input(name):
    t, y = curve()
    assert peers.fit_rollout(name, t, y[:, 0], 10).shape == (len(t), 1)


def test_available_peers_reports_every_peer():
    found = peers.available_peers()
    assert set(found) == set(peers.PEERS)
    for name, version in found.items():
        assert (version is None) == (importlib.util.find_spec(name) is None)


def test_missing_peer_is_reported(monkeypatch):
    monkeypatch.setitem(peers.PEERS, "no_such_library_xyz", peers.PyDMPsDiscrete)
    monkeypatch.setitem(peers._DISTRIBUTIONS, "no_such_library_xyz", "no-such-library-xyz")
    assert peers.available_peers()["no_such_library_xyz"] is None
    with pytest.raises(peers.PeerNotInstalledError, match="not installed"):
        peers.make_peer("no_such_library_xyz")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"name": "matlab"}, "unknown peer"),
        ({"n_kernels": 1}, "n_kernels"),
        ({"t": np.array([0.0, 1.0])}, "at least 3"),
        ({"t": np.array([0.0, 2.0, 1.0])}, "increasing"),
    ],
)
def test_bad_arguments(kwargs, match):
    t, y = curve(3)
    args = {"name": "pydmps", "t": t, "y": y, "n_kernels": 5}
    args.update(kwargs)
    if len(args["t"]) != len(args["y"]):
        args["y"] = args["y"][: len(args["t"])]
    if args["name"] == "pydmps" and importlib.util.find_spec("pydmps") is None:
        pytest.skip("pydmps is not installed")
    with pytest.raises(ValueError, match=match):
        peers.fit_rollout(**args)
