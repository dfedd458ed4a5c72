"""Sphinx configuration of tether_gym's documentation site (MyST markdown, the furo theme).

Build: ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` (the README's
``setup:docs`` command, run by CI). The task pages (``docs/tasks/*.md``) and the result tables
are generated from the code and the committed result files by ``scripts/docs_pages.py`` and
``scripts/results_tables.py``; tests keep them current.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

project = "tether_gym"
author = "the tether_gym developers"
copyright = "2026, the tether_gym developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "results", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = "tether_gym"
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
suppress_warnings = ["myst.xref_missing"]
