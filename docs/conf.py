"""Sphinx configuration of acpp_drake's documentation site: ``python -m sphinx -W -b html docs out/site``."""

import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import acpp_drake  # noqa: E402
from acpp_drake.arms.specs import offline_package_cache  # noqa: E402

if os.environ.get("DRAKE_ALLOW_NETWORK") is not None:  # CI: the tutorial's Parser needs Drake's cache stand-in
    offline_package_cache()

project = "acpp_drake"
author = "the acpp_drake developers"
copyright = "2026, the acpp_drake developers"
release = version = acpp_drake.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "myst_nb",
    "pydrake_system",
    "sphinx-mathjax-offline",  # serves MathJax from _static/mathjax (the site reads offline); its module is named so
]
html_theme = "furo"
html_static_path = ["_static"]
html_title = f"acpp_drake {release}"
exclude_patterns = ["_build", "**/logs", "**.ipynb_checkpoints"]
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath", "amsmath"]  # $...$, $$...$$ and LaTeX environments, by MathJax
nb_execution_mode = "force"  # the tutorial runs at every build: its figures are today's
nb_execution_timeout = 600
nb_execution_raise_on_error = True
suppress_warnings = ["myst.header"]  # the experiments' reports jump heading levels; a broken reference still fails

# The tutorial lives with the examples; the site renders a copy of it, executed in this folder, and serves
# the Meshcat replay it writes (out/tutorial/, which its page shows inline) beside its page.
shutil.copyfile(HERE.parent / "examples" / "tutorial.ipynb", HERE / "tutorial.ipynb")
exclude_patterns.append("out")


def _copy_replays(app, exception):
    if exception is None and (HERE / "out").is_dir():
        shutil.copytree(HERE / "out", Path(app.outdir) / "out", dirs_exist_ok=True)


def setup(app):
    app.connect("build-finished", _copy_replays)
