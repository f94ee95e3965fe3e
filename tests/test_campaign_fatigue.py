"""Per-seed rainflow fatigue of campaigns (``montecarlo(fatigue=...)``): the engine's
reversals count as the history does, the damage is history_fatigue's of the kept
history, memory does not hold histories, resume and Dask give the same bits, and
bad input is refused by name."""

from __future__ import annotations

import os

import numpy as np
import pytest
import rainflow
from test_montecarlo import irregular_chain
from vlfs.engine import reversals
from vlfs.errors import InputError
from vlfs.fatigue import YEAR, FatigueDetail, SNCurve, history_fatigue
from vlfs.montecarlo import montecarlo
from vlfs.scenario import Scenario

pytestmark = pytest.mark.filterwarnings("ignore:.*dropped 3 lowest frequencies:UserWarning")

#: A D curve in seawater with a stress per load of every direction (Pa/N): a few
#: hundred kN of connector load make tens of MPa.
TABLE = """
[fatigue]
curve = "D"
design_life = 20
reference_cycles = 2e6
[fatigue.stress_per_load]
AB = [40.0, 30.0, 20.0]
BC = [40.0, 40.0, 40.0]
"""


@pytest.fixture
def chain(tmp_path) -> Scenario:
    """The irregular sphere chain with an impact and a [fatigue] table."""
    path = irregular_chain(tmp_path, impact=True)
    path.write_text(path.read_text() + TABLE)
    return Scenario.from_toml(path)


def library_count(series: np.ndarray) -> list[tuple[float, float]]:
    return rainflow.count_cycles(series)


@pytest.mark.parametrize("seed", range(6))
def test_rainflow_of_the_engines_reversals_is_rainflow_of_the_series_exactly(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 4000))
    series = np.cumsum(rng.normal(size=n))
    if seed % 2:  # plateaus, repeated turning values, a flat start and end
        series = np.round(series * 2) / 2
        series[:5] = series[0]
        series[-5:] = series[-1]
    if seed == 4:  # loads of 1e-160: products of differences underflow
        series = series * 1e-160
    points = reversals(series)
    expected = [x for _, x in rainflow.reversals(series)]
    assert points.tobytes() == np.array(expected).tobytes()
    assert len(points) < n or n < 4
    if seed == 4:
        # there rainflow's count of its own reversals is not its count of the series
        assert library_count(np.array(expected)) != library_count(series)
        return
    counted = library_count(series)
    assert library_count(points) == counted
    ranges, counts = np.array(counted).T
    got, got_counts = np.array(library_count(points)).T
    assert got.tobytes() == ranges.tobytes() and got_counts.tobytes() == counts.tobytes()


def test_reversals_of_short_and_constant_series():
    assert reversals([1.0]).size == 0
    assert reversals([2.0, 2.0]).tolist() == [2.0, 2.0]
    assert reversals([0.0, 0.0, 1.0, 0.0]).tolist() == [0.0, 1.0, 0.0]
    with pytest.raises(InputError, match="series"):
        reversals([0.0, np.nan, 1.0])
    with pytest.raises(InputError, match="hysteresis"):
        reversals([0.0, 1.0], hysteresis=-1.0)


def test_a_hysteresis_leaves_out_the_small_cycles():
    rng = np.random.default_rng(3)
    series = np.cumsum(rng.normal(size=5000))
    h = 2.0
    full = library_count(reversals(series))
    kept = library_count(reversals(series, hysteresis=h))
    assert all(r > h for r, _ in kept)
    assert sum(n for _, n in kept) < sum(n for _, n in full)
    # the large cycles' damage stays (m = 3): within 1% of the lossless count's
    moment = [sum(n * r**3 for r, n in c if r > 4 * h) for c in (full, kept)]
    assert moment[1] == pytest.approx(moment[0], rel=0.01)


def test_seed_damage_is_history_fatigue_of_the_kept_history_bitwise(chain):
    campaign = montecarlo(chain, 3, fatigue=True, histories=[0, 2], progress=False)
    detail = FatigueDetail.from_table(chain.fatigue)
    after = campaign.attrs["statistics_after_s"]
    record = campaign.attrs["fatigue_record_s"]
    for case in ("waves", "waves+impact"):
        for seed in (0, 2):
            force = campaign.connector_force.sel(case=case, history_seed=seed)
            counted = history_fatigue(force.sel(time=slice(after - 1e-9, None)), detail)
            assert counted.attrs["record_s"] == record
            got = campaign.sel(case=case, seed=seed)
            for name, want in (
                ("record_damage", "record_damage"),
                ("fatigue_cycles", "cycles"),
            ):
                assert got[name].values.tobytes() == counted[want].values.tobytes(), name
            # the range moment gives history_fatigue's damage-equivalent load
            annual = got.record_range_moment.values * (YEAR / record)
            equivalent = (detail.design_life * annual / detail.reference_cycles) ** (
                1 / detail.slope
            )
            assert equivalent.tobytes() == counted.damage_equivalent_load.values.tobytes()
    damage = campaign.record_damage
    assert np.all(damage > 0)
    # the impact adds damage; seeds differ
    assert np.all(damage.sel(case="waves+impact") >= damage.sel(case="waves") * (1 - 1e-12))
    assert (
        damage.sel(seed=0, case="waves").values.tobytes()
        != damage.sel(seed=1, case="waves").values.tobytes()
    )
    mean = damage.mean("seed")
    np.testing.assert_array_equal(campaign.mean_record_damage, mean)
    np.testing.assert_allclose(
        campaign.record_damage_standard_error, damage.std("seed", ddof=1) / np.sqrt(3)
    )
    np.testing.assert_allclose(campaign.annual_damage, mean * YEAR / record, rtol=1e-15)
    np.testing.assert_allclose(campaign.fatigue_life, 1 / campaign.annual_damage, rtol=1e-15)
    assert campaign.annual_damage.attrs["units"] == "1/year"
    assert campaign.damage_equivalent_load.attrs["units"] == "N"
    assert campaign.attrs["sn_curve"] == "D (seawater-cp)"


def resident_growth(run) -> int:
    """How far (bytes) the resident memory of this process rose above where it was
    while ``run()`` ran, sampled every 5 ms: Rust's allocations too, which
    tracemalloc does not see."""
    import threading
    import time

    def resident() -> int:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    samples: list[int] = []
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            samples.append(resident())
            time.sleep(0.005)

    before = resident()
    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        run()
    finally:
        done.set()
        watcher.join()
    return max(samples + [resident()]) - before


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads /proc/self/statm")
def test_fatigue_memory_holds_no_history(tmp_path):
    # Over a long record the fatigue's reversals (about 2 a cycle) add little to the
    # campaign's memory, where keeping the 8 seeds' histories adds them whole.
    path = irregular_chain(tmp_path)
    path.write_text(path.read_text().replace("dt = 0.05", "dt = 0.1") + TABLE)
    scenario = Scenario.from_toml(path)
    duration = 8000.0

    def campaign(**options) -> None:
        montecarlo(scenario, 8, duration=duration, batch=8, threads=1, progress=False, **options)

    montecarlo(scenario, 8, duration=300.0, batch=8, threads=1, progress=False, fatigue=True)
    resident_growth(campaign)  # the allocator's pools grown once
    fatigue = resident_growth(lambda: campaign(fatigue=True))
    histories = resident_growth(lambda: campaign(histories=range(8)))
    held = 8 * 8.0 * (round(duration / 0.1) + 1) * 6  # the 8 seeds' output histories
    assert histories > 0.5 * held, "the measure sees the engine's memory"
    assert fatigue < 0.2 * held, (fatigue, histories, held)


def test_fatigue_chunks_resume_and_run_on_dask_to_the_same_bits(chain, tmp_path):
    from dask.distributed import Client, LocalCluster

    waves = chain.without_impacts()
    store = tmp_path / "store"
    first = montecarlo(waves, 4, batch=2, fatigue=True, store=store, progress=False)
    again = montecarlo(waves, 4, batch=2, fatigue=True, store=store, progress=False)
    assert again.attrs["seeds_from_store"] == 4
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        remote = montecarlo(waves, 4, batch=2, fatigue=True, client=client, progress=False)
    for name in ("record_damage", "record_range_moment", "fatigue_cycles", "annual_damage"):
        assert first[name].values.tobytes() == again[name].values.tobytes(), name
        assert first[name].values.tobytes() == remote[name].values.tobytes(), name
    # a store of the campaign without fatigue is another campaign's
    with pytest.raises(InputError, match="belongs to another campaign"):
        montecarlo(waves, 4, batch=2, store=store, progress=False)


def test_campaign_fatigue_is_written_to_netcdf(chain, tmp_path):
    campaign = montecarlo(chain.without_impacts(), 2, fatigue=True, progress=False)
    path = tmp_path / "c.nc"
    campaign.to_netcdf(path, engine="h5netcdf")
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as read:
        assert read.record_damage.values.tobytes() == campaign.record_damage.values.tobytes()
        assert read.record_range_moment.attrs["units"] == "N^3"


def test_bad_fatigue_input_is_refused_by_name(tmp_path, chain):
    plain = Scenario.from_toml(irregular_chain(tmp_path / "plain"))
    with pytest.raises(InputError, match=r"chain\.toml: fatigue is asked for .* no \[fatigue\]"):
        montecarlo(plain, 1, fatigue=True, progress=False)
    partial = FatigueDetail(SNCurve.dnv("D"), {"AB": (1.0, 1.0, 1.0)})
    with pytest.raises(InputError, match=r"stress_per_load.*\['BC'\]"):
        montecarlo(chain, 1, fatigue=partial, progress=False)
    with pytest.raises(InputError, match="hysteresis must be a finite number >= 0"):
        montecarlo(chain, 1, fatigue=True, hysteresis=-1.0, progress=False)
    with pytest.raises(InputError, match="hysteresis is the fatigue's"):
        montecarlo(chain, 1, hysteresis=1.0, progress=False)
    with pytest.raises(InputError, match="fatigue must be True"):
        montecarlo(chain, 1, fatigue="yes", progress=False)  # type: ignore[arg-type]


def test_the_command_counts_the_fatigue_of_a_scenario_with_a_fatigue_table(chain, tmp_path):
    from test_cli import refused, run_cli

    out = tmp_path / "c.nc"
    done = run_cli(
        "montecarlo", str(chain.source), "--seeds", "2", "--duration", "120", "-o", str(out),
        "--design-life", "30",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "rainflow fatigue of the seeds' records" in done.stdout
    assert "over a 30-year design life" in done.stdout
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as data:
        assert data.record_damage.sizes["seed"] == 2 and data.attrs["design_life_years"] == 30
    done = run_cli(
        "montecarlo", str(chain.source), "--seeds", "2", "--duration", "120", "-o", str(out),
        "--hysteresis", "-5",
    )  # fmt: skip
    assert refused(done, "hysteresis must be a finite number >= 0")
    # Rainflow counts the records: the spectral stress-range distribution is no option.
    done = run_cli("montecarlo", str(chain.source), "--seeds", "2", "--method", "dirlik")
    assert refused(done, "unrecognized arguments: --method")


def test_a_nonlinear_campaigns_impact_case_counts_its_own_run(tmp_path):
    # With a law, the waves+impact case is a run of its own (no superposition):
    # its fatigue is that of its own history.
    path = irregular_chain(tmp_path, impact=True)
    law = 'law = { x = { type = "bilinear", stiffness_beyond = 4e6, yield_displacement = 0.05 } }\n'
    damping = "damping = [2e5, 2e5, 2e5]\n"
    path.write_text(path.read_text().replace(damping, damping + law, 1) + TABLE)
    scenario = Scenario.from_toml(path)
    campaign = montecarlo(scenario, 2, duration=120.0, fatigue=True, histories=[1], progress=False)
    detail = FatigueDetail.from_table(scenario.fatigue)
    after = campaign.attrs["statistics_after_s"]
    for case in ("waves", "waves+impact"):
        force = campaign.connector_force.sel(case=case, history_seed=1)
        counted = history_fatigue(force.sel(time=slice(after - 1e-9, None)), detail)
        got = campaign.record_damage.sel(case=case, seed=1)
        assert got.values.tobytes() == counted.record_damage.values.tobytes(), case
    waves, impact = (campaign.record_damage.sel(case=c) for c in ("waves", "waves+impact"))
    assert not np.array_equal(waves.values, impact.values)


def test_a_campaigns_hysteresis_drops_small_cycles_and_keeps_the_damage(chain):
    waves = chain.without_impacts()
    lossless = montecarlo(waves, 2, duration=300.0, fatigue=True, progress=False)
    h = 1e-3 * float(lossless["std"].max())  # N
    filtered = montecarlo(waves, 2, duration=300.0, fatigue=True, hysteresis=h, progress=False)
    assert filtered.attrs["fatigue_hysteresis_N"] == h
    assert np.all(filtered.fatigue_cycles <= lossless.fatigue_cycles)
    assert np.any(filtered.fatigue_cycles < lossless.fatigue_cycles)
    # the loads with ranges far above h keep their damage
    large = lossless["std"] > 100 * h
    assert int(large.sum()) >= 4
    np.testing.assert_allclose(
        filtered.record_damage.where(large), lossless.record_damage.where(large), rtol=0.02
    )
