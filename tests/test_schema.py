"""The scenario key reference: written from the declarations, complete, and what the docs show."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib
from vlfs.scenario import TABLES
from vlfs.schema import scenario_reference

ROOT = Path(__file__).parents[1]
SCENARIOS = sorted((ROOT / "examples").glob("*.toml")) + sorted(
    (ROOT / "tests" / "scenarios").glob("*.toml")
)


def sections(text: str) -> dict[str, str]:
    """The reference's sections by table name (``module``, ``time``, ...)."""
    out = {}
    for part in text.split("\n## ")[1:]:
        header = part.split("`", 2)[1]
        out[header.strip("[]")] = part
    return out


def test_docs_scenario_md_is_the_reference():
    assert (ROOT / "docs" / "scenario.md").read_text() == scenario_reference(), (
        "docs/scenario.md is out of date: run `vlfs schema -o docs/scenario.md`"
    )


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_key_of_the_shipped_scenarios_is_in_the_reference(path):
    reference = sections(scenario_reference())
    raw = tomllib.loads(path.read_text())
    for table, value in raw.items():
        if table == "title":
            continue
        items = value if isinstance(value, list) else [value]
        for item in items:
            for key in item:
                assert f"| `{key}` |" in reference[table], (path.name, table, key)


def test_every_declared_key_has_a_row_with_its_unit_and_description():
    reference = sections(scenario_reference())
    for _, table in TABLES:
        rows = [r for r in reference[table.TABLE].splitlines() if r.startswith("| `")]
        names = [r.split("`")[1] for r in rows]
        assert names == [f.name for f in dataclasses.fields(table)], table.TABLE
        assert all(r.rstrip("| ").split("|")[-1].strip() for r in rows), table.TABLE


def test_the_cli_prints_the_reference():
    done = subprocess.run(
        [sys.executable, "-m", "vlfs", "schema"], capture_output=True, text=True, check=True
    )
    assert done.stdout == scenario_reference()
