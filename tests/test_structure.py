"""RMFC kinematics, assembled matrices, impacts and connector sign convention."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from vlfs.errors import InputError
from vlfs.impact_loads import Impact
from vlfs.scenario import Scenario
from vlfs.sea import wavenumber
from vlfs.structure import gravity_stiffness, point_motion, rigid_body_mass

CHAIN = Path(__file__).parent / "scenarios" / "sphere_chain.toml"
HERE_DATA = Path(__file__).parent / "data"


def chain():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return Scenario.from_toml(CHAIN).structure()


def test_point_motion_is_translation_plus_small_rotation():
    r = np.array([3.0, -2.0, 5.0])
    q = np.array([0.1, 0.2, 0.3, 0.01, -0.02, 0.03])
    np.testing.assert_allclose(point_motion(r) @ q, q[:3] + np.cross(q[3:], r))


def test_rigid_body_mass_reproduces_kinetic_energy_of_a_point_mass_body():
    m, c = 5.0, np.array([1.0, 2.0, -0.5])
    i_g = np.diag([3.0, 4.0, 5.0])
    mass = rigid_body_mass(m, c, i_g)
    v = np.array([0.3, -0.1, 0.2, 0.05, 0.4, -0.2])
    velocity_of_g = v[:3] + np.cross(v[3:], c)
    energy = 0.5 * m * velocity_of_g @ velocity_of_g + 0.5 * v[3:] @ i_g @ v[3:]
    assert 0.5 * v @ mass @ v == pytest.approx(energy, rel=1e-12)
    np.testing.assert_allclose(mass, mass.T)


def test_weight_terms_lower_roll_and_pitch_restoring_for_a_high_centre_of_gravity():
    c = gravity_stiffness(2.975e8, np.array([0.0, 0.0, 2.04]), 9.81)
    assert c[3, 3] == c[4, 4] == pytest.approx(-2.975e8 * 9.81 * 2.04)


def test_connector_force_sign_and_stiffness_are_consistent():
    s = chain()
    d, e = s.connector_output()
    # Pull module B (the second of connector AB) by +1 mm in x: AB's x force on B is -kx * 1 mm.
    x = np.zeros(s.n_dof)
    x[6] = 1e-3
    assert (d @ x)[0] == pytest.approx(-2e6 * 1e-3)
    # The stiffness is the Jacobian of minus the connectors' forces on the modules.
    c_links = s._link_matrix("stiffness")
    np.testing.assert_allclose(c_links, c_links.T, atol=1e-6 * np.abs(c_links).max())
    # A rigid translation of the whole chain stretches no connector.
    rigid = np.tile([0.2, -0.1, 0.05, 0.0, 0.0, 0.0], 3)
    np.testing.assert_allclose(d @ rigid, 0.0, atol=1e-6)
    # ... nor does a small rigid rotation about any point (exact for small angles).
    theta = np.array([0.0, 0.0, 1e-4])
    rotation = np.concatenate(
        [np.concatenate([np.cross(theta, p), theta]) for p in s.reference_points]
    )
    np.testing.assert_allclose(d @ rotation, 0.0, atol=1e-6 * 2e6)


def test_point_load_adds_its_moment_about_the_reference_point():
    s = chain()
    f = np.array([0.0, 1e8, 0.0])
    p = s.reference_points[0] + np.array([4.0, 0.0, -3.0])
    g = s.point_load(0, p, f)
    np.testing.assert_allclose(g[:3], f)
    np.testing.assert_allclose(g[3:6], np.cross([4.0, 0.0, -3.0], f))
    assert not g[6:].any()


@pytest.mark.parametrize(
    ("shape", "value_mid", "value_quarter"),
    [("rectangular", 1.0, 1.0), ("half-sine", 1.0, np.sin(np.pi / 4)), ("triangular", 1.0, 0.5)],
)
def test_impact_shapes(shape, value_mid, value_quarter):
    impact = Impact(0, np.zeros(3), np.array([1e8, 0, 0]), start=50.0, duration=3.0, shape=shape)
    t = np.array([49.99, 50.75, 51.5, 53.0])
    np.testing.assert_allclose(impact.factor(t), [0.0, value_quarter, value_mid, 0.0], atol=1e-12)
    # The paper's rectangular pulse carries 1e8 N x 3 s of impulse on a 0.05 s grid.
    grid = np.arange(0, 100.0001, 0.05)
    if shape == "rectangular":
        assert impact.factor(grid).sum() * 0.05 == pytest.approx(3.0, rel=1e-9)


def test_impact_series_and_bad_shapes():
    impact = Impact(
        0,
        np.zeros(3),
        np.ones(3),
        10.0,
        2.0,
        "series",
        np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]),
    )
    np.testing.assert_allclose(impact.factor(np.array([10.5, 11.0, 12.5])), [0.5, 1.0, 0.0])
    with pytest.raises(InputError, match="impact shape must be one of"):
        Impact(0, np.zeros(3), np.ones(3), 1.0, 1.0, "square")
    with pytest.raises(InputError, match="impact duration must be > 0"):
        Impact(0, np.zeros(3), np.ones(3), 1.0, 0.0)


def test_remove_spikes_reaches_the_kernel(tmp_path):
    import vlfs

    db = vlfs.read_hydro(HERE_DATA / "wecsim-sphere" / "sphere", rho=1000.0, g=9.81)
    damping = db.dataset["damping"].values.copy()
    damping[100, 2, 2] *= 3.0  # an irregular-frequency-like spike in heave
    db.dataset["damping"].values[:] = damping
    path = db.to_netcdf(tmp_path / "spiky.nc")
    text = CHAIN.read_text().replace("../data/capytaine-sphere/sphere_hydrodynamics.nc", str(path))
    text = text.replace("reference_points = [[0.0, 0.0, -2.0]]\n", "")  # stored in the file
    plain = Scenario.from_text(text, folder=CHAIN.parent).structure()
    cleaned = Scenario.from_text(
        text.replace("[hydro]\n", "[hydro]\nremove_spikes = true\n"), folder=CHAIN.parent
    ).structure()
    t = np.array([0.0, 1.0])
    with pytest.warns(UserWarning, match="spikes removed at omega = 2.02"):
        k_clean = cleaned.kernel(t)
    k_plain = plain.kernel(t)
    expected = vlfs.hydro.retardation.kernel_from_damping(db.omega, db["damping"], t)[:, 2, 2]
    np.testing.assert_allclose(k_plain[:, 2, 2], expected)
    assert k_clean[0, 2, 2] < k_plain[0, 2, 2]


def test_excitation_carries_the_phase_of_each_module_position():
    s = chain()
    omega = np.array([0.7, 1.3])
    k = wavenumber(omega, s.hydro.g, s.hydro.water_depth)  # 50 m deep
    own = s.hydro.excitation_at(omega, 0.0)
    force = s.excitation(omega, 0.0)
    for m, module in enumerate(s.modules):
        shift = np.exp(-1j * k * module.position[0])  # heading 0: waves travel to +x
        np.testing.assert_allclose(force[:, 6 * m : 6 * m + 6], own * shift[:, None], rtol=1e-12)
    # Modules 12 m apart along the chain's 30 deg line are 10.39 m apart along x.
    ratio = force[:, 8] / force[:, 2]
    np.testing.assert_allclose(np.angle(ratio), np.angle(np.exp(-1j * k * 12 * np.cos(np.pi / 6))))


def test_a_sea_is_warned_about_only_for_the_variance_the_database_leaves_out():
    # The paper's JONSWAP has 25 of its 50 components above the database's 2.5
    # rad/s, but only 0.07% of its variance: no warning (warnings are errors here).
    paper = Scenario.from_toml(Path(__file__).parents[1] / "examples" / "paper.toml")
    head_seas = paper.with_heading(0.0)
    head_seas.structure().wave_phasors(head_seas.waves())
    short = head_seas.with_keys(sea={"tp": 3.0})  # peak at 2.1 rad/s: much of it above
    with pytest.warns(UserWarning) as caught:
        short.structure().wave_phasors(short.waves())
    (warning,) = caught
    assert re.search(
        r"\d+\.\d\d% of the sea's variance is in \d+ of its 50 components above the "
        r"database's last frequency 2\.5 rad/s",
        str(warning.message),
    )


PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"


def test_the_restoring_takes_the_modules_own_weight_in_place_of_the_databases():
    # The shipped database holds the weight terms of m = 2.975e8 kg at z_G = 2.04 m
    # and records them in its mass matrix: a module's own mass and centre of
    # gravity replace them (C44 = C55 change by -m g dz), the buoyancy part stays.
    paper = Scenario.from_toml(PAPER).with_keys(connector=[])  # C of the modules alone
    base = paper.structure()
    assert base.database_mass(0)[0] == 2.975e8
    assert np.allclose(base.database_mass(0)[1], [0.0, 0.0, 2.04], atol=1e-12)
    modules = [dict(m.__dict__) for m in paper.modules]
    for m in modules:
        m["center_of_gravity"] = [0.0, 0.0, 3.04]
        m["radii_of_gyration"] = list(m["radii_of_gyration"])
        m["position"] = list(m["position"])
        del m["inertia"]
    raised = paper.with_keys(module=modules).structure()
    change = raised.restoring() - base.restoring()
    expected = -2.975e8 * base.hydro.g * 1.0
    for k in range(5):
        assert change[6 * k + 3, 6 * k + 3] == pytest.approx(expected, rel=1e-12)
        assert change[6 * k + 4, 6 * k + 4] == pytest.approx(expected, rel=1e-12)
    change[[6 * k + d for k in range(5) for d in (3, 4)], :] = 0.0
    assert np.all(change == 0.0)


def test_a_statically_unstable_module_is_an_error_naming_it():
    text = PAPER.read_text().replace(
        "center_of_gravity = [0.0, 0.0, 2.04]", "center_of_gravity = [0.0, 0.0, 200.0]"
    )
    scenario = Scenario.from_text(text, folder=PAPER.parent, source="paper.toml")
    with pytest.raises(InputError, match=r"statically unstable in roll, most of all module 'M\d'"):
        scenario.structure()


def test_weight_terms_of_unrecorded_mass_properties_are_refused_unless_stated(tmp_path):
    # The sphere database without its mass matrix: its stiffness still holds the
    # weight terms, of a mass and centre of gravity it no longer records.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        hydro = Scenario.from_toml(CHAIN).structure().hydro
    bare = type(hydro)(hydro.dataset.drop_vars("mass_matrix"))
    assert bare.gravity_in_stiffness
    bare.to_netcdf(tmp_path / "bare.nc")
    text = (
        CHAIN.read_text()
        .replace('file = "../data/capytaine-sphere/sphere_hydrodynamics.nc"', 'file = "bare.nc"')
        .replace("reference_points = [[0.0, 0.0, -2.0]]", "")  # bare.nc records them
    )
    scenario = Scenario.from_text(text, folder=tmp_path, source="chain.toml")
    with pytest.raises(InputError) as refused:
        scenario.structure()
    message = str(refused.value)
    assert re.search(r"chain\.toml:\d+: \[hydro\] file", message), message
    assert "does not record" in message and "module 'A'" in message
    assert "weight_matches_modules = true" in message
    stated = scenario.with_keys(hydro={"weight_matches_modules": True}).structure()
    np.testing.assert_array_equal(stated.restoring(), bare_restoring(stated))


def bare_restoring(structure):
    """The database's stiffness as it is, plus the links: what a stated match gives."""
    c = structure._hydro_blocks(structure.hydro["hydrostatic_stiffness"])
    return c + structure._link_matrix("stiffness")
