"""Ship collisions by contact (``[[ship]]``): the paper's bulk carrier against M1, its
momentum and energy, the load cases, and what refuses a ship."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import vlfs
from vlfs.collision_formulas import GU_2015_TABLE_1, aashto_lrfd_si
from vlfs.errors import InputError
from vlfs.load_cases import run_load_cases
from vlfs.montecarlo import montecarlo, seed_sequence
from vlfs.scenario import Scenario
from vlfs.scenario_model import ScenarioModel
from vlfs.simulate import SHIP_STATISTICS, simulate

EXAMPLES = Path(__file__).parents[1] / "examples"
SHIP = EXAMPLES / "paper_ship.toml"
# The paper's sea reaches 5 rad/s, its database 2.5 rad/s: reported on reading.
pytestmark = pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")


@pytest.fixture(scope="module")
def ship_scenario() -> Scenario:
    return Scenario.from_toml(SHIP)


@pytest.fixture(scope="module", params=[0.0, 75.0], ids=["0deg", "75deg"])
def collision(request, ship_scenario):
    scenario = ship_scenario.with_heading(request.param)
    return scenario, simulate(scenario)


def test_the_bulk_carrier_pushes_crushes_its_bow_and_separates(collision):
    scenario, data = collision
    ship = scenario.ships[0]
    force = data.ship_force.sel(ship="bulk carrier").values
    t = data.time.values
    touching = t[force > 0.0]
    # Contact about when the bow reaches the column (the module moves in the waves),
    # a crushing force at the bow's strength, and separation well before the end.
    assert abs(touching[0] - ship.contact_time) < 1.0
    assert force.max() == pytest.approx(aashto_lrfd_si(4.0, 35000.0), rel=1e-3)
    table = GU_2015_TABLE_1.values()
    assert min(table) * 1e6 <= force.max() <= max(table) * 1e6
    assert np.all(force >= 0.0) and force[-1] == 0.0 and touching[-1] < t[-1] - 10.0
    assert np.all(force[t < ship.contact_time - 1.0] == 0.0)


def test_the_contacts_impulse_and_energy_are_the_ships_loss(collision):
    scenario, data = collision
    ship = scenario.ships[0]
    mass = scenario.ship_virtual_mass(0)
    t = data.time.values
    force = data.ship_force.values[:, 0]
    velocity = data.ship_velocity.values[:, 0]
    assert velocity[0] == ship.speed
    # The scheme's trapezoid impulse is the ship's change of momentum, to round-off.
    impulse = np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(t))
    assert impulse == pytest.approx(mass * (velocity[0] - velocity[-1]), rel=1e-9)
    # Its kinetic energy went into crushing its bow and into the structure: the
    # contact force's work on the struck point.
    structure = scenario.structure()
    module = [m.name for m in scenario.modules].index(ship.module)
    along = structure.point_load(module, np.asarray(ship.position), ship.direction())
    point = data.motion.values.reshape(t.size, -1) @ along
    into_structure = np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(point))
    crushing = float(data.ship_crushing_energy.values[0])
    lost = 0.5 * mass * (velocity[0] ** 2 - velocity[-1] ** 2)
    assert crushing + into_structure == pytest.approx(lost, rel=1e-9)
    assert 0.0 < into_structure < crushing
    # A plastic bow keeps most of it: it rebounds with little of its speed.
    assert crushing > 0.5 * lost


def test_the_contacts_impulse_is_the_ships_momentum_not_the_papers_pulse(ship_scenario):
    # The paper's 100 MN x 3 s carries 3e8 N s; a 50,000 t ship at 4 m/s has 2.2e8 N s
    # of momentum (with its added mass) to give, and gives about all of it.
    data = simulate(ship_scenario.with_heading(0.0))
    momentum = ship_scenario.ship_virtual_mass(0) * ship_scenario.ships[0].speed
    force, t = data.ship_force.values[:, 0], data.time.values
    impulse = np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(t))
    assert 0.9 * momentum < impulse < 1.1 * momentum < 100e6 * 3.0
    duration = np.ptp(t[force > 0.0])
    assert 1.5 < duration < 3.0


def test_load_cases_run_the_waves_without_the_ship(ship_scenario):
    paper = Scenario.from_toml(EXAMPLES / "paper.toml")
    data = run_load_cases(ship_scenario.with_heading(0.0), progress=False)
    assert list(data.case.values) == ["waves", "waves+impact"]
    assert data.ship_force.dims == ("heading", "time", "ship")
    waves = run_load_cases(paper.with_heading(0.0).without_impacts(), progress=False)
    np.testing.assert_array_equal(
        data.connector_force.sel(case="waves").values,
        waves.connector_force.sel(case="waves").values,
    )
    assert not np.array_equal(
        data.connector_force.sel(case="waves+impact").values,
        data.connector_force.sel(case="waves").values,
    )


def test_a_campaign_runs_the_ship_in_its_waves_impact_case_of_each_seed(ship_scenario):
    scenario = ship_scenario.with_heading(0.0)
    campaign = montecarlo(scenario, 3, duration=100.0, histories=[1], progress=False)
    assert list(campaign.case.values) == ["waves", "waves+impact"]
    # Waves+impact is each seed's own run with the ship, as simulate runs it.
    alone = simulate(scenario, waves=scenario.waves(seed_sequence(scenario.sea.seed, 1)))
    history = campaign.connector_force.sel(case="waves+impact", history_seed=1).values
    scale = np.abs(history).max()
    assert np.max(np.abs(history - alone.connector_force.values)) < 1e-9 * scale
    # The waves case leaves the ship out: it is the campaign without it.
    plain = montecarlo(scenario.without_impacts(), 3, duration=100.0, histories=[1], progress=False)
    waves = campaign.connector_force.sel(case="waves", history_seed=1).values
    assert np.max(np.abs(waves - plain.connector_force.sel(history_seed=1).values)) < 1e-9 * scale
    for name in ("max", "min", "std"):
        collided = campaign[name].sel(case="waves+impact").values
        assert not np.allclose(collided, campaign[name].sel(case="waves").values)
        np.testing.assert_allclose(
            campaign[name].sel(case="waves").values, plain[name].values, rtol=1e-9, atol=1e-6
        )


def test_a_campaigns_ship_statistics_are_simulates_and_resume_from_its_store(
    ship_scenario, tmp_path
):
    # At 75 deg the struck column sways in the waves: each seed's collision is its own.
    scenario = ship_scenario.with_heading(75.0).with_keys(time={"duration": 60.0})
    ship = scenario.ships[0]
    mass = scenario.ship_virtual_mass(0)
    store = tmp_path / "store"
    campaign = montecarlo(scenario, [0, 2], batch=1, store=store, progress=False)
    for name, attrs in SHIP_STATISTICS.items():
        assert campaign[name].dims == ("seed", "ship")
        assert campaign[name].attrs["units"] == attrs["units"]
    energies = campaign.ship_crushing_energy.values[:, 0]
    assert abs(energies[0] - energies[1]) > 0.01 * energies[0]
    for seed in (0, 2):
        alone = simulate(scenario, waves=scenario.waves(seed_sequence(scenario.sea.seed, seed)))
        one = campaign.sel(seed=seed, ship="bulk carrier")
        for name in SHIP_STATISTICS:
            got, want = float(one[name]), float(alone[name].sel(ship="bulk carrier"))
            assert got == pytest.approx(want, rel=1e-9, abs=1e-12), name
        # Contact at the column at about 50 s, a bow crushing at its strength,
        # separation seconds later.
        assert 49.0 < float(one.ship_contact_start) < 51.0
        assert 1.5 < float(one.ship_contact_duration) < 3.5
        assert float(one.ship_peak_force) == pytest.approx(89.8e6, rel=1e-3)
        assert 0.5 < float(one.ship_max_indentation) < 20.0
        assert abs(float(one.ship_final_velocity)) < ship.speed
        # The ship's momentum and kinetic energy went into the contact: its impulse,
        # the crushing of its bow and the work on the struck point.
        v_end = float(one.ship_final_velocity)
        assert float(one.ship_impulse) == pytest.approx(mass * (ship.speed - v_end), rel=1e-9)
        initial = 0.5 * mass * ship.speed**2
        after = float(one.ship_crushing_energy + one.ship_work_on_structure)
        assert after + 0.5 * mass * v_end**2 == pytest.approx(initial, rel=1e-9)
    # Started again, the campaign takes every seed's statistics from its store.
    again = montecarlo(scenario, [0, 2], batch=1, store=store, progress=False)
    assert again.attrs["seeds_from_store"] == 2
    for name in SHIP_STATISTICS:
        np.testing.assert_array_equal(again[name].values, campaign[name].values)


def test_vlfs_montecarlo_prints_each_ships_collisions_over_the_seeds(tmp_path, capsys):
    from vlfs.cli import main

    text = SHIP.read_text().replace("heading = [0.0, 75.0]", "heading = [0.0]", 1)
    scenario = tmp_path / "ship.toml"
    scenario.write_text(text.replace("duration = 100.0", "duration = 60.0", 1))
    output = tmp_path / "ship.campaign.nc"
    assert main(["montecarlo", str(scenario), "--seeds", "2", "-o", str(output)]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if "bulk" in line]
    assert [row[3] for row in rows] == ["min", "mean", "max"]
    for row in rows:
        assert row[4] == "2/2" and float(row[5]) == pytest.approx(89.8, abs=0.1)
    import xarray as xr

    with xr.open_dataset(output, engine="h5netcdf") as data:
        assert data.ship_peak_force.dims == ("heading", "seed", "ship")
        assert data.ship_crushing_energy.attrs["units"] == "J"


def test_the_frequency_domain_refuses_a_ship_naming_it(ship_scenario):
    scenario = ship_scenario.with_heading(0.0)
    with pytest.raises(
        InputError, match=r"\[\[ship\]\] #1 \(bulk carrier\) crushing: the frequency-domain"
    ):
        vlfs.rao(scenario, np.linspace(0.2, 2.0, 10))


@pytest.mark.parametrize(
    "replace, message",
    [
        (
            ("crushing = [[0.0, 0.0], [0.5,", "crushing = [[0.1, 0.0], [0.5,"),
            r"crushing must start at \[0, 0\]",
        ),
        (
            ("[20.0, 89.8e6]]", "[20.0, -1.0]]"),
            r"crushing force must be >= 0",
        ),
        (
            ("unloading_stiffness = 1e9", "unloading_stiffness = 1e8"),
            r"unloading_stiffness = 1e\+08 N/m must be above every slope of `crushing` "
            r"\(its steepest is 1.796e\+08 N/m\)",
        ),
        (
            ('module = "M1"\nposition = [101.25', 'module = "M9"\nposition = [101.25'),
            r"module: unknown module 'M9'",
        ),
    ],
)
def test_a_bad_ship_is_named_by_its_file_line_and_key(replace, message):
    text = SHIP.read_text()
    assert replace[0] in text
    where = r"paper_ship.toml:\d+: \[\[ship\]\] #1 \(bulk carrier\) "
    with pytest.raises(InputError, match=where + message):
        Scenario.from_text(text.replace(*replace, 1), folder=EXAMPLES, source="paper_ship.toml")


def test_vlfs_run_prints_each_ships_collision(tmp_path, capsys):
    from vlfs.cli import main

    assert main(["run", str(SHIP), "-o", str(tmp_path / "ship.nc")]) == 0
    printed = capsys.readouterr().out
    rows = [line.split() for line in printed.splitlines() if "bulk" in line]
    assert [row[0] for row in rows] == ["0.0", "75.0"]
    import xarray as xr

    with xr.open_dataset(tmp_path / "ship.nc", engine="h5netcdf") as data:
        for row, heading in zip(rows, data.heading.values, strict=True):
            one = data.sel(heading=heading).isel(ship=0)
            peak, contact = float(row[3]), row[4].split("-")
            assert peak == pytest.approx(89.8, abs=1e-3) and 49.0 < float(contact[0]) < 51.0
            # it separates: the contact's end and the impulse are the results' own
            assert float(contact[1]) == pytest.approx(float(one.ship_contact_end), abs=0.005)
            assert float(row[5]) == pytest.approx(float(one.ship_impulse) / 1e6, abs=0.05)


def test_the_ship_table_says_a_contact_never_made_or_still_on():
    import xarray as xr
    from vlfs.load_cases import ship_table

    statistics = {
        "ship_peak_force": [0.0, 5e6],
        "ship_impulse": [0.0, 2e6],
        "ship_crushing_energy": [0.0, 1e6],
        "ship_final_velocity": [3.0, 0.5],
        "ship_contact_start": [np.nan, 12.5],
        "ship_contact_end": [np.nan, np.nan],
    }
    data = xr.Dataset(
        {name: (("heading", "ship"), [values]) for name, values in statistics.items()}
        | {"ship_force": (("time", "heading", "ship"), np.zeros((3, 1, 2)))},
        coords={"heading": [0.0], "ship": ["tug", "barge"]},
    )
    rows = {line.split()[1]: line.split() for line in ship_table(data).splitlines()[2:]}
    assert rows["tug"][3] == "none" and rows["barge"][3] == "12.50-on"
    assert float(rows["barge"][4]) == 2.0 and float(rows["barge"][6]) == 0.5


def test_in_calm_water_the_ships_energy_is_its_bows_and_the_structures(ship_scenario):
    # Initial kinetic energy = crushing + the ship's kinetic energy after + the
    # structure's kinetic and potential energy after + what its radiation memory
    # and dashpots took (the power v . (K * v + B v), trapezoid in time), 60 s on.
    scenario = ship_scenario.with_heading(0.0).with_keys(time={"duration": 60.0})
    model = ScenarioModel.of(scenario)
    t, dt = scenario.time.samples(), scenario.time.dt
    run = model.engine.simulate(np.zeros((t.size, model.engine.n)), v0=model.initial_velocity())
    arrays, ship = model.arrays, scenario.ships[0]
    mass = scenario.ship_virtual_mass(0)
    v, x = run.velocity, run.displacement
    force = -run.spring_force[:, -1]
    indentation = -run.spring_displacement[:, -1] - ship.gap()
    crushing = np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(indentation))
    assert force[-1] == 0.0 and crushing > 0.5 * 0.5 * mass * ship.speed**2
    kernel = arrays["kernel"]
    memory = np.zeros_like(v)
    for i in range(1, t.size):  # the memory force by the trapezoid rule
        k = np.arange(min(i, kernel.shape[0] - 1) + 1)
        weights = np.where((k == 0) | (k == k[-1]), 0.5, 1.0) * dt
        memory[i] = np.einsum("k,kij,kj->i", weights, kernel[k], v[i - k])
    power = np.einsum("ti,ti->t", v, memory + v @ arrays["damping"].T)
    taken = dt * np.sum(0.5 * (power[1:] + power[:-1]))
    kinetic = 0.5 * v[-1] @ arrays["mass"] @ v[-1]
    potential = 0.5 * x[-1] @ arrays["stiffness"] @ x[-1]
    structure = kinetic - 0.5 * mass * v[-1, -1] ** 2 + potential + taken
    assert 0.02 < structure / crushing < 0.5
    initial = 0.5 * mass * ship.speed**2
    assert crushing + 0.5 * mass * v[-1, -1] ** 2 + structure == pytest.approx(initial, rel=1e-3)
