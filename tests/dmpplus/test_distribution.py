"""dmpplus installs and works alone: a wheel built from packaging/dmpplus, in a fresh venv.

Offline: the wheel is built with the build tools already installed (``--no-build-isolation``)
and installed with ``--no-index``; the fresh venv sees numpy and scipy, and nothing else of this
environment, through a ``.pth`` file pointing at a folder that holds only those two.
"""

import ast
import json
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import numpy as np
import pytest
import scipy

import dmpplus

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
import importlib.util, json, sys
import numpy as np
import dmpplus
assert importlib.util.find_spec("apprentice") is None, "apprentice is visible"
t = np.linspace(0, 1, 101)
y = np.c_[np.sin(np.pi * t), t ** 2]
m = dmpplus.DMPPlus(n_kernels=10).fit(t, y)
joined = dmpplus.join(m, m)
print(json.dumps({"version": dmpplus.__version__, "file": dmpplus.__file__,
                  "mse": dmpplus.mse(y, m.rollout()), "joined": joined.n_kernels_}))
"""


def _only_numpy_and_scipy(folder: Path) -> None:
    """Links to numpy and scipy (code, bundled libraries, metadata) in ``folder``."""
    folder.mkdir()
    for module in (np, scipy):
        site = Path(module.__file__).resolve().parents[1]
        name = module.__name__
        for entry in site.iterdir():
            if entry.name == name or entry.name.startswith((f"{name}.libs", f"{name}-")):
                (folder / entry.name).symlink_to(entry)


@pytest.mark.slow
def test_dmpplus_builds_installs_and_runs_without_the_rest(tmp_path):
    tree = tmp_path / "tree"
    shutil.copytree(ROOT / "packaging" / "dmpplus", tree / "packaging" / "dmpplus")
    shutil.copytree(
        ROOT / "src" / "dmpplus",
        tree / "src" / "dmpplus",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    wheels = tmp_path / "wheels"
    build = [sys.executable, "-m", "pip", "wheel", "-q", "--no-index", "--no-build-isolation"]
    subprocess.run(
        [*build, "--no-deps", "-w", str(wheels), str(tree / "packaging" / "dmpplus")],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("dmpplus-*.whl")
    assert wheel.name.startswith(f"dmpplus-{dmpplus.__version__}-")

    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    site = Path(
        subprocess.run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    _only_numpy_and_scipy(tmp_path / "numeric")
    (site / "numeric.pth").write_text(str(tmp_path / "numeric") + "\n")
    # with its dependencies resolved: numpy and scipy satisfy the declared ranges
    subprocess.run(
        [python, "-m", "pip", "install", "-q", "--no-index", str(wheel)],
        check=True,
        capture_output=True,
    )
    out = subprocess.run(
        [python, "-c", SCRIPT], check=True, capture_output=True, text=True, cwd=tmp_path
    )
    got = json.loads(out.stdout)
    assert got["version"] == dmpplus.__version__
    assert Path(got["file"]).is_relative_to(site)
    assert got["mse"] < 1e-6 and got["joined"] == 19
    typed = subprocess.run(
        [python, "-c", "import dmpplus, pathlib; print(pathlib.Path(dmpplus.__file__).parent)"],
        check=True,
        capture_output=True,
        text=True,
    )
    assert (Path(typed.stdout.strip()) / "py.typed").exists()


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize(
    "folder", [ROOT / "src" / "dmpplus", ROOT / "tests" / "dmpplus"], ids=["library", "tests"]
)
def test_neither_the_library_nor_its_tests_import_apprentice(folder):
    for path in sorted(folder.glob("*.py")):
        assert "apprentice" not in _imported_modules(path), path.name
