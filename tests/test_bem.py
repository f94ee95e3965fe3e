"""The Capytaine front end (vlfs.hydro.bem) and the shipped database of the paper's module.

The BEM tests need Capytaine (``pip install vlfs[bem]``) and are skipped without
it; they solve coarse meshes (10 m and 16 m panels) at a few
frequencies. The test of the shipped file needs neither.
"""

from __future__ import annotations

import math
import sys
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
from vlfs.hydro import HydroDB

RHO, G = 1025.0, 9.81
A_WP = 8 * math.pi * 12.5**2
I_WP_L = 8 * math.pi * 12.5**4 / 4 + 4 * math.pi * 12.5**2 * (33.75**2 + 101.25**2)
COARSE = 10.0  # panel size (m) of the test meshes
OMEGAS = (0.05, 0.5, 1.0)
SHIPPED = files("vlfs.hydro") / "data" / "paper_module.nc"


def relative_asymmetry(matrix: np.ndarray) -> np.ndarray:
    """|M_ij - M_ji| / sqrt(|M_ii M_jj|), the largest per leading index."""
    diagonal = np.einsum("...ii->...i", matrix)
    scale = np.sqrt(np.abs(diagonal[..., :, None] * diagonal[..., None, :]))
    relative = np.abs(matrix - np.swapaxes(matrix, -1, -2)) / np.where(scale > 0, scale, 1.0)
    return relative.max(axis=(-1, -2))


@pytest.fixture(scope="module")
def bem():
    pytest.importorskip("capytaine")
    from vlfs.hydro import bem

    return bem


@pytest.fixture(scope="module")
def coarse(bem):
    """The module on a coarse mesh, three frequencies, all 24 headings (raw, not symmetrized)."""
    body = bem.paper_module_body(COARSE)
    return bem.compute_hydrodynamics(
        body, OMEGAS, bem.ALL_HEADINGS, rho=RHO, g=G, water_depth=np.inf, progress=False
    )


# --- without Capytaine -----------------------------------------------------------------


def test_shipped_database_loads_and_is_complete():
    db = HydroDB.from_netcdf(SHIPPED)
    w = db.omega
    in_range = w[(w >= 0.05 - 1e-9) & (w <= 2.5 + 1e-9)]
    assert in_range.size >= 40
    assert db.headings.size == 24
    assert np.allclose(np.sort(db.headings), np.arange(0, 360, 15))
    assert db.n_dof == 6 and db.body_names == ["module"]
    for name in db.dataset.data_vars:
        values = db[name]
        if values.dtype.kind in "fc":
            assert np.all(np.isfinite(values)), name
    c33 = db["hydrostatic_stiffness"][2, 2]
    assert c33 == pytest.approx(db.rho * db.g * A_WP, rel=0.01)
    assert db.rho == RHO and db.g == G and db.water_depth == np.inf
    assert db.gravity_in_stiffness
    assert np.allclose(db["reference_point"], 0.0)
    mass = db["mass_matrix"]
    assert mass[0, 0] == pytest.approx(2.975e8)
    assert mass[3, 3] == pytest.approx(2.975e8 * (50.41**2 + 2.04**2), rel=1e-6)
    # M + A_inf: symmetric positive definite, as the time stepper needs
    total = mass + db["added_mass_inf"]
    assert np.allclose(total, total.T, rtol=0, atol=1e-9 * np.abs(total).max())
    assert np.all(np.linalg.eigvalsh(total) > 0)
    assert Path(str(SHIPPED)).stat().st_size <= 2_000_000


def test_missing_capytaine_gives_install_hint(monkeypatch):
    from vlfs.hydro import bem

    monkeypatch.setitem(sys.modules, "capytaine", None)  # makes `import capytaine` fail
    with pytest.raises(ImportError, match=r"pip install vlfs\[bem\]"):
        bem.paper_module_mesh(10.0)


def test_the_package_keeps_the_names_of_the_former_module():
    from vlfs.hydro import bem

    for name in (
        "ALL_HEADINGS",
        "ARRAY_SPACING",
        "BEMError",
        "G",
        "HALF_HEADINGS",
        "MASS",
        "RHO",
        "WATERPLANE_AREA",
        "XZ_MIRROR_SIGN",
        "Z_G",
        "check_paper_hydrostatics",
        "compute_hydrodynamics",
        "default_omegas",
        "hydrostatics",
        "main",
        "module_mass_matrix",
        "paper_array_body",
        "paper_module_body",
        "paper_module_mesh",
        "symmetrized",
    ):
        assert name in bem.__all__ and hasattr(bem, name), name
    assert callable(bem.hydrostatics)  # the function, not the submodule


def test_python_dash_m_runs_the_command_line():
    import subprocess

    done = subprocess.run(
        [sys.executable, "-m", "vlfs.hydro.bem", "--help"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "python -m vlfs.hydro.bem" in done.stdout
    for option in ("--output", "--resolution", "--cache", "--modules", "--mesh", "--no-symmetrize"):
        assert option in done.stdout


# --- with Capytaine ------------------------------------------------------------------------


def test_mesh_uses_both_symmetries_and_has_a_lid(bem):
    hull, lid = bem.paper_module_mesh(COARSE)
    for mesh in (hull, lid):
        assert type(mesh).__name__ == "ReflectionSymmetricMesh" and mesh.plane == "xOz"
        assert type(mesh.half).__name__ == "ReflectionSymmetricMesh" and mesh.half.plane == "yOz"
    assert hull.faces_centers[:, 2].max() < 0 and hull.faces_centers[:, 2].min() > -28.95 - 1e-9
    assert np.allclose(lid.faces_centers[:, 2], 0.0) and np.all(lid.faces_normals[:, 2] < 0)
    assert hull.volume == pytest.approx(
        2 * 275 * 34.5 * 12.5 + 8 * math.pi * 12.5**2 * 16.45, rel=1e-9
    )


@pytest.mark.slow
def test_hydrostatics(coarse):
    c = coarse["hydrostatic_stiffness"]
    assert c[2, 2] == pytest.approx(RHO * G * A_WP, rel=0.01)
    attrs = coarse.dataset.attrs
    assert attrs["displaced_mass_kg"][0] == pytest.approx(
        3.093e8, rel=1e-3
    )  # 4% above the stated mass
    assert attrs["gm_t_m"][0] == pytest.approx(5.217, rel=1e-3)
    assert attrs["gm_l_m"][0] == pytest.approx(52.977, rel=1e-3)
    assert attrs["gm_t_effective_m"][0] > 0 and attrs["gm_l_effective_m"][0] > 0
    # weight included: C44 = rho g (I_T + V z_B) - m g z_G with the stated mass
    assert coarse.gravity_in_stiffness
    assert c[3, 3] == pytest.approx(1.6068e10, rel=1e-3)


@pytest.mark.slow
def test_finite_and_symmetric_radiation(coarse):
    for name in ("added_mass", "damping", "added_mass_inf", "added_mass_zero", "excitation"):
        assert np.all(np.isfinite(coarse[name])), name
    assert np.all(relative_asymmetry(coarse["added_mass"]) < 0.03)
    assert np.all(relative_asymmetry(coarse["damping"][1:]) < 0.03)  # B ~ 0 at 0.05 rad/s
    assert relative_asymmetry(coarse["added_mass_inf"]) < 0.01
    assert np.all(
        np.diagonal(coarse["damping"], axis1=1, axis2=2) >= -1e-6 * np.abs(coarse["damping"]).max()
    )


@pytest.mark.slow
def test_symmetrized_is_exactly_symmetric(bem, coarse):
    db, asymmetry = bem.symmetrized(coarse)
    assert 0 < asymmetry["added_mass"] < 0.03 and 0 < asymmetry["damping"] < 0.03
    assert db.dataset.attrs["max_relative_asymmetry_added_mass_inf"] < 0.01
    for name in ("added_mass", "damping", "added_mass_inf", "added_mass_zero"):
        values = db[name]
        assert np.array_equal(values, np.swapaxes(values, -1, -2)), name


@pytest.mark.slow
def test_heading_symmetry_matches_a_direct_solve(bem, coarse):
    """X(-beta) filled by the xz-plane symmetry equals X solved at -beta."""
    sign = np.array([1, -1, 1, -1, 1, -1])
    headings = list(coarse.headings)
    for beta in (30.0, 75.0, 150.0):
        plus = coarse["excitation"][:, headings.index(beta)]
        minus = coarse["excitation"][:, headings.index(360.0 - beta)]
        assert np.allclose(minus, sign * plus)
    body = bem.paper_module_body(16.0)
    options = dict(zero_frequency=False, progress=False)
    direct = bem.compute_hydrodynamics(
        body, [0.5, 1.0], [330.0, 30.0], use_symmetry=False, **options
    )
    filled = bem.compute_hydrodynamics(body, [0.5, 1.0], [330.0, 30.0], **options)
    assert list(filled.dataset.attrs["solved_headings_deg"]) == [30.0]
    scale = np.abs(direct["excitation"]).max(axis=(0, 1))
    assert np.all(np.abs(direct["excitation"] - filled["excitation"]) <= 1e-3 * scale)


@pytest.mark.slow
def test_phase_convention_exp_plus_i_omega_t(coarse):
    """Long waves: heave force ~ rho g A_wp in phase with the crest at the origin;
    pitch moment (heading 0) leads by 90 deg: X5 ~ +i k rho g I_L (exp(+i w t))."""
    x = coarse["excitation"][0]  # omega = 0.05 rad/s
    head = list(coarse.headings).index(0.0)
    heave = x[head, 2]
    assert abs(heave) == pytest.approx(RHO * G * A_WP, rel=0.1)
    assert abs(np.angle(heave)) < 0.01
    pitch = x[head, 4]
    k = 0.05**2 / G
    assert np.degrees(np.angle(pitch)) == pytest.approx(90.0, abs=2.0)
    assert 0.3 < abs(pitch) / (k * RHO * G * I_WP_L) < 1.2


@pytest.mark.slow
def test_haskind_relation(coarse):
    """Deep water: B_ii = k w / (4 pi rho g^2) * integral over headings of |X_i|^2
    (damping from the excitation), at 0.5 rad/s on the coarse mesh."""
    w = 0.5
    index = list(coarse.omega).index(w)
    k = w**2 / G
    x = coarse["excitation"][index]  # (heading, dof), 24 headings every 15 deg
    haskind = k * w / (4 * math.pi * RHO * G**2) * 2 * math.pi * np.mean(np.abs(x) ** 2, axis=0)
    assert np.allclose(haskind, np.diag(coarse["damping"][index]), rtol=0.05)


def test_cache_resumes_without_solving(bem, tmp_path):
    body = bem.paper_module_body(16.0)
    first = bem.compute_hydrodynamics(body, [0.4, 0.9], [0.0, 90.0], cache=tmp_path, progress=False)
    assert first.dataset.attrs["n_frequencies_solved_now"] == 4  # inf, 0, 0.4, 0.9
    assert len(list(tmp_path.glob("*.nc"))) == 4
    again = bem.compute_hydrodynamics(body, [0.4, 0.9], [0.0, 90.0], cache=tmp_path, progress=False)
    assert again.dataset.attrs["n_frequencies_solved_now"] == 0
    assert np.array_equal(again["excitation"], first["excitation"])
    path = tmp_path / "db.nc"
    again.to_netcdf(path)
    assert np.array_equal(HydroDB.from_netcdf(path)["added_mass"], first["added_mass"])


@pytest.mark.slow
def test_two_module_array_smoke(bem):
    """The coupled-array machinery (Multibody, interaction) on a very coarse mesh."""
    body = bem.paper_array_body(16.0, n_modules=2)
    db = bem.compute_hydrodynamics(
        body, [0.4, 0.8], [0.0, 90.0, 270.0], zero_frequency=False, progress=False
    )
    assert db.n_dof == 12 and db.body_names == ["module1", "module2"]
    assert np.allclose(db["reference_point"][:, 0], [-150.0, 150.0])
    assert db["mass_matrix"].shape == (12, 12)
    attrs = db.dataset.attrs  # each module's metacentric heights, about its own centre
    assert np.allclose(attrs["gm_t_m"], 5.217, rtol=1e-3)
    assert np.allclose(attrs["gm_l_m"], 52.977, rtol=1e-3)
    a = db["added_mass"][0]
    assert abs(a[2, 8]) > 1e-3 * a[2, 2]  # hydrodynamic interaction in heave
    sign = np.tile([1, -1, 1, -1, 1, -1], 2)
    x = db["excitation"]
    assert np.allclose(x[:, 2], sign * x[:, 1])


def test_any_mesh_file(bem, tmp_path):
    """A mesh file (here WAMIT GDF, a 20 x 10 m box, 5 m draft): no centre of mass
    given, so the stiffness is buoyancy only."""
    import capytaine as cpt

    box = cpt.mesh_parallelepiped(
        size=(20.0, 10.0, 5.0), center=(0.0, 0.0, -2.5), resolution=(8, 4, 2), missing_sides={"top"}
    )
    corners = box.vertices[box.faces].reshape(-1, 3)
    path = tmp_path / "box.gdf"
    lines = ["box", "1.0 9.81", "0 0", str(box.nb_faces)]
    lines += [" ".join(f"{c:.6f}" for c in vertex) for vertex in corners]
    path.write_text("\n".join(lines) + "\n")
    db = bem.compute_hydrodynamics(path, [0.5, 1.0], [0.0, 90.0, 180.0, 270.0], progress=False)
    assert db.body_names == ["box"] and not db.gravity_in_stiffness
    c = db["hydrostatic_stiffness"]
    assert c[2, 2] == pytest.approx(RHO * G * 200.0, rel=1e-6)
    assert c[3, 3] == pytest.approx(RHO * G * (20.0 * 10.0**3 / 12 - 1000.0 * 2.5), rel=1e-6)
    assert db.dataset.attrs["heading_symmetry_xz"] == 1
    assert np.all(np.isfinite(db["excitation"])) and "mass_matrix" not in db.dataset


def test_errors(bem, tmp_path):
    from vlfs.errors import InputError

    with pytest.raises(InputError, match="resolution"):
        bem.paper_module_mesh(0.0)
    with pytest.raises(InputError, match="omegas"):
        bem.compute_hydrodynamics(bem.paper_module_body(16.0), [0.5], [0.0], progress=False)
    with pytest.raises(InputError, match="does not exist"):
        bem.compute_hydrodynamics(tmp_path / "missing.stl", [0.5, 1.0], [0.0], progress=False)
