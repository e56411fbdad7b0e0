"""Sphinx configuration of the nh-envs documentation site (docs/README.md: why Sphinx)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# the repository first: the site documents this checkout, whatever is installed
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

project = "nh-envs"
author = "the nh-envs authors"
copyright = "the nh-envs authors, MIT licence"  # noqa: A001
release = version = "0.1.0"
try:  # the installed version, if any
    import nh_envs

    release = version = nh_envs.__version__
except ImportError:
    pass

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "nh_docs_gen",  # docs/_ext/nh_docs_gen.py: env, API, CLI, baseline and agent pages
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "_ext",
    "_generated",  # fragments included by the pages, not pages themselves
    "results/*.md",  # the leaderboard snapshot: included by results.md
    "examples",
]

# MyST: $...$ and $$...$$ maths (MathJax), \begin{align} blocks, heading anchors for #links
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 4
myst_url_schemes = ["http", "https", "mailto"]

# autodoc: members in source order, typehints in the description (signatures stay short)
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options: dict[str, object] = {}  # api/*.md ask for :members:
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = True

html_theme = "furo"
html_title = f"nh-envs {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

# docstrings cite "docs/models.md" etc. as text; the site has no intersphinx targets to fetch
suppress_warnings: list[str] = []
