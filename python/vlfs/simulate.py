"""Time-domain simulation of a scenario: the Cummins equation of the RMFC model."""

from __future__ import annotations

import hashlib
import warnings
from typing import Any

import numpy as np
import xarray as xr

from . import cache
from .errors import InputError
from .hydro import DOF_NAMES, statespace
from .hydro.passivity import PassivityError
from .hydro.statespace import StateSpace, fit_kernel
from .scenario import Scenario
from .sea import WaveComponents
from .solver import solve_cummins
from .structure import Structure

DIRECTIONS = ("x", "y", "z")


def ramp_factor(t: np.ndarray, ramp: float) -> np.ndarray:
    """Cosine start-up ramp ``(1 - cos(pi t / ramp)) / 2`` for ``t < ramp``, then 1."""
    if ramp <= 0:
        return np.ones_like(t)
    return np.where(t < ramp, 0.5 * (1 - np.cos(np.pi * np.minimum(t, ramp) / ramp)), 1.0)


def wave_force(
    structure: Structure, scenario: Scenario, t: np.ndarray, waves: WaveComponents | None = None
) -> np.ndarray:
    """Excitation (n_t, 6N) in N and N m of ``waves`` (default: the scenario's sea),
    ramped, summed over components."""
    waves = scenario.waves() if waves is None else waves
    phasors = structure.wave_phasors(waves)
    force = np.zeros((t.size, structure.n_dof))
    for start in range(0, t.size, 4096):  # bounded memory for long records
        chunk = t[start : start + 4096]
        force[start : start + chunk.size] = (
            np.exp(1j * np.outer(chunk, waves.omega)) @ phasors
        ).real
    return force * ramp_factor(t, scenario.time.ramp)[:, None]


def labels(structure: Structure) -> dict[str, list[str]]:
    """Coordinates naming modules, DOFs, connectors and force directions."""
    return {
        "module": [m.name for m in structure.modules],
        "dof": list(DOF_NAMES),
        "connector": [c.name for c in structure.connectors],
        "direction": list(DIRECTIONS),
    }


def memory_lags(scenario: Scenario) -> np.ndarray:
    """Kernel sample times (s): 0 to ``[solver] memory`` by ``[time] dt``."""
    return scenario.solver.memory_lags(scenario.time.dt)


def model_arrays(structure: Structure, scenario: Scenario) -> dict[str, Any]:
    """The engine's arguments for the structure's free DOFs: ``mass`` (``M + A_inf``),
    ``stiffness``, ``damping``, ``kernel`` over the scenario's memory at its ``dt``,
    the connector-force output matrices, and the scheme's parameters."""
    solver, lags = scenario.solver, memory_lags(scenario)
    free = structure.free
    pick = np.ix_(free, free)
    d, e = structure.connector_output()

    def contiguous(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a)

    return dict(
        mass=contiguous((structure.rigid_mass() + structure.added_mass_inf())[pick]),
        stiffness=contiguous(structure.restoring()[pick]),
        damping=contiguous(structure.damping()[pick]),
        kernel=contiguous(structure.kernel(lags)[:, free][:, :, free]),
        output_displacement=contiguous(d[:, free]) if d.size else None,
        output_velocity=contiguous(e[:, free]) if e.size else None,
        scheme=solver.scheme,
        beta=solver.beta,
        gamma=solver.gamma,
        rho_inf=solver.rho_inf,
    )


_FITS: dict[bytes, StateSpace] = {}


#: A fit whose passivity correction moves an entry by more than this fraction of
#: its peak is warned about (:func:`radiation_fit`).
CORRECTION_WARNING = 1e-2


def radiation_fit(scenario: Scenario, kernel: np.ndarray) -> StateSpace | None:
    """The state-space fit of ``kernel`` (the engine's, on the free DOFs) when
    ``[solver] radiation = "state-space"``, to ``state_space_tolerance``, made passive
    unless ``state_space_passive = false``; else ``None``; warns when the passivity
    correction exceeds ``CORRECTION_WARNING``. The last fits are kept,
    so the cases of a campaign fit once, and each is stored in :mod:`vlfs.cache`
    (a fit is the same in every run), so later runs do not fit again."""
    solver = scenario.solver
    if solver.radiation != "state-space":
        return None
    tolerance, passive, dt = solver.tolerance, solver.passive, scenario.time.dt
    key = hashlib.sha256(
        kernel.tobytes() + np.array([dt, tolerance, passive, *kernel.shape]).tobytes()
    ).digest()
    if key not in _FITS:
        if kernel.shape[0] < 8:
            raise InputError(
                f"{scenario.source}: [solver] memory: a state-space fit needs at least 7 steps "
                f"of memory ({7 * dt:g} s), got {(kernel.shape[0] - 1) * dt:g} s"
            )

        def make() -> StateSpace:
            try:
                return fit_kernel(kernel, dt, tolerance=tolerance, passive=passive)
            except PassivityError as err:
                raise InputError(
                    f"{scenario.source}: [solver] state_space_passive: {err}. The database's "
                    "damping may be cut off or negative at some frequency (see "
                    "HydroDB.kernel_report); state_space_passive = false keeps the fit as it is"
                ) from None
            except InputError as err:
                raise InputError(
                    f"{scenario.source}: [solver] state_space_tolerance: {err}"
                ) from None

        name = f"statespace-{hashlib.sha256(key + statespace.FITTING).hexdigest()}.npz"
        fit = cache.cached(name, make, StateSpace.save, StateSpace.load)
        if len(_FITS) >= 4:
            _FITS.pop(next(iter(_FITS)))
        _FITS[key] = fit
    fit = _FITS[key]
    if fit.correction > CORRECTION_WARNING:
        warnings.warn(
            f'{scenario.source}: [solver] radiation = "state-space": the passivity '
            f"correction moved the fit by {fit.correction:.1%} of an entry's peak, so its "
            "loads may be several times that off the convolution's (on the paper's example "
            "at 60 s of memory, 1.3% left them 8.7% RMS off; at its 120 s, 0.3% and 0.8%). "
            "The kernel may be cut where it is far from passive (lengthen [solver] memory; "
            "HydroDB.kernel_report) or state_space_tolerance coarse",
            stacklevel=3,
        )
    return fit


def radiation_attributes(scenario: Scenario, fit: StateSpace | None) -> dict[str, Any]:
    """Result attributes naming the radiation model and, for a fit, its size and errors."""
    if fit is None:
        return {"radiation": "convolution"}
    return {
        "radiation": "state-space",
        "state_space_tolerance": scenario.solver.tolerance,
        "state_space_states": fit.states,
        "state_space_passive": int(scenario.solver.passive),
        "state_space_error": fit.error,
        "state_space_correction": fit.correction,
        "state_space_kernel_error": fit.kernel_error,
    }


def simulate(scenario: Scenario, *, waves: WaveComponents | None = None) -> xr.Dataset:
    """Runs a single-heading scenario in the time domain.

    Returns a dataset with ``connector_force`` (time, connector, direction) in N
    (the force the first module of each connector exerts on the second),
    ``motion`` (time, module, dof) in m and rad about each module's reference
    point, ``wave_elevation`` (time) in m at the global origin and
    ``impact_force`` (time, impact, direction) in N; the attributes hold the
    scenario text, the package version, the seed, the units and the radiation
    model (``radiation``; for ``"state-space"`` the fit's ``state_space_states``,
    ``state_space_error``, the relative frequency-response error, and
    ``state_space_kernel_error``, see :class:`vlfs.hydro.statespace.StateSpace`). ``waves``
    replaces the scenario's sea (e.g. a campaign seed's realisation).
    """
    from . import __version__

    heading = scenario.single_heading()
    structure = scenario.structure()
    dt = scenario.time.dt
    t = scenario.time.samples()

    waves = scenario.waves() if waves is None else waves
    impacts = scenario.impact_loads()
    impact_history = np.zeros((t.size, len(impacts), 3))
    for k, impact in enumerate(impacts):
        impact_history[:, k] = np.outer(impact.factor(t), impact.force)

    def external_force(t: np.ndarray) -> np.ndarray:
        force = wave_force(structure, scenario, t, waves) + structure.impact_force(impacts, t)
        return np.ascontiguousarray(force[:, structure.free])

    model = model_arrays(structure, scenario)
    fit = radiation_fit(scenario, model["kernel"])
    midpoint = external_force(t[:-1] + dt / 2) if model["scheme"] == "rk4" else None
    result = solve_cummins(
        model.pop("mass"),
        model.pop("stiffness"),
        external_force(t),
        dt,
        **model,
        state_space=fit,
        force_midpoint=midpoint,
    )
    motion = np.zeros((t.size, structure.n_dof))
    motion[:, structure.free] = result.displacement
    n_conn = len(structure.connectors)
    loads = (result.output if result.output is not None else np.zeros((t.size, 0))).reshape(
        t.size, n_conn, 3
    )
    hydro = structure.hydro
    return xr.Dataset(
        {
            "connector_force": (
                ("time", "connector", "direction"),
                loads,
                {"units": "N", "description": "force the first module exerts on the second"},
            ),
            "motion": (
                ("time", "module", "dof"),
                motion.reshape(t.size, -1, 6),
                {"units": "m (surge, sway, heave), rad (roll, pitch, yaw)"},
            ),
            "wave_elevation": (
                ("time",),
                waves.elevation(0.0, 0.0, t, hydro.g, hydro.water_depth)
                * ramp_factor(t, scenario.time.ramp),
                {"units": "m"},
            ),
            "impact_force": (("time", "impact", "direction"), impact_history, {"units": "N"}),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            **labels(structure),
            "impact": scenario.impact_names(),
        },
        attrs={
            "title": scenario.title,
            "heading_deg": heading,
            "seed": scenario.sea.seed,
            "scheme": scenario.solver.scheme,
            "memory_s": float(memory_lags(scenario)[-1]),
            **radiation_attributes(scenario, fit),
            "vlfs_version": __version__,
            "hydro_source": str(hydro.dataset.attrs.get("source", "")),
            "scenario": scenario.text,
        },
    )
