"""Time-domain long-term cells (``longterm(method="time-domain")``): the mix of
single cells, agreement with the spectral model where the model is linear, the
store, Dask, and the nonlinear model's choice and refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_longterm import CELLS, DETAIL
from test_montecarlo import irregular_chain
from vlfs.errors import InputError
from vlfs.longterm import YEAR, longterm
from vlfs.longterm_time import gumbel_fits
from vlfs.scenario import Scenario
from vlfs.site import SiteTable

pytestmark = pytest.mark.filterwarnings("ignore:.*dropped 3 lowest frequencies:UserWarning")

#: Short records and few seeds: what the mixing of cells is tested on.
QUICK = {"method": "time-domain", "seeds": 6, "duration": 160.0, "threads": 2}
#: A stiffening joint in x of the first connector: a nonlinear model.
LAW = 'law = { x = { type = "bilinear", stiffness_beyond = 4e6, yield_displacement = 0.05 } }\n'


@pytest.fixture
def chain(tmp_path: Path) -> Scenario:
    return Scenario.from_toml(irregular_chain(tmp_path))


def nonlinear_chain(folder: Path) -> Scenario:
    path = irregular_chain(folder)
    damping = "damping = [2e5, 2e5, 2e5]\n"
    path.write_text(path.read_text().replace(damping, damping + LAW, 1))
    return Scenario.from_toml(path)


def one_cell(hs: float, tp: float) -> SiteTable:
    return SiteTable(cells=((hs, tp, 1.0),))


def test_three_cells_are_the_probability_weighted_mix_of_single_cells(chain):
    mixed = longterm(chain, SiteTable(cells=CELLS), fatigue=DETAIL, **QUICK)
    singles = [longterm(chain, one_cell(h, t), fatigue=DETAIL, **QUICK) for h, t, _ in CELLS]
    p = np.array([w for *_, w in CELLS])
    assert mixed.attrs["method"] == "time-domain" and mixed.sizes["seed"] == 6
    for k, single in enumerate(singles):  # each cell is its campaign, bitwise
        for name in ("record_maximum", "record_damage", "gumbel_location", "gumbel_scale"):
            assert (
                mixed[name].isel(cell=k).values.tobytes()
                == single[name].isel(cell=0).values.tobytes()
            ), name
    damage = sum(w * s.annual_damage.values for w, s in zip(p, singles, strict=True))
    np.testing.assert_allclose(mixed.annual_damage.values, damage, rtol=1e-13)
    np.testing.assert_allclose(mixed.fatigue_life.values, 1 / damage, rtol=1e-13)
    error = np.sqrt(
        sum(
            w**2 * s.annual_damage_standard_error.values**2 for w, s in zip(p, singles, strict=True)
        )
    )
    np.testing.assert_allclose(mixed.annual_damage_standard_error.values, error, rtol=1e-13)
    np.testing.assert_allclose(mixed.damage_contribution.sum("cell"), 1.0, rtol=1e-13)
    # the N-year load: the single cells' record-maximum laws, mixed, exceeded once
    mu = np.stack([s.gumbel_location.isel(cell=0).values for s in singles])
    beta = np.stack([s.gumbel_scale.isel(cell=0).values for s in singles])
    records = mixed.records_per_year.values
    for years in mixed.years.values:
        level = mixed.long_term_load.sel(years=years).values
        rate = np.tensordot(p, np.exp(-(level - mu) / beta), axes=1)
        np.testing.assert_allclose(rate * years * records, 1.0, rtol=1e-9)
        for q in mixed["quantile"].values:
            level = mixed.long_term_load_quantile.sel(years=years, quantile=q).values
            rate = np.tensordot(p, np.exp(-(level - mu) / beta), axes=1)
            np.testing.assert_allclose(np.exp(-rate * years * records), q, rtol=1e-9)
    # a record's maximum above each level: the cells' chances, weighted
    levels = mixed.exceedance_level.values
    chance = -np.expm1(-np.exp(-(levels[None] - mu[:, None]) / beta[:, None]))  # 1 - F_c
    np.testing.assert_allclose(
        mixed.exceedance_probability.values, np.tensordot(p, chance, axes=1), rtol=1e-12
    )
    assert np.all(mixed.long_term_load.values > mixed.record_maximum.max(("cell", "seed")).values)
    # the other way: the single cells' minima's laws, mixed, fallen below once
    low = [gumbel_fits(-s.record_minimum.isel(cell=0).values) for s in singles]
    mu_low, beta_low = (np.stack(part) for part in zip(*low, strict=True))
    for years in mixed.years.values:
        level = -mixed.long_term_minimum.sel(years=years).values
        rate = np.tensordot(p, np.exp(-(level - mu_low) / beta_low), axes=1)
        np.testing.assert_allclose(rate * years * records, 1.0, rtol=1e-9)
    assert np.all(
        mixed.long_term_minimum.values < mixed.record_minimum.min(("cell", "seed")).values
    )
    # a single cell's standard error of its N-year load: the textbook return level's
    single = singles[1]
    for years in single.years.values:
        y = np.log(years * records)  # records in the return period, ln
        beta = single.gumbel_scale.isel(cell=0).values
        want = beta * np.sqrt((1.10866 + 0.51404 * y + 0.60793 * y**2) / 6)
        got = single.long_term_load_standard_error.sel(years=years).values
        np.testing.assert_allclose(got, want, rtol=1e-6)
    # cells are independent: their own seeds, the same in any site
    assert not np.array_equal(mixed.record_maximum[0], mixed.record_maximum[1])


def test_time_domain_agrees_with_spectral_for_the_linear_model(tmp_path):
    # 160 components: a sea close to Gaussian (40 give lighter tails than the
    # spectral model's). 24 seeds of 600 s in each of two cells, the return period
    # that many records. The N-year load within 3 of its standard errors (the
    # Gumbel fits'), the variance within 3.5 standard errors of the seeds' mean,
    # the damage within 3 standard errors and Dirlik's 10% of rainflow. Over the
    # scenario seeds 1 to 6 the largest of the six loads' |gap| / error was 2.6
    # (N-year loads) and 3.3 (variances), and rainflow's damage 0 to 12% below
    # Dirlik's.
    path = irregular_chain(tmp_path)
    path.write_text(path.read_text().replace("components = 40", "components = 160"))
    chain = Scenario.from_toml(path)
    site = SiteTable(cells=((2.0, 7.0, 0.6), (3.0, 8.0, 0.4)))
    seeds, record = 24, 600.0
    years = seeds * record / YEAR
    timed = longterm(
        chain,
        site,
        fatigue=DETAIL,
        years=(years,),
        method="time-domain",
        seeds=seeds,
        duration=chain.time.ramp + record,
        threads=2,
    )
    spectral = longterm(chain, site, fatigue=DETAIL, years=(years,))
    assert timed.attrs["record_s"] == pytest.approx(record)
    error = timed.long_term_load_standard_error.values[0]
    gap = timed.long_term_load.values[0] - spectral.long_term_load.values[0]
    assert np.all(np.abs(gap) < 3 * error), gap / error
    variance = timed.record_std**2
    mean = variance.mean("seed")
    spread = variance.std("seed", ddof=1) / np.sqrt(seeds)
    want = spectral.connector_force_std**2
    assert np.all(np.abs(mean - want) < 3.5 * spread), ((mean - want) / spread).values
    gap = timed.annual_damage - spectral.annual_damage
    allowed = 3 * timed.annual_damage_standard_error + 0.10 * spectral.annual_damage
    assert np.all(np.abs(gap) < allowed), (gap / spectral.annual_damage).values


def test_cells_resume_from_the_store(chain, tmp_path):
    store = tmp_path / "cells"
    site = SiteTable(cells=CELLS[:2])
    first = longterm(chain, site, fatigue=DETAIL, store=store, **QUICK)
    again = longterm(chain, site, fatigue=DETAIL, store=store, **QUICK)
    assert first.attrs["cells_from_store"] == 0 and again.attrs["cells_from_store"] == 2
    for name in first.data_vars:
        assert first[name].values.tobytes() == again[name].values.tobytes(), name
    # other seeds are other cells; the spectral cells are others too
    other = longterm(chain, site, fatigue=DETAIL, store=store, **{**QUICK, "seeds": 7})
    assert other.attrs["cells_from_store"] == 0 and other.sizes["seed"] == 7
    assert longterm(chain, site, store=store).attrs["cells_from_store"] == 0


def test_time_domain_cells_on_a_dask_cluster_are_bitwise_the_threaded_ones(chain):
    from dask.distributed import Client, LocalCluster

    site = SiteTable(cells=CELLS)
    threaded = longterm(chain, site, fatigue=DETAIL, **QUICK)
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        remote = longterm(chain, site, fatigue=DETAIL, client=client, **QUICK)
    assert sorted(remote.data_vars) == sorted(threaded.data_vars)
    differ = [
        name
        for name in threaded.data_vars
        if remote[name].values.tobytes() != threaded[name].values.tobytes()
    ]
    assert not differ, [
        (n, float(abs(remote[n] - threaded[n]).max() / abs(threaded[n]).max())) for n in differ
    ]


def test_a_nonlinear_model_runs_in_the_time_domain_and_spectral_is_refused(tmp_path):
    scenario = nonlinear_chain(tmp_path)
    site = one_cell(3.0, 8.0)
    with pytest.raises(InputError, match=r"chain\.toml:\d+: .*law.*use the time domain"):
        longterm(scenario, site, method="spectral")
    auto = longterm(scenario, site, seeds=5, duration=160.0, fatigue=DETAIL, threads=2)
    assert auto.attrs["method"] == "time-domain"
    assert np.all(np.isfinite(auto.long_term_load)) and np.all(auto.annual_damage > 0)
    # the law changes the loads: not the linear chain's
    linear = longterm(
        Scenario.from_toml(irregular_chain(tmp_path / "linear")),
        site,
        seeds=5,
        duration=160.0,
        method="time-domain",
        threads=2,
    )
    assert not np.array_equal(auto.record_maximum.values, linear.record_maximum.values)


def test_bad_time_domain_arguments_are_refused(chain):
    site = one_cell(2.0, 7.0)
    with pytest.raises(InputError, match="method must be one of"):
        longterm(chain, site, method="montecarlo")
    with pytest.raises(InputError, match="seeds must be an int >= 5"):
        longterm(chain, site, method="time-domain", seeds=4)
    with pytest.raises(InputError, match=r"duration must exceed the ramp \(60 s\)"):
        longterm(chain, site, method="time-domain", duration=60.0)
    with pytest.raises(InputError, match="hysteresis = 5.0 filters the time-domain fatigue"):
        longterm(chain, site, method="spectral", hysteresis=5.0)
    with pytest.raises(InputError, match="law = 'rice' is the short-term law of spectral cells"):
        longterm(chain, site, method="time-domain", law="rice")
    with pytest.raises(InputError, match="radiation = 'kernel' is the radiation of spectral"):
        longterm(chain, site, method="time-domain", radiation="kernel")
    with pytest.raises(InputError, match=r"radiation must be one of \('database', 'kernel'\)"):
        longterm(chain, site, method="time-domain", radiation="wamit")


def test_the_command_runs_time_domain_cells_and_writes_their_figures(tmp_path):
    from test_cli import refused, run_cli

    scenario = nonlinear_chain(tmp_path)
    site = tmp_path / "site.toml"
    site.write_text("[site]\ncells = [[1.5, 6.0, 0.6], [3.0, 8.0, 0.4]]\n")
    out = tmp_path / "out" / "lt.nc"
    done = run_cli(
        "longterm", str(scenario.source), "--site", str(site), "-o", str(out), "--years", "1",
        "--seeds", "5", "--duration", "160", "--stress-per-load", "20", "5", "10",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "5 seeds of 100 s a cell, Gumbel record maxima" in done.stdout
    assert "life" in done.stdout
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as data:
        assert data.attrs["method"] == "time-domain"
        assert data.record_maximum.sizes == {"cell": 2, "seed": 5, "connector": 2, "direction": 3}
    for name in ("contributions", "exceedance"):
        assert (tmp_path / "out" / f"lt_{name}.png").stat().st_size > 10_000
    done = run_cli(
        "longterm", str(scenario.source), "--site", str(site), "-o", str(out),
        "--analysis", "spectral",
    )  # fmt: skip
    assert refused(done, "--analysis time-domain")
    # spectral fatigue's --method, for time-domain cells: chosen (auto) or asked for
    for analysis in ("auto", "time-domain"):
        done = run_cli(
            "longterm", str(scenario.source), "--site", str(site), "-o", str(out),
            "--analysis", analysis, "--method", "narrow-band",
        )  # fmt: skip
        assert refused(done, "--method narrow-band is the stress-range distribution of spectral")


def test_spectral_fatigue_of_a_nonlinear_scenario_is_refused_not_run_in_time(tmp_path):
    from test_cli import refused, run_cli

    scenario = nonlinear_chain(tmp_path)
    out = tmp_path / "f.nc"
    done = run_cli(
        "fatigue", str(scenario.source), "--stress-per-load", "20", "5", "10", "-o", str(out)
    )
    assert refused(done, "use the time domain"), done.stderr
