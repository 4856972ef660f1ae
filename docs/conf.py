"""Sphinx configuration of the adaptive_nn_control site (``make docs``; warnings are errors)."""

import adaptive_nn_control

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
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "results", "generated/*.md"]
autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
html_theme = "pydata_sphinx_theme"
html_title = "adaptive_nn_control"
html_theme_options = {"navigation_with_keys": False}
