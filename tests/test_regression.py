"""The results of the shipped and test scenarios against a stored baseline.

``tests/data/regression/golden.npz`` holds every fifth sample of the connector
loads and motions of ``examples/paper.toml`` (0 and 75 deg, waves and waves +
impact), of the same with generalized-alpha and with the state-space fit, of
two campaigns, and of the test scenarios, as computed before the scenario and
engine models were typed (``make_golden.py`` beside it says how), but for the
state-space single runs (the run and a campaign's impact response), which have
since become a campaign seed's arithmetic (``update_state_space_run.py``:
round-off, 1.1e-9 of scale at most; the seeds' own statistics unchanged). Each output
must match to 1e-12 of its largest magnitude over the whole array (so a load
that is round-off at one heading is held to the scale it has at the other).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from vlfs.load_cases import run_load_cases
from vlfs.montecarlo import montecarlo
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

ROOT = Path(__file__).parent.parent
GOLDEN = np.load(Path(__file__).parent / "data" / "regression" / "golden.npz")
EVERY = 5
# The paper's sea reaches 5 rad/s, its database 2.5 rad/s; the sphere's database
# has NaN at its lowest frequencies: both are reported on reading, and known here.
pytestmark = [
    pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning"),
    pytest.mark.filterwarnings("ignore:.*lowest frequencies with NaN coefficients:UserWarning"),
]
RELATIVE = 1e-12


def assert_matches(name: str, got: np.ndarray) -> None:
    """``got`` equals the baseline ``name`` to ``RELATIVE`` of the largest magnitude
    of each trailing component (connector and direction, or module and DOF)."""
    want = GOLDEN[name]
    assert got.shape == want.shape, f"{name}: shape {got.shape}, stored {want.shape}"
    axes = tuple(range(want.ndim - 2))
    scale = np.max(np.abs(want), axis=axes)
    error = np.max(np.abs(got - want), axis=axes)
    assert np.all(error <= RELATIVE * scale), (
        f"{name}: largest error / scale {np.max(error / np.where(scale > 0, scale, 1)):.3g}"
    )


def paper_variant(replace: tuple[str, str] | None = None) -> Scenario:
    text = (ROOT / "examples" / "paper.toml").read_text()
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace, 1)
    return Scenario.from_text(text, folder=ROOT / "examples", source="paper.toml")


def ordered(data, *dims: str) -> np.ndarray:
    return data.transpose(*dims).values


def test_the_papers_study_is_unchanged():
    study = run_load_cases(paper_variant())
    force = ordered(study.connector_force, "heading", "case", "time", "connector", "direction")
    motion = ordered(study.motion, "heading", "case", "time", "module", "dof")
    assert_matches("paper_connector_force", force[:, :, ::EVERY])
    assert_matches("paper_motion", motion[:, :, ::EVERY])


def test_generalized_alpha_is_unchanged():
    scenario = paper_variant(('scheme = "newmark"', 'scheme = "generalized-alpha"\nrho_inf = 0.5'))
    data = simulate(scenario.with_heading(75.0))
    assert_matches("alpha_connector_force", data.connector_force.values[::EVERY])


def test_the_state_space_fit_is_unchanged():
    scenario = paper_variant(("[solver]", '[solver]\nradiation = "state-space"'))
    data = simulate(scenario.with_heading(0.0))
    assert_matches("statespace_connector_force", data.connector_force.values[::EVERY])
    campaign = montecarlo(scenario.with_heading(0.0), 2, duration=100.0, progress=False)
    for name in ("max", "min", "mean", "std"):
        assert_matches(f"statespace_campaign_{name}", campaign[name].values)


def test_a_campaign_is_unchanged():
    campaign = montecarlo(
        paper_variant().with_heading(75.0),
        4,
        duration=200.0,
        histories=[1],
        peaks=3,
        progress=False,
    )
    for name in ("max", "min", "mean", "std"):
        assert_matches(f"campaign_{name}", campaign[name].values)
    assert np.array_equal(campaign["cycles"].values, GOLDEN["campaign_cycles"])
    # (case, seed, connector, direction, rank): NaN where a record has fewer cycles
    peaks, want = campaign["peaks"].values, GOLDEN["campaign_peaks"]
    assert np.array_equal(np.isnan(peaks), np.isnan(want))
    scale = np.nanmax(np.abs(want), axis=(0, 1, 4))[None, None, :, :, None]
    assert np.all(np.nan_to_num(np.abs(peaks - want)) <= RELATIVE * scale)
    assert_matches("campaign_history", campaign.connector_force.values[:, :, ::EVERY])


@pytest.mark.parametrize("name", ["sphere_chain", "rm3_regular_cic"])
def test_the_test_scenarios_are_unchanged(name):
    key = {"sphere_chain": "sphere", "rm3_regular_cic": "rm3"}[name]
    data = run_load_cases(Scenario.from_toml(ROOT / "tests" / "scenarios" / f"{name}.toml"))
    force = ordered(data.connector_force, "heading", "case", "time", "connector", "direction")
    motion = ordered(data.motion, "heading", "case", "time", "module", "dof")
    assert_matches(f"{key}_connector_force", force[:, :, ::EVERY])
    assert_matches(f"{key}_motion", motion[:, :, ::EVERY])
