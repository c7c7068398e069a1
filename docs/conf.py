"""Sphinx configuration of armlab's documentation.

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (the README's
``Build the docs:`` line). Everything is offline: the API reference is generated from
the package by autodoc/autosummary, the gallery runs ``examples/`` (sphinx-gallery,
headless, short durations), the CLI reference walks ``armlab.cli.build_parser``
(``_ext/cli_reference.py``) and pydrake names are linked to Drake's reference after
checking them against the installed pydrake (``_ext/drake_refs.py``).
"""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# document the tree being built (the installed package is the same code; this keeps
# the reference from describing a stale install)
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))

import armlab  # noqa: E402

project = "armlab"
author = "armlab developers"
copyright = "armlab developers (BSD-3-Clause)"
release = version = armlab.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "cli_reference",
    "drake_refs",
    "plain_math",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]

# -- MyST (the narrative pages are Markdown, moved from the README) ---------------
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# -- autodoc / napoleon -----------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {
    "members": True,
    "show-inheritance": True,
    "member-order": "bysource",
}
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autodoc_class_signature = "mixed"
autoclass_content = "class"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # dataclass "Attributes:" as fields: no duplicate targets
napoleon_use_rtype = False
napoleon_include_init_with_doc = True
napoleon_custom_sections = [("Ports", "params_style")]  # LeafSystem ports: name (kind, size): text

# -- sphinx-gallery: run examples/ on every build ---------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r".*\.py$",  # run every script, not only plot_*.py
    "ignore_pattern": r"(__init__|/data/).*",
    "reset_argv": "gallery_argv.reset_argv",  # docs/_ext/gallery_argv.py
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": False,  # every failure is reported, and fails the build
    "only_warn_on_example_error": False,
    "show_memory": False,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "plot_gallery": "True",
    "min_reported_time": 0,
}


def _drop_object_base(app, name, obj, options, bases):
    """``Bases: object`` says nothing; keep the line for real base classes."""
    if bases == [object]:
        bases.clear()


def _drop_empty_bases(app, doctree):
    """Sphinx writes the "Bases:" line even when no base is left to show (every class
    of ``object``): remove such empty lines from the page."""
    from docutils import nodes

    for para in list(doctree.findall(nodes.paragraph)):
        if para.astext().strip() == "Bases:":
            para.parent.remove(para)


def setup(app):
    app.connect("autodoc-process-bases", _drop_object_base)
    app.connect("doctree-read", _drop_empty_bases)


# -- HTML -------------------------------------------------------------------------
html_theme = "furo"
html_title = f"armlab {release}"
html_static_path = []
html_show_sourcelink = False
