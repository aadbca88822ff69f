"""Sphinx configuration for the fraccrash documentation.

Built with ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (warnings are errors).
Pages are MyST Markdown; the API reference is generated from the numpydoc docstrings.
"""

from importlib.metadata import version as _version

project = "fraccrash"
author = "fraccrash developers"
copyright = "2026, fraccrash developers"
release = _version("fraccrash")
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    # MathJax 3 shipped with the site instead of loaded from a CDN: the equations render offline too
    "sphinx-mathjax-offline",
    "sphinx.ext.viewcode",
    "numpydoc",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "scripts", "README.md"]
myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "colon_fence"]
myst_heading_anchors = 3

# numpydoc: document what the docstrings say, without an autosummary table per class.
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}

html_theme = "pydata_sphinx_theme"
html_title = f"fraccrash {release}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_static_path = []
# The site is flat (one level of pages): no empty "section navigation" sidebar.
html_sidebars = {"**": []}
