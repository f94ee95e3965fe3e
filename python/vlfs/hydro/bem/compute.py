"""`compute_hydrodynamics`: a body's BEM solution with Capytaine, as a :class:`HydroDB`.

Conventions of the result (those of :mod:`vlfs.hydro.database`): rotations
about each body's reference point (the paper module's water-plane centre on the
still-water line); ``exp(+i w t)``, so the excitation is the complex conjugate
of Capytaine's (``exp(-i w t)``); headings in degrees, the direction the waves
travel to, counter-clockwise from +x; ``added_mass[omega, influenced_dof,
radiating_dof]`` is the force in the influenced DOF due to the motion of the
radiating DOF, as in Capytaine.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr

from ...errors import InputError
from ..database import HydroDB
from ._capytaine import import_capytaine
from .bodies import body_from, components, dof_names, rotation_center
from .buoyancy import RHO, G, check_paper_hydrostatics, hydrostatics, is_paper_module
from .cache import FrequencyCache, problem_key
from .driver import FrequencySolver, SolvedFrequencies, solve_frequencies
from .geometry import MASS, WATERPLANE_AREA, module_mass_matrix
from .symmetry import ALL_HEADINGS, is_xz_symmetric, solved_headings, unfolded_excitation

LOG = logging.getLogger(__name__)


def default_omegas() -> np.ndarray:
    """The frequency grid of the shipped database.

    Returns
    -------
    numpy.ndarray
        0.05 to 2.5 rad/s every 0.05 rad/s (50 values).
    """
    return np.round(np.arange(1, 51) * 0.05, 10)


def _checked_grids(
    omegas: Sequence[float] | np.ndarray,
    headings_deg: Sequence[float] | np.ndarray,
    water_depth: float,
    method: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The frequencies and headings, checked, with the depth and method.

    Parameters
    ----------
    omegas : array_like
        Frequencies, rad/s.
    headings_deg : array_like
        Headings, deg.
    water_depth : float
        Water depth, m.
    method : str
        Capytaine's BEM method.

    Returns
    -------
    omegas : numpy.ndarray
        Sorted, without repeats.
    headings : numpy.ndarray
        As given, flattened.

    Raises
    ------
    InputError
        Fewer than 2 finite positive frequencies, no finite heading, a depth that
        is not positive, or a method other than ``"direct"`` and ``"indirect"``.
    """
    omegas = np.asarray(omegas, dtype=float).ravel()
    if omegas.size < 2 or not np.all(np.isfinite(omegas)) or np.any(omegas <= 0):
        raise InputError(
            "omegas must hold at least 2 finite positive frequencies (rad/s); "
            "infinite and zero frequency are added by compute_hydrodynamics"
        )
    headings = np.asarray(headings_deg, dtype=float).ravel()
    if headings.size == 0 or not np.all(np.isfinite(headings)):
        raise InputError("headings_deg must hold at least one finite heading (degrees)")
    if not (water_depth > 0):
        raise InputError(
            f"water_depth must be positive (np.inf for deep water), got {water_depth!r}"
        )
    if method not in ("direct", "indirect"):
        raise InputError(f"method must be 'direct' or 'indirect', got {method!r}")
    return np.unique(omegas), headings


def _capytaine_excitation(results: dict[float, xr.Dataset], omegas: np.ndarray) -> np.ndarray:
    """Diffraction plus Froude-Krylov force at the solved headings, as Capytaine gives it.

    Parameters
    ----------
    results : dict of float to xarray.Dataset
        :meth:`FrequencySolver.solve`'s results.
    omegas : numpy.ndarray
        The finite frequencies, rad/s.

    Returns
    -------
    numpy.ndarray
        (n_w, n_solved_headings, n), complex, N/m and N m/m, ``exp(-i w t)``.
    """
    total = [results[w]["diffraction"] + results[w]["froude_krylov"] for w in omegas.tolist()]
    return np.stack([x.sel(complex="re").values + 1j * x.sel(complex="im").values for x in total])


def _attributes(
    cpt: Any,
    body: Any,
    *,
    method: str,
    symmetric: bool,
    solved: np.ndarray,
    weight_in_stiffness: bool,
    hydro: dict[str, Any],
    report: list[str],
    solved_now: SolvedFrequencies,
    order: Sequence[float],
) -> dict[str, Any]:
    """The attributes a computed database records about its BEM run.

    Parameters
    ----------
    cpt : types.ModuleType
        Capytaine.
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.
    method : str
        Capytaine's BEM method.
    symmetric : bool
        Whether the heading symmetry was used.
    solved : numpy.ndarray
        The solved headings, deg.
    weight_in_stiffness : bool
        Whether the stiffness holds the weight terms.
    hydro : dict
        :func:`hydrostatics`.
    report : list of str
        :func:`check_paper_hydrostatics` (empty if not the paper's module).
    solved_now : SolvedFrequencies
        The solved frequencies and how long they took.
    order : sequence of float
        Every frequency solved, rad/s.

    Returns
    -------
    dict
    """
    attrs: dict[str, Any] = {
        "capytaine_version": str(cpt.__version__),
        "bem_method": method,
        "n_hull_panels": int(body.mesh.nb_faces),
        "n_lid_panels": int(0 if body.lid_mesh is None else body.lid_mesh.nb_faces),
        "max_panel_radius_m": float(body.mesh_including_lid.faces_radiuses.max()),
        "heading_symmetry_xz": int(symmetric),
        "solved_headings_deg": solved.astype(float),
        "reference_point_note": (
            "rotations about each body's water-plane centre on the still-water line"
        ),
        "stiffness_note": (
            "Capytaine's hydrostatic stiffness, 2-point quadrature; includes the weight terms "
            "-m g z_G in roll and pitch (mass = stated mass)"
            if weight_in_stiffness
            else "Capytaine's hydrostatic stiffness (buoyancy only, no weight terms)"
        ),
        "displaced_volume_m3": np.asarray(hydro["displaced_volume"]),
        "displaced_mass_kg": np.asarray(hydro["displaced_mass"]),
        "mass_kg": np.asarray(hydro["mass"]),
        "waterplane_area_m2": np.asarray(hydro["waterplane_area"]),
        "center_of_buoyancy_m": np.concatenate(hydro["center_of_buoyancy"]),
        "center_of_gravity_m": np.concatenate(hydro["center_of_mass"]),
        "gm_t_m": np.asarray(hydro["gm_t"]),
        "gm_l_m": np.asarray(hydro["gm_l"]),
        "gm_t_effective_m": np.asarray(hydro["gm_t_effective"]),
        "gm_l_effective_m": np.asarray(hydro["gm_l_effective"]),
        "hydrostatics_report": "\n".join(report),
        "wall_time_this_call_s": float(solved_now.elapsed),
        "n_frequencies_solved_now": int(solved_now.n_solved),
    }
    recorded = [solved_now.results[w].attrs.get("solve_seconds") for w in order]
    seconds = [t for t in recorded if t is not None]
    if len(seconds) == len(recorded):  # older cache files did not record it
        attrs["bem_solve_time_s"] = float(sum(seconds))
    return attrs


def compute_hydrodynamics(
    body_or_mesh_path: Any,
    omegas: Sequence[float] | np.ndarray,
    headings_deg: Sequence[float] | np.ndarray = ALL_HEADINGS,
    *,
    rho: float = RHO,
    g: float = G,
    water_depth: float = np.inf,
    cache: str | os.PathLike[str] | None = None,
    progress: bool = True,
    method: str = "direct",
    n_threads: int | None = None,
    zero_frequency: bool = True,
    use_symmetry: bool | None = None,
    lid: bool = True,
    center_of_mass: Sequence[float] | None = None,
    mass: float | None = None,
    mass_matrix: np.ndarray | None = None,
    reference_point: Sequence[float] = (0.0, 0.0, 0.0),
    source: str | None = None,
) -> HydroDB:
    """Radiation and diffraction with Capytaine, converted into a :class:`HydroDB`.

    Solves, for each frequency of ``omegas`` and at omega = inf (``added_mass_inf``)
    and, if ``zero_frequency``, omega = 0 (``added_mass_zero``), the radiation
    problem of every DOF and the diffraction problem at every heading. When every
    component of the body is symmetric about the xz-plane, only the headings
    folded into [0, 180] deg are solved and ``X(-beta) = s X(beta)`` with
    ``s = (+1, -1, +1, -1, +1, -1)`` per body fills the others
    (:mod:`~vlfs.hydro.bem.symmetry`).

    One frequency at a time (:mod:`~vlfs.hydro.bem.driver`): the solver's cached
    matrices are dropped after each (Capytaine otherwise keeps about 1.8 GB per
    frequency on 8,000 panels), every force is checked to be finite, and with
    ``cache`` each frequency is written to NetCDF as soon as it is solved, so a
    killed run resumes where it stopped (:class:`~vlfs.hydro.bem.cache.FrequencyCache`).

    The hydrostatic stiffness (:func:`~vlfs.hydro.bem.buoyancy.hydrostatics`,
    2-point quadrature) is stored, with the check's numbers (displacement,
    water-plane area, metacentric heights), in the database's attrs. For paper
    modules, the check (:func:`~vlfs.hydro.bem.buoyancy.check_paper_hydrostatics`)
    is logged and, without ``mass_matrix``, the stated mass matrix is used.

    Parameters
    ----------
    body_or_mesh_path : capytaine body or mesh, str or os.PathLike
        A body (e.g. :func:`~vlfs.hydro.bem.geometry.paper_module_body`,
        :func:`~vlfs.hydro.bem.geometry.paper_array_body`), a mesh, or the path of
        any mesh file Capytaine reads. A mesh is cut to its immersed part, given
        a lid at z = 0 if ``lid``, and six rigid-body DOFs about
        ``reference_point``.
    omegas : array_like
        At least 2 finite wave frequencies, rad/s, > 0.
    headings_deg : array_like, optional
        Directions the waves travel to, deg (default every 15 deg).
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Acceleration of gravity, m/s^2.
    water_depth : float, optional
        Water depth, m; ``np.inf`` (default) for deep water.
    cache : str or os.PathLike, optional
        A folder for the per-frequency results.
    progress : bool, optional
        Whether to show a progress bar.
    method : {"direct", "indirect"}, optional
        Capytaine's BEM method (the indirect method is 4-7% low in heave, roll
        and pitch damping on the paper's module).
    n_threads : int, optional
        Threads of each solve.
    zero_frequency : bool, optional
        Whether to solve omega = 0 too.
    use_symmetry : bool, optional
        Whether to use the xz-plane heading symmetry (None: when the body has it).
    lid : bool, optional
        For a mesh: whether to generate a lid.
    center_of_mass : sequence of float, optional
        For a mesh: (3,), m, for the weight terms of the stiffness; without it
        the stiffness is buoyancy only and ``gravity_in_stiffness`` is False.
    mass : float, optional
        For a mesh: kg.
    mass_matrix : numpy.ndarray, optional
        (n, n) rigid-body mass matrix to store (kg, kg m, kg m^2).
    reference_point : sequence of float, optional
        For a mesh: (3,), m, the point its rotations are about.
    source : str, optional
        The database's ``source`` (default: Capytaine's version, the method and
        the panels).

    Returns
    -------
    HydroDB
        In vlfs's conventions (see this module's docstring); not symmetrized
        (:func:`~vlfs.hydro.bem.symmetry.symmetrized` does that).

    Raises
    ------
    InputError
        When an argument is out of range or the mesh cannot be read.
    BEMError
        When a solve fails or returns a non-finite value (naming the frequency
        and the problem), or a paper module's hydrostatics are off.
    ImportError
        Without Capytaine 3.
    """
    cpt = import_capytaine()
    omegas, headings = _checked_grids(omegas, headings_deg, water_depth, method)
    body, weight_in_stiffness = body_from(
        body_or_mesh_path,
        lid=lid,
        center_of_mass=center_of_mass,
        mass=mass,
        reference_point=reference_point,
    )
    parts = components(body)
    n = len(dof_names(body))
    symmetric = is_xz_symmetric(body) if use_symmetry is None else bool(use_symmetry)
    solved, heading_index, mirror = solved_headings(headings, symmetric)

    hydro = hydrostatics(body, rho=rho, g=g)
    is_paper = is_paper_module(body, hydro)
    report = check_paper_hydrostatics(hydro, rho=rho, g=g) if is_paper else []
    for line in report:
        LOG.info("%s", line)
    if mass_matrix is None and is_paper:
        mass_matrix = np.zeros((n, n))
        for k in range(len(parts)):
            mass_matrix[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = module_mass_matrix()

    frequency_cache = (
        None
        if cache is None
        else FrequencyCache(cache, problem_key(body, rho, g, water_depth, solved, method))
    )
    solver = FrequencySolver(
        body,
        rho=rho,
        g=g,
        water_depth=water_depth,
        wave_directions=np.radians(solved),
        method=method,
        n_threads=n_threads,
    )
    order = [np.inf, *([0.0] if zero_frequency else []), *omegas.tolist()]
    solved_now = solve_frequencies(solver, order, cache=frequency_cache, progress=progress)
    results = solved_now.results

    # --- conversion into vlfs's conventions ---
    finite = omegas.tolist()
    excitation = unfolded_excitation(
        np.conj(_capytaine_excitation(results, omegas)), heading_index, mirror, len(parts)
    )
    source = source or (
        f"Capytaine {cpt.__version__} ({method} method), {body.mesh.nb_faces} hull + "
        f"{0 if body.lid_mesh is None else body.lid_mesh.nb_faces} lid panels"
        f"{', xz heading symmetry' if symmetric else ''}"
    )
    db = HydroDB.from_arrays(
        omega=omegas,
        added_mass=np.stack([results[w]["added_mass"].values for w in finite]),
        damping=np.stack([results[w]["damping"].values for w in finite]),
        added_mass_inf=results[np.inf]["added_mass"].values,
        hydrostatic_stiffness=hydro["stiffness"],
        excitation=excitation,
        headings=headings,
        rho=rho,
        g=g,
        water_depth=water_depth,
        body_names=[c.name for c in parts],
        reference_points=np.array([rotation_center(c) for c in parts]),
        gravity_in_stiffness=weight_in_stiffness,
        source=source,
        added_mass_zero=results[0.0]["added_mass"].values if zero_frequency else None,
        mass_matrix=mass_matrix,
        added_mass_inf_origin="file",
    )
    attrs = db.dataset.attrs
    attrs.update(
        _attributes(
            cpt,
            body,
            method=method,
            symmetric=symmetric,
            solved=solved,
            weight_in_stiffness=weight_in_stiffness,
            hydro=hydro,
            report=report,
            solved_now=solved_now,
            order=order,
        )
    )
    if is_paper:
        attrs["c33_over_rho_g_awp"] = float(hydro["stiffness"][2, 2] / (rho * g * WATERPLANE_AREA))
        attrs["displacement_over_stated_mass"] = float(hydro["displaced_mass"][0] / MASS)
    return db
