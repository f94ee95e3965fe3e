"""Builds the wheel and the sdist and checks them as users get them.

    python tools/check_wheel.py [--work FOLDER] [--skip-sdist] [--quick]

1. ``maturin build --release --zig --compatibility manylinux_2_28 --auditwheel check``:
   fails when the wheel is not manylinux_2_28 compliant; its tags must be
   ``cp310-abi3`` (one wheel for CPython 3.10 and later) and ``manylinux_2_28``.
2. For every CPython 3.10 to 3.13 found on this machine, a fresh virtual
   environment, the wheel installed with no Rust on the PATH, and
   ``tools/smoke.py`` run in it (``vlfs example paper``, ``vlfs run``); the
   connector loads must agree across interpreters to 1e-12 of their scale, and
   bitwise where numpy's version is the same.
3. ``maturin sdist``, installed from source (with Rust) into one more fresh
   environment, and smoke-tested the same way.

``--quick`` compiles both without LTO and in 16 codegen units (minutes less):
that changes what is inlined, not the arithmetic (Rust forms no fused
multiply-add by itself), nor the tags or the compliance, so the loads must
still agree bitwise with the same numpy. CI runs it so (``.ci/run``); the
release workflow builds the release profile and runs tools/smoke.py on each
runner's wheel.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MINORS = (10, 11, 12, 13)
RELATIVE = 1e-12


def run(command: list[str], **options: object) -> subprocess.CompletedProcess[str]:
    print(f"+ [{time.strftime('%H:%M:%S')}]", " ".join(map(str, command)), flush=True)
    return subprocess.run(command, check=True, text=True, **options)  # type: ignore[call-overload]


def interpreters() -> dict[str, Path]:
    """CPython 3.10 .. 3.13 on the PATH or under pyenv, by version."""
    found = {}
    for minor in MINORS:
        name = f"python3.{minor}"
        candidates = [shutil.which(name)] + sorted(
            str(p) for p in Path.home().glob(f".pyenv/versions/3.{minor}.*/bin/{name}")
        )
        for candidate in filter(None, candidates):
            try:
                version = subprocess.run(
                    [candidate, "-c", "import sys; print(sys.version_info[:2])"],
                    capture_output=True,
                    text=True,
                    check=True,
                ).stdout.strip()
            except (OSError, subprocess.CalledProcessError):
                continue
            if version == f"(3, {minor})":
                found[f"3.{minor}"] = Path(candidate)
                break
    return found


def zig(work: Path) -> list[str]:
    """maturin's ``--zig`` (link against glibc 2.28 with zig's ``cc``) where this is
    Linux, with ``zig`` on the PATH: the ``ziglang`` package's, by a wrapper in
    ``work/bin`` when no ``zig`` is installed. The host's newer glibc would make the
    wheel fail the manylinux_2_28 check otherwise."""
    if sys.platform != "linux":
        return []
    if shutil.which("zig") is None:
        wrapper = work / "bin" / "zig"
        wrapper.parent.mkdir(parents=True, exist_ok=True)
        wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m ziglang "$@"\n')
        wrapper.chmod(0o755)
        os.environ["PATH"] = f"{wrapper.parent}{os.pathsep}{os.environ['PATH']}"
    return ["--zig"]


def without_rust() -> dict[str, str]:
    """The environment with no cargo or rustc on the PATH."""
    entries = os.environ.get("PATH", "").split(os.pathsep)
    kept = [e for e in entries if not (Path(e) / "cargo").exists() and ".cargo" not in e]
    return {**os.environ, "PATH": os.pathsep.join(kept)}


def smoke(python: Path, package: Path, folder: Path, env: dict[str, str]) -> Path:
    """A fresh venv of ``python`` with ``package`` installed; tools/smoke.py run in it."""
    environment = folder / "venv"
    run([str(python), "-m", "venv", str(environment)])
    inside = environment / ("Scripts" if os.name == "nt" else "bin") / "python"
    run([str(inside), "-m", "pip", "install", "--quiet", str(package)], env=env)
    run([str(inside), str(ROOT / "tools" / "smoke.py"), str(folder)], env=env, cwd=folder)
    return folder / "out.nc"


def compare(results: dict[str, Path]) -> None:
    """Connector loads equal to 1e-12 of their scale (bitwise with the same numpy)."""
    import numpy as np
    import xarray as xr

    loads = {}
    for label, path in results.items():
        with xr.open_dataset(path, engine="h5netcdf") as data:
            loads[label] = (data.connector_force.values, data.attrs["dependencies"])
    (first, (reference, deps)), *others = loads.items()
    scale = np.max(np.abs(reference))
    for label, (values, other_deps) in others:
        error = np.max(np.abs(values - reference)) / scale
        same_numpy = deps.split(";")[0] == other_deps.split(";")[0]
        print(
            f"{label} against {first}: largest difference {error:.2e} of the scale"
            + (" (same numpy: bitwise required)" if same_numpy else "")
        )
        if same_numpy and values.tobytes() != reference.tobytes():
            raise SystemExit(f"{label}: not bitwise {first}'s with the same numpy")
        if error > RELATIVE:
            raise SystemExit(f"{label}: {error:.2e} off {first}'s, above {RELATIVE:g}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, help="folder for the builds and venvs (default: temp)")
    parser.add_argument("--skip-sdist", action="store_true", help="leave out step 3")
    parser.add_argument("--quick", action="store_true", help="compile without LTO (see above)")
    args = parser.parse_args()
    if args.quick:
        os.environ["CARGO_PROFILE_RELEASE_LTO"] = "off"
        os.environ["CARGO_PROFILE_RELEASE_CODEGEN_UNITS"] = "16"
    work = args.work or Path(tempfile.mkdtemp(prefix="vlfs-wheel-"))
    dist = work / "dist"
    shutil.rmtree(dist, ignore_errors=True)
    build = [sys.executable, "-m", "maturin", "build", "--release", "--out", str(dist)]
    compliance = ["--compatibility", "manylinux_2_28", "--auditwheel", "check"]
    run([*build, *compliance, *zig(work)], cwd=ROOT)
    (wheel,) = dist.glob("*.whl")
    tags = wheel.name.removesuffix(".whl").split("-")[2:]
    print(f"built {wheel.name}: tags {tags}")
    if tags[:2] != ["cp310", "abi3"] or not tags[2].startswith("manylinux_2_28"):
        raise SystemExit(f"{wheel.name}: expected cp310-abi3-manylinux_2_28 tags, got {tags}")
    pythons = interpreters()
    print("interpreters:", {k: str(v) for k, v in pythons.items()})
    if not pythons:
        raise SystemExit("no CPython 3.10 to 3.13 found")
    results = {
        f"CPython {version}": smoke(python, wheel, work / f"py{version}", without_rust())
        for version, python in pythons.items()
    }
    if not args.skip_sdist:
        run([sys.executable, "-m", "maturin", "sdist", "--out", str(dist)], cwd=ROOT)
        (sdist,) = dist.glob("*.tar.gz")
        python = pythons.get("3.11") or next(iter(pythons.values()))
        results["sdist"] = smoke(python, sdist, work / "sdist", dict(os.environ))
    compare(results)
    print("wheel and sdist checked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
