"""The paper's findings (Gu et al. 2015, section 4), on the shipped example.

examples/paper.toml on the shipped database of the paper's module;
docs/user_guide/paper_example.md puts the peak numbers next to the paper's and
explains the differences.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from vlfs.load_cases import run_load_cases
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"
# The sea's 50 components reach 5 rad/s, the database 2.5 rad/s: the reader says
# that the 25 components above it get no excitation (they carry 0.3% of m0).
pytestmark = pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")


@pytest.fixture(scope="module")
def study() -> xr.Dataset:
    return run_load_cases(Scenario.from_toml(PAPER)).connector_force / 1e6  # MN


def impact_part(force: xr.DataArray) -> xr.DataArray:
    return force.sel(case="waves+impact") - force.sel(case="waves")


def test_at_0_deg_waves_give_no_y_load(study):
    waves = study.sel(heading=0.0, case="waves")
    assert float(np.abs(waves.sel(direction="y")).max()) <= 1e-6 * float(
        np.abs(waves.sel(direction="x")).max()
    )


def test_a_rectangular_pulse_from_50_to_53_s(study):
    pulse = impact_part(study.sel(heading=0.0, connector="C1", direction="y"))
    assert float(np.abs(pulse.sel(time=slice(0, 49.99))).max()) == 0.0
    plateau = pulse.sel(time=slice(50.5, 52.9))
    # A plateau (the 1e8 N shared out through the stiff joints) with ringing on it.
    assert abs(float(plateau.mean())) > 10.0
    assert float(plateau.std()) < 0.3 * abs(float(plateau.mean()))
    assert abs(float(pulse.sel(time=50.0))) > 5.0


def test_c1_pulse_exceeds_c2_in_y_and_z(study):
    plateau = impact_part(study.sel(heading=0.0)).sel(time=slice(50.5, 52.9)).mean("time")
    for direction in ("y", "z"):
        c1 = abs(float(plateau.sel(connector="C1", direction=direction)))
        c2 = abs(float(plateau.sel(connector="C2", direction=direction)))
        assert c1 > 1.5 * c2, (direction, c1, c2)


def ringing(force: xr.DataArray) -> float:
    """Standard deviation (MN) after the pulse of what a 1 s moving average removes."""
    after = force.sel(time=slice(54.0, 100.0))
    smooth = after.rolling(time=21, center=True).mean()
    return float((after - smooth).std())


def test_high_frequency_ringing_after_the_pulse_that_generalized_alpha_damps(study):
    scenario = Scenario.from_toml(PAPER).with_heading(0.0)
    scenario = scenario.with_keys(solver={"scheme": "generalized-alpha", "rho_inf": 0.5})
    damped = run_load_cases(scenario).connector_force.sel(heading=0.0) / 1e6
    for direction in ("y", "z"):
        newmark = ringing(impact_part(study.sel(heading=0.0, connector="C1", direction=direction)))
        alpha = ringing(impact_part(damped.sel(connector="C1", direction=direction)))
        assert newmark > 0.5, (direction, newmark)
        assert alpha < 0.5 * newmark, (direction, newmark, alpha)


def test_at_75_deg_waves_alone_load_the_connectors_in_y(study):
    waves = study.sel(heading=75.0, case="waves")
    y = float(np.abs(waves.sel(direction="y")).max())
    assert y > 0.05 * float(np.abs(waves.sel(direction="x")).max())


def test_folded_memory_tail_stops_the_unmoored_chain_drifting_away_in_a_long_storm():
    # The 60-s truncated kernel leaves the memory's zero-frequency surge damping
    # slightly negative: without the fold the free surge of the unmoored chain
    # grows exponentially (e-folding in about 9 minutes); with it, it drifts slowly
    # and the connector loads stay stationary over an hour.
    base = Scenario.from_toml(PAPER).with_heading(0.0).without_impacts()
    base = base.with_keys(time={"duration": 3600.0}, solver={"memory": 60.0})
    runs = {}
    for fold in (True, False):
        scenario = base.with_keys(solver={"fold_memory_tail": fold})
        runs[fold] = simulate(scenario)
    t = runs[True].time.values
    surge = {k: np.abs(r.motion.sel(module="M1", dof="surge").values) for k, r in runs.items()}
    assert surge[True].max() < 50.0
    assert surge[False][t > 3000].max() > 20 * surge[True][t > 3000].max()
    load = runs[True].connector_force.sel(connector="C1", direction="z").values
    early, late = load[(t > 100) & (t < 700)].std(), load[t > 3000].std()
    assert abs(late / early - 1) < 0.1


def test_the_five_modules_keep_bitwise_identical_kernels_after_folding():
    # The engine convolves identical uncoupled modules together only when their
    # kernel blocks are bitwise equal; folding the tail must not break that.
    from vlfs.scenario_model import model_arrays

    scenario = Scenario.from_toml(PAPER).with_heading(0.0)
    kernel = model_arrays(scenario.structure(), scenario)["kernel"]
    first = kernel[:, :6, :6]
    for k in range(1, 5):
        assert np.array_equal(kernel[:, 6 * k : 6 * k + 6, 6 * k : 6 * k + 6], first), k


def test_a_three_hour_oblique_storm_on_the_shipped_example_stays_stationary():
    # With the shipped 120 s of memory the connector loads of a 3-hour storm at
    # 75 deg keep their first hour's level to the end (with 60 s, x and y grew by
    # 40% and 100% in the third hour: docs/user_guide/long_records.md).
    scenario = Scenario.from_toml(PAPER).with_heading(75.0).without_impacts()
    scenario = scenario.with_keys(time={"duration": 3 * 3600.0})
    data = simulate(scenario)
    t = data.time.values
    first, last = (t > 100) & (t < 3600), t > 3 * 3600.0 - 1800
    for direction in ("x", "y", "z"):
        load = data.connector_force.sel(connector="C1", direction=direction).values
        assert abs(load[last].std() / load[first].std() - 1) < 0.1, direction
