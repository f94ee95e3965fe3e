"""Frequency-domain response of the RMFC model: motion and connector-force RAOs.

At each frequency, ``[-w^2 (M + A(w)) + i w (B(w) + B_lin) + C] xi = X(w)``
with the database's ``A(w)`` and ``B(w)`` interpolated linearly in frequency,
the same restoring, connectors, moorings and fixed DOFs as the time domain,
and the excitation per metre of wave amplitude at the origin (exp(+i w t)).
Connector forces are ``(D + i w E) xi``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .scenario import Scenario
from .simulate import labels


def _interpolate(omega_table: np.ndarray, values: np.ndarray, omega: np.ndarray) -> np.ndarray:
    flat = values.reshape(len(omega_table), -1)
    out = np.stack(
        [np.interp(omega, omega_table, flat[:, k]) for k in range(flat.shape[1])], axis=-1
    )
    return out.reshape((len(omega),) + values.shape[1:])


#: The ways of taking the radiation in the frequency domain: the database's added
#: mass and damping, or those of the kernel the time domain convolves.
RADIATIONS = ("database", "kernel")


def rao(scenario: Scenario, omega: np.ndarray, *, radiation: str = "database") -> xr.Dataset:
    """Motion and connector-force RAOs of a single-heading scenario.

    Parameters
    ----------
    scenario : Scenario
        A scenario with one heading (see
        :meth:`vlfs.scenario.Scenario.with_heading`).
    omega : array_like
        Frequencies (rad/s), within the database's range.
    radiation : {"database", "kernel"}
        Where ``A(w)`` and ``B(w)`` come from. ``"database"``: the database,
        interpolated: the yardstick of the whole time-domain pipeline.
        ``"kernel"``: the time domain's own sampled kernel (``A_inf`` plus
        Ogilvie's transform of ``K`` over the scenario's memory at its ``dt``):
        the yardstick of the time stepper alone.

    Returns
    -------
    xarray.Dataset
        Complex ``motion`` (omega, module, dof) per metre of wave amplitude (m/m,
        rad/m) and ``connector_force`` (omega, connector, direction) (N/m).

    Raises
    ------
    InputError
        If the scenario has more than one heading, a frequency lies outside the
        database's range, or ``radiation`` is unknown.
    """
    heading = scenario.single_heading()
    structure = scenario.structure()
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    motion, loads = transfer_functions(scenario, omega, [heading], radiation=radiation)
    motion, loads = motion[0], loads[0]
    return xr.Dataset(
        {
            "motion": (
                ("omega", "module", "dof"),
                motion.reshape(omega.size, -1, 6),
                {"units": "m/m (surge, sway, heave), rad/m (roll, pitch, yaw)"},
            ),
            "connector_force": (
                ("omega", "connector", "direction"),
                loads.reshape(omega.size, len(structure.connectors), 3),
                {"units": "N/m"},
            ),
        },
        coords={
            "omega": ("omega", omega, {"units": "rad/s"}),
            **labels(structure),
        },
        attrs={
            "heading_deg": heading,
            "radiation": radiation,
            "phase_convention": "exp(+i omega t), wave elevation at the origin",
        },
    )


def transfer_functions(
    scenario: Scenario, omega: np.ndarray, headings: list[float], *, radiation: str = "database"
) -> tuple[np.ndarray, np.ndarray]:
    """Motions (n_h, n_w, 6N) and connector forces (n_h, n_w, 3C) per metre of wave
    amplitude at ``omega`` (rad/s, within the database's range) for each of
    ``headings`` (deg): one factorisation of the impedance a frequency for all of
    them. ``radiation`` as in :func:`rao`.

    Raises
    ------
    InputError
        A frequency outside the database's range, a heading outside its headings,
        an unknown ``radiation``, or links with force-displacement laws (the model is
        not linear; links that can break are taken intact).
    """
    from .errors import InputError
    from .hydro.retardation import damping_and_added_mass_from_kernel

    scenario.require_linear("the frequency-domain response (rao, spectral, longterm)")
    structure = scenario.structure()
    table = structure.hydro.omega
    if omega.min() < table[0] or omega.max() > table[-1]:
        raise InputError(f"omega must lie within the database's {table[0]:g}-{table[-1]:g} rad/s")
    if radiation == "database":
        added = _interpolate(table, structure.added_mass(), omega)
        radiation_damping = _interpolate(table, structure.radiation_damping(), omega)
    elif radiation == "kernel":
        lags = scenario.solver.memory_lags(scenario.time.dt)
        radiation_damping, shift = damping_and_added_mass_from_kernel(
            lags, structure.kernel(lags), omega
        )
        added = structure.added_mass_inf() + shift
    else:
        raise InputError(f"radiation must be one of {RADIATIONS}, got {radiation!r}")
    mass, stiffness, damping = structure.rigid_mass(), structure.restoring(), structure.damping()
    force = np.stack([structure.excitation(omega, float(h)) for h in headings], axis=-1)
    d, e = structure.connector_output()
    free = structure.free
    pick = np.ix_(free, free)
    motion = np.zeros((omega.size, structure.n_dof, len(headings)), dtype=complex)
    for k, w in enumerate(omega):
        impedance = (
            -(w**2) * (mass + added[k]) + 1j * w * (radiation_damping[k] + damping) + stiffness
        )
        motion[k, free] = np.linalg.solve(impedance[pick], force[k, free])
    motion = np.moveaxis(motion, -1, 0)
    loads = motion @ d.T + 1j * omega[None, :, None] * (motion @ e.T)
    return motion, loads
