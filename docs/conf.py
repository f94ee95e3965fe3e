"""Sphinx configuration of the vlfs documentation.

Build with ``sphinx-build -W -b html docs docs/_build/html`` (the ``docs`` extra
installs what it needs). The API pages are generated from the docstrings
(numpydoc style) into ``api/generated/`` at each build.
"""

from __future__ import annotations

import importlib
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Document the source tree beside this folder when it is importable (an
# in-place build with the compiled ``_core`` copied next to it); otherwise the
# installed ``vlfs``.
if (ROOT / "python" / "vlfs" / "__init__.py").exists() and any(
    (ROOT / "python" / "vlfs").glob("_core*")
):
    sys.path.insert(0, str(ROOT / "python"))

project = "vlfs"
author = "the vlfs developers"
copyright = "the vlfs developers"
try:
    release = version("vlfs")
except PackageNotFoundError:
    release = "0.1.0.dev"
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
templates_path = ["_templates"]

# API pages: one stub page per module, class and function, generated from the
# docstrings at every build.
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc sections and the prose carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False


def _modules_first(name: str, grouped_exception: bool = True):
    """Resolve a dotted name to a module when one of that name exists.

    autosummary reads ``vlfs.simulate`` as the attribute ``simulate`` of
    ``vlfs`` first, and the package's top level re-exports the functions
    ``simulate`` and ``montecarlo`` under their modules' names, so their module
    pages would document the function alone. Remove this when no top-level name
    shadows a module.
    """
    if name.startswith("vlfs."):
        try:
            module = importlib.import_module(name)
        except ImportError:
            pass
        else:
            return module, None, name
    return _import_by_name(name, grouped_exception)


import sphinx.ext.autosummary  # noqa: E402

_import_by_name = sphinx.ext.autosummary._import_by_name
sphinx.ext.autosummary._import_by_name = _modules_first

# Markdown pages (the user guide, the scenario reference, the changelog).
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3

html_theme = "pydata_sphinx_theme"
html_title = f"vlfs {release}"
html_static_path: list[str] = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
