"""Sphinx configuration of the API reference: built from the numpydoc docstrings of the code.

Build it with ``make docs`` (``.venv/bin/sphinx-build -q -b html docs/api build/api``, as
``.ci/run`` does); the pages are written under ``build/``, never committed.
"""

import os
import re
import sys
import types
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

# scikit-learn style names of fitted attributes end in an underscore (``n_kernels_``), which reST
# reads as a link ("n_kernels_" -> target "n_kernels") where a docstring writes them bare, as
# numpydoc's "shape (n_kernels_,)" does: they are escaped before the docstring is parsed.
_FITTED_NAME = re.compile(r"(?<![`\w])([A-Za-z]\w*?_)(?=[\s,.;:)\]]|$)")


def _escape_fitted_names(app, what, name, obj, options, lines):
    for k, line in enumerate(lines):
        if "``" not in line and ".. " not in line:
            lines[k] = _FITTED_NAME.sub(lambda m: m.group(1)[:-1] + r"\_", line)


def _skip_type_aliases(app, what, name, obj, skip, options):
    # a module-level alias such as ``Column = tuple[str | None, str | None]`` passes for a class
    # and would be documented as ``tuple`` itself; its ``#:`` comment is read where it is used
    return True if isinstance(obj, types.GenericAlias) else None


def setup(app):
    app.connect("autodoc-process-docstring", _escape_fitted_names)
    app.connect("autodoc-skip-member", _skip_type_aliases)
