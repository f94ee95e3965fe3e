"""A seed's realisation does not depend on the BLAS kernel the processor gets.

OpenBLAS picks a kernel family for the processor it runs on; forcing another
(``OPENBLAS_CORETYPE``) stands in for another machine. The radiation kernel,
the wave force and a short `simulate` of the paper's example, and the wave
harmonics of an oblique sea, are compared bit for bit across families this
processor can run.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from vlfs.errors import InputError
from vlfs.ordered import weighted_sum

PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"

PROBE = f"""
import hashlib, json, warnings
import numpy as np
from vlfs import simulate
from vlfs.scenario import Scenario
from vlfs.scenario_model import ScenarioModel

warnings.simplefilter("ignore", UserWarning)
case = (
    Scenario.from_toml({str(PAPER)!r})
    .with_heading(0.0)
    .without_impacts()
    .with_keys(solver={{"memory": 20.0}}, time={{"duration": 30.0}})
)
model = ScenarioModel.of(case)
data = simulate(case)
oblique = case.with_heading(75.0)
harmonics = ScenarioModel.of(oblique).harmonics(oblique.waves())
digest = lambda a: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
print(json.dumps({{
    "kernel": digest(model.arrays["kernel"]),
    "wave_force": digest(model.wave_force(case.time.samples(), case.waves())),
    "connector_force": digest(data["connector_force"].values),
    "connector_displacement": digest(data["connector_displacement"].values),
    "harmonics_75": digest(np.concatenate([np.ravel(h) for h in harmonics])),
}}))
"""

# Kernel families with and without fused multiply-adds that every x86_64
# processor with AVX can run.
CORETYPES = ("Prescott", "Sandybridge", "Haswell")


def uses_openblas() -> bool:
    blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    return "openblas" in str(blas.get("name", "")).lower()


def probe(coretype: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if coretype is not None:
        env["OPENBLAS_CORETYPE"] = coretype
    done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or not uses_openblas(),
    reason="OpenBLAS's x86_64 kernel families",
)
def test_realisation_is_bitwise_the_same_under_every_blas_kernel():
    default = probe(None)
    for coretype in CORETYPES:
        assert probe(coretype) == default, coretype


def test_weighted_sum_adds_the_terms_in_order():
    rng = np.random.default_rng(7)
    weights, values = rng.normal(size=(3, 40)), rng.normal(size=(40, 2)) * 1e3
    got = weighted_sum(weights, values)
    for i in range(3):
        for j in range(2):
            total = 0.0
            for k in range(40):
                total += float(weights[i, k]) * float(values[k, j])
            assert got[i, j] == total
    assert np.allclose(got, weights @ values, rtol=1e-12, atol=1e-9)
    exact = [math.fsum(weights[0] * values[:, j]) for j in range(2)]
    assert np.allclose(got[0], exact, rtol=1e-12, atol=1e-9)


def test_weighted_sum_refuses_shapes_that_do_not_meet_and_non_finite_entries():
    with pytest.raises(InputError, match="values"):
        weighted_sum(np.ones((2, 3)), np.ones((4, 1)))
    with pytest.raises(InputError, match="weights"):
        weighted_sum(np.ones(3), np.ones((3, 1)))
    with pytest.raises(InputError, match="values"):
        weighted_sum(np.ones((2, 3)), np.array([[1.0], [np.nan], [1.0]]))
