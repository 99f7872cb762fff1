"""Sphinx configuration of the adaptive-hinf documentation site.

Build (offline, warnings as errors)::

    python3 -m pip install -e '.[docs]'
    python3 -m sphinx -W --keep-going -b html docs docs/_build/html

Nothing is fetched at build or reading time: no intersphinx, no remote images, no MathJax
(formulas are shown as their TeX source by ``_ext/plain_math.py``). The API reference is
written from every public ``__all__`` by ``_ext/api_reference.py`` at ``builder-inited`` (a
page per package listing its names, a page per class, exception and function; numpydoc's
section order in ``_templates/numpydoc_docstring.rst``); the gallery runs every
``examples/gallery/*.py``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import adaptive_hinf  # noqa: E402

project = "adaptive-hinf"
author = "adaptive-hinf contributors"
copyright = "adaptive-hinf contributors"
release = adaptive_hinf.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "api_reference",
    "plain_math",
    "offline_check",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "README.md", "**/README.md", "gallery/*.ipynb",
                    "gallery/*.py", "gallery/*.zip", "gallery/*.md5", "gallery/*.json"]
# numpydoc_docstring.rst: numpydoc's section order with the examples before the notes (theory)
templates_path = ["_templates"]

# --- maths: offline -----------------------------------------------------------------------
html_math_renderer = "plain"

# docs/performance.md's generated benchmark section (benchmarks/run.py) goes from "#" to
# "###"; harmless in HTML, and the generator is not this site's to change.
suppress_warnings = ["myst.header"]

# --- Markdown topic documents (MyST) ------------------------------------------------------
myst_heading_anchors = 4          # so [text](plants.md#some-heading) resolves
myst_enable_extensions = ["colon_fence"]

# --- API reference: autodoc + numpydoc ----------------------------------------------------
autosummary_generate = False      # the pages are written by _ext/api_reference.py
autodoc_member_order = "bysource"
autodoc_typehints = "none"      # the numpydoc "Parameters" carry the types
autodoc_class_signature = "mixed"
autodoc_preserve_defaults = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# --- gallery: every examples/gallery/*.py is executed at build time -----------------------
# To add an example, drop a file examples/gallery/<name>.py (any name not starting with "_")
# whose module docstring opens with a reST title; "# %%" comment blocks become text. Use
# public names only, write files to a temporary directory, and keep it to well under a
# minute (the whole build runs in CI, and should stay within 90 s of CPU time).
sphinx_gallery_conf = {
    "examples_dirs": [str(HERE.parent / "examples" / "gallery")],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r".*\.py$",    # run all of them, whatever their name
    "ignore_pattern": r"^_",           # (file names) helper modules start with "_"
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "show_memory": False,
    "min_reported_time": 0,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "write_computation_times": False,  # its table page loads jQuery/DataTables from CDNs
}

# --- HTML ----------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"adaptive-hinf {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
