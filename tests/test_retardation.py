"""Retardation functions: exact integrals, their convergence, Ogilvie's A_inf, reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import vlfs
from vlfs.hydro.database import FORMAT_MARKER
from vlfs.hydro.retardation import (
    damping_and_added_mass_from_kernel,
    find_spikes,
    fold_tail,
    fourier_integrals,
    kernel_from_damping,
    report,
)

DATA = Path(__file__).parent / "data"


def gaussian_damping(w):
    """B(w) = w^2 exp(-w^2), whose kernel is known in closed form."""
    return w**2 * np.exp(-(w**2))


def gaussian_kernel(t):
    """2/pi int_0^inf w^2 exp(-w^2) cos(w t) dw = (1/2 - t^2/4) exp(-t^2/4) / sqrt(pi)."""
    return (0.5 - t**2 / 4) * np.exp(-(t**2) / 4) / np.sqrt(np.pi)


def test_fourier_integrals_are_exact_for_piecewise_linear_functions():
    # f(x) = x on [0, 2]: int x cos(xy) = (cos 2y - 1)/y^2 + 2 sin 2y / y, int x sin(xy) = ...
    x = np.array([0.0, 0.7, 2.0])
    y = np.array([0.0, 0.3, 5.0, 40.0])
    c, s = fourier_integrals(x, x, y)
    yy = y[1:]
    exact_c = np.concatenate([[2.0], (np.cos(2 * yy) - 1) / yy**2 + 2 * np.sin(2 * yy) / yy])
    exact_s = np.concatenate([[0.0], np.sin(2 * yy) / yy**2 - 2 * np.cos(2 * yy) / yy])
    np.testing.assert_allclose(c, exact_c, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(s, exact_s, rtol=1e-12, atol=1e-14)


def test_kernel_converges_at_second_order_in_the_frequency_step():
    t = np.linspace(0.0, 30.0, 301)
    errors = []
    for n in (50, 100, 200, 400):
        w = np.linspace(0.0, 8.0, n + 1)[1:]
        k = kernel_from_damping(w, gaussian_damping(w)[:, None], t)[:, 0]
        errors.append(np.max(np.abs(k - gaussian_kernel(t))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2) < 0.1), (errors, orders)
    assert errors[-1] < 2e-4 * gaussian_kernel(0.0)  # dw = 0.02 rad/s


def test_damping_rebuilt_from_the_kernel():
    w = np.linspace(0.02, 8.0, 400)
    t = np.arange(0.0, 40.0, 0.01)
    k = kernel_from_damping(w, gaussian_damping(w)[:, None], t)
    b, _ = damping_and_added_mass_from_kernel(t, k, w)
    assert np.max(np.abs(b[:, 0] - gaussian_damping(w))) < 1e-3 * gaussian_damping(1.0)


def test_find_spikes_finds_an_irregular_frequency_and_nothing_on_a_smooth_curve():
    w = np.linspace(0.1, 3.0, 60)
    smooth = gaussian_damping(w)
    assert find_spikes(w, smooth).size == 0
    spiky = smooth.copy()
    spiky[41] *= 1.8
    np.testing.assert_array_equal(find_spikes(w, spiky), [41])


def test_report_measures_truncation_and_suggests_a_memory():
    w = np.linspace(0.02, 8.0, 400)
    b = np.zeros((w.size, 6, 6))
    b[:, 2, 2] = gaussian_damping(w)
    r = report(w, b, memory=4.0, dt=0.01)
    # |K(t)| / K(0) past 4 s peaks near t = 4: (t^2/4 - 1/2) exp(-t^2/4) * 2
    expected = np.max(np.abs(gaussian_kernel(np.arange(4.01, 12, 0.01)))) / gaussian_kernel(0.0)
    assert r.truncation[2] == pytest.approx(expected, rel=1e-3)
    assert 5.0 < r.suggested_memory < 7.0  # where 2 |K| / K(0) falls below 1e-2
    assert "memory 4 s" in str(r)


def read_capytaine_sphere():
    with pytest.warns(UserWarning, match="dropped 3 lowest frequencies"):
        return vlfs.read_hydro(
            DATA / "capytaine-sphere" / "sphere_hydrodynamics.nc",
            reference_points=[[0.0, 0.0, -2.0]],
        )


def test_capytaine_sphere_is_read_with_ogilvie_added_mass_inf():
    db = read_capytaine_sphere()
    assert db.dataset.attrs["added_mass_inf_origin"] == "ogilvie"
    assert db.rho == 1000.0 and db.water_depth == 50.0 and db.omega[0] == pytest.approx(0.08)
    volume = 2 / 3 * np.pi * 5.0**3
    # Heave A_inf of a floating hemisphere is rho V / 2 (Hulme 1982, ka -> infinity).
    assert db["added_mass_inf"][2, 2] / (db.rho * volume) == pytest.approx(0.5, rel=0.02)
    for name in ("added_mass", "damping"):
        m = db[name]
        assert np.max(np.abs(m - m.transpose(0, 2, 1))) < 1e-6 * np.max(np.abs(m))


def test_capytaine_excitation_is_conjugated_to_exp_plus_i_omega_t():
    db = read_capytaine_sphere()
    # Surge Froude-Krylov force leads a wave travelling to +x by 90 deg in exp(+iwt);
    # at low frequency the excitation is nearly all Froude-Krylov.
    x = db["excitation"][0, 0, 0]
    assert np.rad2deg(np.angle(x)) == pytest.approx(90.0, abs=5.0)
    # Heave excitation tends to rho g A_wp with zero phase at low frequency.
    assert db["excitation"][0, 0, 2].real == pytest.approx(1000 * 9.81 * np.pi * 25, rel=0.03)


def test_nan_inside_the_frequency_range_is_an_error(tmp_path):
    import xarray as xr

    with xr.open_dataset(DATA / "capytaine-sphere" / "sphere_hydrodynamics.nc") as d:
        data = d.load()
    data["radiation_damping"][200, 2, 2] = np.nan
    path = tmp_path / "broken.nc"
    data.to_netcdf(path)
    with pytest.raises(vlfs.InputError, match=r"broken.nc: coefficients are NaN at omega = 4.02"):
        vlfs.read_hydro(path)


def test_database_round_trips_through_netcdf_exactly(tmp_path):
    db = read_capytaine_sphere()
    again = vlfs.read_hydro(db.to_netcdf(tmp_path / "sphere.nc"))
    assert again.dataset.identical(db.dataset)


def test_a_database_of_the_first_vlfs_format_is_read_with_capytaines_dimension_names(tmp_path):
    """tests/data/vlfs-hydro-1/ was written by vlfs before its DOF dimensions took
    Capytaine's names (``i``, ``j``, format ``vlfs-hydro-1``): it is read with them
    renamed and its values unchanged, and written again in the current format."""
    import xarray as xr

    path = DATA / "vlfs-hydro-1" / "paper_module_subset.nc"
    with xr.open_dataset(path, engine="h5netcdf") as raw:
        assert raw.attrs["format"] == "vlfs-hydro-1"
        assert raw["added_mass"].dims == ("omega", "i", "j")
        assert raw["excitation"].dims == ("omega", "heading", "i", "complex")
        stored = {name: raw[name].values for name in raw.data_vars}
    db = vlfs.read_hydro(path)
    assert db.dataset["added_mass"].dims == ("omega", "influenced_dof", "radiating_dof")
    assert db.dataset["mass_matrix"].dims == ("influenced_dof", "radiating_dof")
    assert db.dataset["excitation"].dims == ("omega", "heading", "influenced_dof")
    assert db.dataset.attrs["format"] == FORMAT_MARKER
    assert db.n_dof == 6 and db.headings.tolist() == [0.0, 90.0]
    for name in (
        "added_mass",
        "damping",
        "added_mass_inf",
        "added_mass_zero",
        "hydrostatic_stiffness",
        "mass_matrix",
        "reference_point",
    ):
        np.testing.assert_array_equal(db[name], stored[name], err_msg=name)
    excitation = stored["excitation"]
    np.testing.assert_array_equal(db["excitation"], excitation[..., 0] + 1j * excitation[..., 1])
    # the same numbers as that part of the shipped database
    shipped = vlfs.paper_module_hydro().dataset.isel(omega=[0, 1, 2], heading=[0, 6])
    assert db.dataset.identical(shipped)
    again = vlfs.read_hydro(db.to_netcdf(tmp_path / "again.nc"))
    assert again.dataset.identical(db.dataset)


def test_hydrodb_retardation_matches_the_module_function():
    db = read_capytaine_sphere()
    t = np.arange(0.0, 10.0, 0.1)
    k = db.retardation(t)
    assert k.shape == (t.size, 6, 6)
    np.testing.assert_array_equal(k, kernel_from_damping(db.omega, db["damping"], t))
    # Heave K(0) = 2/pi int B33 dw > 0, and the kernel decays.
    assert k[0, 2, 2] > 0 and abs(k[-1, 2, 2]) < 0.05 * k[0, 2, 2]


def test_unknown_file_is_refused(tmp_path):
    with pytest.raises(vlfs.InputError, match="not a recognised hydrodynamic database"):
        vlfs.read_hydro(tmp_path / "nothing.txt")


def test_volturnus_a_and_b_rebuilt_from_the_kernel_within_2_percent_of_each_peak():
    from vlfs.hydro.wamit import read_wamit_1

    data = read_wamit_1(DATA / "volturnus-s" / "IEA-15-240-RWT-UMaineSemi.1", rho=1025.0)
    w, a, b = data["omega"], data["added_mass"], data["damping"]
    t = np.arange(0.0, 200.0 + 0.025, 0.05)  # the kernels have decayed by 200 s
    damping, shift = damping_and_added_mass_from_kernel(t, kernel_from_damping(w, b, t), w)
    added = data["added_mass_inf"] + shift  # Ogilvie, with WAMIT's own A_inf
    for i in range(6):
        assert np.max(np.abs(damping[:, i, i] - b[:, i, i])) < 0.02 * np.max(np.abs(b[:, i, i]))
        assert np.max(np.abs(added[:, i, i] - a[:, i, i])) < 0.02 * np.max(np.abs(a[:, i, i]))


def test_nemoh_cylinder_irf_reproduced_within_3_percent():
    # NEMOH's IRF.tec holds K(t) = 2/pi int B(w) cos(w t) dw over its computed range
    # (0.04-21 rad/s), in N/m (force per velocity per second), no 1/rho: the same
    # normalisation as vlfs's kernel, which adds the 0-0.04 rad/s triangle.
    from vlfs.hydro.nemoh import read_nemoh_irf

    db = vlfs.read_hydro(DATA / "nemoh-cylinder")
    t, nemoh, _ = read_nemoh_irf(DATA / "nemoh-cylinder")
    ours = db.retardation(t)
    for i in range(6):
        peak = np.max(np.abs(nemoh[:, i, i]))
        assert np.max(np.abs(ours[:, i, i] - nemoh[:, i, i])) < 0.03 * peak


def test_capytaine_and_wamit_hemispheres_agree_within_3_percent():
    capytaine = read_capytaine_sphere()
    wamit = vlfs.read_hydro(DATA / "wecsim-sphere" / "sphere", rho=1000.0, g=9.81)
    # Common frequencies up to 6 rad/s: above, the waves (1.7 m long at 6 rad/s) come
    # down to the panels' size and the two meshes part (B11 by 40% at 8.4 rad/s).
    common, ic, iw = np.intersect1d(
        np.round(capytaine.omega, 4), np.round(wamit.omega, 4), return_indices=True
    )
    keep = common <= 6.0
    ic, iw = ic[keep], iw[keep]
    assert keep.sum() > 200
    for name in ("added_mass", "damping"):
        for d in (0, 2, 4):
            ours, theirs = capytaine[name][ic, d, d], wamit[name][iw, d, d]
            assert np.max(np.abs(ours - theirs)) < 0.03 * np.max(np.abs(theirs)), (name, d)
    for d in (0, 2, 4):
        ours, theirs = capytaine["excitation"][ic, 0, d], wamit["excitation"][iw, 0, d]
        assert np.max(np.abs(ours - theirs)) < 0.03 * np.max(np.abs(theirs)), ("excitation", d)


def test_folding_the_tail_zeroes_the_memory_integral_and_keeps_the_first_half():
    dt, n = 0.05, 1201
    t = np.arange(n) * dt
    kernel = np.zeros((n, 2, 2))
    kernel[:, 0, 0] = np.exp(-0.05 * t) * np.cos(0.4 * t)  # far from decayed at 60 s
    kernel[:, 1, 1] = np.exp(-0.3 * t)
    folded = fold_tail(kernel, dt)
    weights = np.full(n, dt)
    weights[[0, -1]] = dt / 2
    before = np.tensordot(weights, kernel, axes=1)
    after = np.tensordot(weights, folded, axes=1)
    assert abs(before[0, 0]) > 0.1 and abs(before[1, 1]) > 1.0
    np.testing.assert_allclose(after, 0.0, atol=1e-12)
    half = t <= t[-1] / 2
    np.testing.assert_array_equal(folded[half], kernel[half])
    np.testing.assert_array_equal(folded[:, 0, 1], 0.0)
    # the correction is smooth: no jump at the middle or at the end
    assert abs(folded[-1, 0, 0] - kernel[-1, 0, 0]) < 1e-12
    with pytest.raises(vlfs.InputError, match="5 or more"):
        fold_tail(kernel[:4], dt)


def test_the_report_measures_how_far_the_memory_is_from_passive():
    # The paper module's 60-s memory has a clearly negative damping eigenvalue at
    # low frequency; doubling the memory brings it an order of magnitude closer
    # to passive (the reason the shipped example uses 120 s).
    hydro = vlfs.paper_module_hydro()
    short, long = hydro.kernel_report(60.0), hydro.kernel_report(120.0)
    assert short.passivity < -1e-3
    assert short.passivity < 5 * long.passivity <= 0.0
    assert 0.0 <= short.passivity_omega <= hydro.omega[-1]
    assert "memory damping down to" in str(short)
