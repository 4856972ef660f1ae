"""The gallery's hooks: the figures an example writes become the images of its page.

The examples save their figures with ``anc.save_figure`` (which closes them), so
matplotlib's own scraper finds nothing; the examples write into the folder the
environment variable ``OUT_ENV`` names, and :func:`written_figures` takes each new
file from there.
"""

import os
import pathlib
import shutil

from adaptive_nn_control.commands.labs import OUT_ENV

FIGURES = pathlib.Path(__file__).parent / "_gallery_figures"


def reset_figures(gallery_conf, fname):
    """Before each example: an empty folder for its figures."""
    shutil.rmtree(FIGURES, ignore_errors=True)
    FIGURES.mkdir(parents=True)
    os.environ[OUT_ENV] = str(FIGURES)


def written_figures(block, block_vars, gallery_conf):
    """The PNG files the example wrote since the last block, as the gallery's images."""
    from sphinx_gallery.scrapers import figure_rst
    seen = block_vars.setdefault("_seen_figures", set())
    paths = []
    for path, target in zip(sorted(p for p in FIGURES.glob("*.png") if p not in seen),
                            block_vars["image_path_iterator"]):
        shutil.copyfile(path, target)
        paths.append(target)
        seen.add(path)
    return figure_rst(paths, gallery_conf["src_dir"])
