"""Sphinx configuration of the tumbler documentation.

Build (warnings are errors, as in CI's ``tests/test_docs_build.py``)::

    sphinx-build -W -b html docs docs/_build/html
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "_ext"))
sys.path.insert(0, os.path.dirname(HERE))  # the project, when not installed

project = "tumbler"
author = "the tumbler developers"
copyright = "2026, the tumbler developers"
try:
    from pwi_geom import __version__ as release
except Exception:  # pragma: no cover - docs of a broken tree still build the pages
    release = "0.1.0"
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "tumbler_docs",  # docs/_ext/tumbler_docs.py: optional Markdown pages of the packages
]

# MyST renders the package authors' Markdown pages when it is installed;
# without it those pages are shown verbatim (tumbler_docs).
try:
    import myst_parser  # noqa: F401

    extensions.append("myst_parser")
    source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
except ImportError:
    source_suffix = {".rst": "restructuredtext"}

root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "*.md"]
templates_path = []
html_static_path = []
html_theme = "alabaster"
html_title = f"tumbler {release}"

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()
add_module_names = False
nitpicky = False
