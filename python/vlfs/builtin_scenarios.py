"""The scenario files shipped inside the package (``builtin:NAME``): the paper's
study runs from an installed wheel, with nothing else (``vlfs example``)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from .errors import InputError

#: How a scenario path names a shipped scenario: ``builtin:paper``.
PREFIX = "builtin:"


def folder() -> Path:
    """The folder of the shipped scenarios."""
    return Path(str(files("vlfs") / "scenarios"))


def names() -> list[str]:
    """The shipped scenarios' names (``paper``, ...)."""
    return sorted(p.stem for p in folder().glob("*.toml"))


def path_of(name: str) -> Path:
    """The file of the shipped scenario ``name`` (with or without ``builtin:``)."""
    name = name.removeprefix(PREFIX)
    if name not in names():
        raise InputError(f"no shipped scenario {name!r}; there are {names()} (vlfs example list)")
    return folder() / f"{name}.toml"


def title_of(name: str) -> str:
    """The ``title`` line of a shipped scenario."""
    for line in path_of(name).read_text().splitlines():
        if line.startswith("title"):
            return line.split("=", 1)[1].strip().strip('"')
    return ""
