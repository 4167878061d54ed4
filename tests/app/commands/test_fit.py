import json
import subprocess
import sys

import numpy as np
import pytest

import dmpplus
from apprentice.app.cli import main
from apprentice.app.commands.fit import read_demonstration_csv


def _write(path, t, y, header="t,x,y"):
    rows = [header] + [",".join(f"{v:.9g}" for v in (ti, *yi)) for ti, yi in zip(t, y, strict=True)]
    path.write_text("# a test demonstration\n" + "\n".join(rows) + "\n")


def test_fit_writes_a_model_and_a_plot(tmp_path):
    t = np.linspace(0, 1, 101)
    y = np.c_[np.sin(np.pi * t), t**2]
    demo = tmp_path / "demo.csv"
    _write(demo, t, y)
    assert main(["fit", str(demo), "--kernels", "12", "--plot", str(tmp_path / "fit.png")]) == 0
    model = dmpplus.load(tmp_path / "demo.model.json")
    assert model.n_kernels_ == 12
    assert dmpplus.mse(y, model.rollout()) < 1e-5
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fit_chooses_n_by_phi(tmp_path):
    t = np.linspace(0, 1, 101)
    demo = tmp_path / "demo.csv"
    _write(demo, t, np.c_[np.sin(np.pi * t), t**2])
    out = tmp_path / "m.json"
    assert main(["fit", str(demo), "--phi", "1e-8", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["fitted"]["mse_"] < 1e-8


def test_bad_csv_names_the_line(tmp_path):
    demo = tmp_path / "bad.csv"
    demo.write_text("t,x\n0,1\n0.1,oops\n")
    with pytest.raises(ValueError, match=r"bad.csv:3: column 'x' holds 'oops'"):
        read_demonstration_csv(demo)
    demo.write_text("a,b\n0,1\n")
    with pytest.raises(ValueError, match="no time column"):
        read_demonstration_csv(demo)
    demo.write_text("t,x\n0,1,2\n")
    with pytest.raises(ValueError, match=r":2: expected 2 values"):
        read_demonstration_csv(demo)


def test_a_byte_order_mark_and_unix_time_stamps_are_accepted(tmp_path):
    demo = tmp_path / "clock.csv"
    stamps = 1.7e9 + 0.02 * np.arange(200)  # evenly spaced Unix times, 20 ms apart
    lines = ["time,x"] + [f"{s:.2f},{np.sin(k / 30):.6f}" for k, s in enumerate(stamps)]
    demo.write_bytes(b"\xef\xbb\xbf" + "\n".join(lines).encode())
    t, y, names = read_demonstration_csv(demo)
    assert names == ["x"] and y.shape == (200, 1)
    # counted from the first stamp, exactly: 0.02 s steps, not 1.7e9 s with float rounding
    assert t[0] == 0 and np.allclose(np.diff(t), 0.02, rtol=1e-12, atol=0)
    assert main(["fit", str(demo), "--kernels", "20", "--out", str(tmp_path / "m.json")]) == 0
    assert dmpplus.load(tmp_path / "m.json").n_kernels_ == 20


def test_plain_numbers_only(tmp_path):
    demo = tmp_path / "n.csv"
    demo.write_text("t, x ,y\n0,1000,-1e-3\n0.5, +2.5 ,.5\n1.0,3.,0\n1.5,4,1E2\n")
    t, y, names = read_demonstration_csv(demo)
    assert names == ["x", "y"] and t.tolist() == [0, 0.5, 1.0, 1.5]
    assert y.tolist() == [[1000, -1e-3], [2.5, 0.5], [3, 0], [4, 100]]
    demo.write_text("t,x\n0,1_000\n0.5,2\n1,3\n1.5,4\n")
    with pytest.raises(ValueError, match=r"n.csv:2: column 'x' holds '1_000', not a plain number"):
        read_demonstration_csv(demo)


def test_time_is_never_learned_as_a_position(tmp_path):
    demo = tmp_path / "d.csv"
    demo.write_text("t,time,x\n0,0,1\n1,1,2\n2,2,3\n3,3,4\n")
    with pytest.raises(ValueError, match="'t' and 'time' are both time columns"):
        read_demonstration_csv(demo)
    demo.write_text("Time,x\n0,1\n1,2\n2,3\n3,4\n")
    assert read_demonstration_csv(demo)[2] == ["x"]


def test_the_kernel_search_doubles_then_bisects(tmp_path):
    t = np.linspace(0, 1, 301)
    y = np.c_[np.sin(2 * np.pi * t)]
    from apprentice.app.commands.fit import fit_once, search_kernels

    model = search_kernels(t, y, 1e-6, "linear")
    n = model.n_kernels_
    assert model.mse_ < 1e-6
    assert fit_once(t, y, n - 1, "linear").mse_ >= 1e-6  # the bisection's lower bound failed
    with pytest.raises(ValueError, match="no number of kernels up to 8 reaches"):
        search_kernels(t, y, 1e-6, "linear", max_kernels=8)


@pytest.mark.slow
def test_a_million_rows_do_not_hang_the_default_search(tmp_path):
    rng = np.random.default_rng(0)
    demo = tmp_path / "long.csv"
    n = 10**6
    t = np.arange(n) * 0.02
    with demo.open("w") as fh:
        fh.write("t,x\n")
        np.savetxt(fh, np.c_[t, rng.normal(size=n)], fmt="%.2f,%.5f")  # noise: phi unreachable
    result = subprocess.run(
        [sys.executable, "-m", "apprentice.app.cli", "fit", str(demo)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 2
    assert result.stderr.splitlines()[-1].startswith(
        "apprentice: error: no number of kernels up to 1000 reaches MSE below --phi 1e-06"
    )
    assert "Traceback" not in result.stderr
