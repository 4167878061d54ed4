import json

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
