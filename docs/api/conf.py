"""Sphinx configuration of vivrig's API reference (`make docs`; offline, no theme download)."""

project = "vivrig"
author = "the vivrig developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
napoleon_numpy_docstring = True
napoleon_google_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
html_theme = "alabaster"  # ships with Sphinx
exclude_patterns = ["_build"]
suppress_warnings = ["ref.python", "docutils"]
