"""Sphinx configuration of the adaptive_nn_control site (``make docs``; warnings are errors)."""

import os
import pathlib
import sys

import adaptive_nn_control
from adaptive_nn_control.commands.labs import FAST_ENV

project = "adaptive_nn_control"
author = "the adaptive_nn_control developers"
copyright = "2026, " + author
release = version = adaptive_nn_control.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "results", "generated/*.md", "gallery/*.ipynb",
                    "gallery/*.py", "gallery/*.md5", "gallery/*.json", "sg_execution_times.rst"]
autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
html_theme = "pydata_sphinx_theme"
html_title = "adaptive_nn_control"
html_theme_options = {"navigation_with_keys": False}

# -- the gallery: every example, run in its fast mode -----------------------------------
# The examples write their figures with anc.save_figure (which closes them) into the
# folder OUT_ENV names; gallery_figures.py puts each new one on the example's page.
# The hooks are named by string, so that Sphinx can cache the configuration.
sys.path.insert(0, str(pathlib.Path(__file__).parent))
os.environ[FAST_ENV] = "1"
os.environ["MPLBACKEND"] = "Agg"

sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"\.py$",            # run every example
    "image_scrapers": ("gallery_figures.written_figures",),
    "reset_modules": ("gallery_figures.reset_figures",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
}
