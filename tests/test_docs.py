"""The documentation: it builds without a warning, and its API pages cover every module."""

from __future__ import annotations

import pkgutil
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import vlfs

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
#: Modules that are not API: the ``python -m vlfs`` entry point.
NOT_API = {"vlfs.__main__"}


def public_modules() -> set[str]:
    """Every module of the package whose dotted name has no part starting with ``_``."""
    names = {"vlfs"}
    for info in pkgutil.walk_packages(vlfs.__path__, prefix="vlfs."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.add(info.name)
    return names - NOT_API


def test_every_public_module_has_an_api_page():
    index = (DOCS / "api" / "index.rst").read_text()
    listed = set(re.findall(r"^   (vlfs[\w.]*)\s*$", index, flags=re.MULTILINE))
    listed |= {"vlfs", "vlfs.hydro"}  # the packages' re-exports are in the index's table
    assert public_modules() <= listed, sorted(public_modules() - listed)


def test_the_documentation_builds_without_a_warning(tmp_path):
    pytest.importorskip("sphinx")
    # Built from a copy, so the generated API stubs stay out of the source tree.
    source = tmp_path / "docs"
    shutil.copytree(DOCS, source, ignore=shutil.ignore_patterns("_build", "generated"))
    shutil.copy(ROOT / "CHANGELOG.md", tmp_path / "CHANGELOG.md")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    command += ["-d", str(tmp_path / "doctrees"), str(source), str(tmp_path / "html")]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "html" / "api" / "generated" / "vlfs.simulate.simulate.html").exists()
