"""Sphinx configuration of the API reference: built from the numpydoc docstrings of the code.

Build it with ``.venv/bin/sphinx-build -W -b html docs/api build/api`` (``.ci/run`` does, with
warnings as errors); the pages are written under ``build/``, never committed.
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MUJOCO_GL", "osmesa")  # the robot modules load MuJoCo; no display needed

import apprentice  # noqa: E402

project = "Apprentice"
author = "the Apprentice authors"
release = version = apprentice.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
]
# the module pages are generated from the code at every build (docs/api/_generated, not kept)
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the numpydoc "Parameters" sections say the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_title = f"Apprentice {release} API"
