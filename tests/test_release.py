"""The release workflow: parsed, and building, smoke-testing and publishing what the
issue of a wheel for every platform asks (it runs on GitHub, not here)."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).parents[1]
WORKFLOW = ROOT / ".github" / "workflows" / "release.yml"


def workflow() -> dict:
    return yaml.safe_load(WORKFLOW.read_text())


def steps(job: dict) -> list[dict]:
    return job["steps"]


def test_it_runs_on_version_tags_and_builds_every_platform():
    flow = workflow()
    assert flow[True]["push"]["tags"] == ["v*"]  # YAML reads the key `on` as true
    jobs = flow["jobs"]
    linux = {(m["target"], m["libc"]) for m in jobs["linux"]["strategy"]["matrix"]["include"]}
    assert linux == {
        (arch, libc)
        for arch in ("x86_64", "aarch64")
        for libc in ("manylinux_2_28", "musllinux_1_2")
    }
    assert {m["target"] for m in jobs["macos"]["strategy"]["matrix"]["include"]} == {
        "aarch64",
        "x86_64",
    }
    assert "windows" in jobs and "sdist" in jobs


def test_every_build_is_installed_and_smoke_tested_with_the_local_script():
    jobs = workflow()["jobs"]
    for name in ("linux", "macos", "windows", "sdist"):
        commands = " ".join(step.get("run", "") for step in steps(jobs[name]))
        assert "tools/smoke.py" in commands, name
        assert "pip install dist/" in commands, name
    assert (ROOT / "tools" / "smoke.py").is_file()
    builds = [s for s in steps(jobs["linux"]) if s.get("uses", "").startswith("PyO3/maturin")]
    assert "--auditwheel check" in builds[0]["with"]["args"]


def test_publishing_needs_every_build_and_uses_trusted_publishing():
    publish = workflow()["jobs"]["publish"]
    assert set(publish["needs"]) == {"linux", "macos", "windows", "sdist"}
    assert publish["permissions"] == {"id-token": "write"}
    assert publish["if"] == "startsWith(github.ref, 'refs/tags/v')"
    assert any(s.get("uses", "").startswith("pypa/gh-action-pypi-publish") for s in steps(publish))
