"""A minimal engine demonstration (``vlfs demo``): a heaving chain struck by a pulse.

N modules of the paper's semi-submersible (2.975e8 kg, water-plane area of
eight 25 m columns) heave on their hydrostatic springs and are joined by
vertical connector springs of 1e12 N/m. A 1e8 N vertical pulse acts on the
first module for 3 s from t = 50 s. Heave only, no radiation memory, so this
shows the stepper alone, not the paper's loads (``examples/paper.toml`` is that):
the connector force's rectangular pulse, and the high-frequency ringing that
average-acceleration Newmark keeps and generalized-alpha damps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .solver import solve_cummins

MODULE_MASS = 2.975e8  # kg
WATERPLANE_AREA = 8 * np.pi * 12.5**2  # m^2
RHO, G = 1025.0, 9.81  # kg/m^3, m/s^2
CONNECTOR_STIFFNESS = 1e12  # N/m


def heaving_chain(n_modules: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass (kg), stiffness (N/m) and connector output matrix (N/m) of the chain."""
    mass = MODULE_MASS * np.eye(n_modules)
    stretch = np.zeros((n_modules - 1, n_modules))  # z_{i+1} - z_i of each joint
    stretch[np.arange(n_modules - 1), np.arange(n_modules - 1)] = -1.0
    stretch[np.arange(n_modules - 1), np.arange(1, n_modules)] = 1.0
    stiffness = RHO * G * WATERPLANE_AREA * np.eye(n_modules)
    stiffness += CONNECTOR_STIFFNESS * stretch.T @ stretch
    # Force the first module of each joint exerts on the second: -k (z_{i+1} - z_i).
    return mass, stiffness, -CONNECTOR_STIFFNESS * stretch


def run_demo(output: Path, n_modules: int = 5, dt: float = 0.05, duration: float = 100.0) -> Path:
    """Runs the chain with Newmark and generalized-alpha and writes the results.

    Parameters
    ----------
    output : pathlib.Path
        Folder for ``demo.nc`` (the connector forces of both schemes) and
        ``demo.png`` (created if needed).
    n_modules : int
        Modules in the chain (>= 2).
    dt : float
        Time step (s).
    duration : float
        Record length (s).

    Returns
    -------
    pathlib.Path
        The NetCDF file written.
    """
    mass, stiffness, connector = heaving_chain(n_modules)
    time = np.arange(round(duration / dt) + 1) * dt
    force = np.zeros((time.size, n_modules))
    force[(time >= 50.0) & (time < 53.0), 0] = 1e8
    schemes: dict[str, float | None] = {"newmark": None, "generalized-alpha": 0.5}  # rho_inf
    runs = [
        solve_cummins(
            mass,
            stiffness,
            force,
            dt,
            scheme=name,
            rho_inf=rho_inf,
            output_displacement=connector,
            store_states=False,
        )
        for name, rho_inf in schemes.items()
    ]
    loads = [run.output for run in runs if run.output is not None]
    data = xr.Dataset(
        {
            "connector_force": (("scheme", "time", "joint"), np.stack(loads), {"units": "N"}),
            "impact_force": (("time",), force[:, 0], {"units": "N"}),
        },
        coords={
            "scheme": list(schemes),
            "time": ("time", time, {"units": "s"}),
            "joint": [f"M{i + 1}-M{i + 2}" for i in range(n_modules - 1)],
        },
        attrs={"description": __doc__.split("\n\n")[0]},
    )
    output.mkdir(parents=True, exist_ok=True)
    path = output / "demo.nc"
    data.to_netcdf(path, engine="h5netcdf")
    plot_demo(data, output / "demo.png")
    return path


def plot_demo(data: xr.Dataset, path: Path) -> None:
    """Connector force at the first joint, both schemes overlaid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
    for scheme in data.scheme.values:
        force = data.connector_force.sel(scheme=scheme).isel(joint=0)
        ax.plot(data.time, force / 1e6, label=str(scheme), lw=0.8)
    ax.set(
        xlabel="time (s)",
        ylabel="vertical force (MN)",
        xlim=(45, 70),
        title=f"joint {data.joint.values[0]}: 100 MN pulse on M1, 50-53 s",
    )
    ax.legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)
