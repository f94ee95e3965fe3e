"""Reader of Capytaine's NetCDF export (``capytaine.export_dataset(..., format="netcdf")``).

Capytaine writes complex values split along a ``complex`` dimension (re, im),
frequencies in rad/s, wave directions in rad, and uses the time dependence
``exp(-i w t)``; its excitation is conjugated into vlfs's ``exp(+i w t)``.
Its ``added_mass[omega, radiating_dof, influenced_dof]`` becomes vlfs's
``added_mass[omega, influenced_dof, radiating_dof]`` (the same dimension names,
row the influenced DOF). Capytaine's hydrostatic
stiffness includes the weight terms when the body was given a centre of mass,
hence ``gravity_in_stiffness=True`` by default.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ..errors import InputError
from .database import DOF_NAMES, HydroDB, unreadable_netcdf
from .retardation import added_mass_inf_from_ogilvie


def _complex(data: xr.DataArray) -> xr.DataArray:
    """Joins the real and imaginary parts of an array split along ``complex``.

    Parameters
    ----------
    data : xarray.DataArray
        With or without a ``complex`` dimension (re, im).

    Returns
    -------
    xarray.DataArray
        Complex, without the ``complex`` dimension (``data`` itself if it had none).
    """
    if "complex" in data.dims:
        return data.sel(complex="re") + 1j * data.sel(complex="im")
    return data


def _finite(data: xr.DataArray) -> xr.DataArray:
    """Where the values of an array are finite.

    Parameters
    ----------
    data : xarray.DataArray
        Any array.

    Returns
    -------
    xarray.DataArray
        Boolean, with the dimensions and coordinates of ``data``.
    """
    return xr.apply_ufunc(np.isfinite, data)


def _dof_order(names: Sequence[str], path: Path) -> tuple[list[str], list[int]]:
    """Capytaine's DOFs in vlfs's order.

    Parameters
    ----------
    names : sequence of str
        Capytaine's DOF names, ``"<body>__<Mode>"`` (or ``"<Mode>"`` for one body).
    path : pathlib.Path
        The file (shown in messages).

    Returns
    -------
    bodies : list of str
        The bodies' names in the order of their first DOF.
    order : list of int
        For each vlfs DOF (body-major, modes in ``DOF_NAMES`` order), its position
        in ``names``.

    Raises
    ------
    InputError
        When a DOF is not a rigid-body mode or a body lacks one of the six.
    """
    bodies: list[str] = []
    position: dict[tuple[str, str], int] = {}
    for k, name in enumerate(names):
        body, _, mode = str(name).rpartition("__")
        if mode.lower() not in DOF_NAMES:
            raise InputError(f"{path}: DOF {name!r} is not a rigid-body mode {DOF_NAMES}")
        if body not in bodies:
            bodies.append(body)
        position[(body, mode.lower())] = k
    order = []
    for body in bodies:
        for mode in DOF_NAMES:
            if (body, mode) not in position:
                raise InputError(
                    f"{path}: body {body or '(unnamed)'!r} has no {mode} DOF; "
                    "vlfs needs all six rigid-body modes"
                )
            order.append(position[(body, mode)])
    return bodies, order


def read_capytaine(
    path: str | Path,
    *,
    reference_points: np.ndarray | None = None,
    gravity_in_stiffness: bool = True,
) -> HydroDB:
    """Reads a Capytaine NetCDF file into a :class:`HydroDB`.

    Frequencies whose coefficients are NaN at the low end of the range (Capytaine
    leaves them so when a low-frequency solve fails) are dropped with a warning.
    Rows at ``omega = inf`` and ``omega = 0`` become ``added_mass_inf`` and
    ``added_mass_zero``; without an infinite frequency, ``added_mass_inf`` is
    fitted with Ogilvie's relation (``added_mass_inf_origin = "ogilvie"``).

    Parameters
    ----------
    path : str or pathlib.Path
        A file written by ``capytaine.export_dataset(..., format="netcdf")``.
    reference_points : numpy.ndarray, optional
        (n_bodies, 3), m: the point each body's rotations are about, which
        Capytaine's export does not record (default the origin).
    gravity_in_stiffness : bool, optional
        Whether the file's hydrostatic stiffness holds the weight terms (it does
        when the body was given a centre of mass).

    Returns
    -------
    HydroDB

    Raises
    ------
    InputError
        When the file cannot be read, is not a Capytaine dataset, lacks a
        rigid-body DOF or ``rho``/``g``/``water_depth``, or has NaN coefficients
        inside its frequency range.
    """
    path = Path(path)
    try:
        with xr.open_dataset(path) as opened:
            data = opened.load()
    except (OSError, ValueError, KeyError) as err:
        raise unreadable_netcdf(path, err) from None
    needed = ("added_mass", "radiation_damping", "excitation_force", "hydrostatic_stiffness")
    missing = [name for name in needed if name not in data]
    if missing:
        raise InputError(f"{path}: not a Capytaine dataset, missing {missing}")

    radiating = [str(v) for v in data.radiating_dof.values]
    influenced = [str(v) for v in data.influenced_dof.values]
    if radiating != influenced:
        raise InputError(
            f"{path}: radiating and influenced DOFs differ; vlfs needs all 6 of each body"
        )
    bodies, order = _dof_order(radiating, path)
    if bodies == [""]:
        bodies = [str(data["body_name"].values) if "body_name" in data.coords else "body"]

    def matrix(name: str) -> xr.DataArray:
        a = data[name].transpose(..., "influenced_dof", "radiating_dof")
        return a.isel(influenced_dof=order, radiating_dof=order)

    added = matrix("added_mass")
    damping = matrix("radiation_damping")
    excitation = (
        _complex(data["excitation_force"])
        .transpose("omega", "wave_direction", "influenced_dof")
        .isel(influenced_dof=order)
        .conj()
    )
    omega = data.omega.values

    bad = ~(
        _finite(added).all(("influenced_dof", "radiating_dof"))
        & _finite(damping).all(("influenced_dof", "radiating_dof"))
        & _finite(excitation).all(("wave_direction", "influenced_dof"))
    ).values
    special = np.isinf(omega) | (omega == 0)
    bad &= ~special
    if bad.any():
        leading = np.flatnonzero(bad)
        regular = np.flatnonzero(~special)
        if not np.array_equal(leading, regular[: leading.size]):
            first = leading[np.flatnonzero(leading != regular[: leading.size])[0]]
            raise InputError(
                f"{path}: coefficients are NaN at omega = {omega[first]:g} rad/s, "
                "inside the frequency range"
            )
        warnings.warn(
            f"{path}: dropped {leading.size} lowest frequencies with NaN coefficients "
            f"(omega = {', '.join(f'{w:g}' for w in omega[leading])} rad/s)",
            stacklevel=2,
        )
    keep = ~bad & ~special

    a_inf_rows = np.flatnonzero(np.isinf(omega))
    zero_rows = np.flatnonzero(omega == 0)
    a = added.values[keep]
    b = damping.values[keep]
    if a_inf_rows.size:
        a_inf, origin = added.values[a_inf_rows[0]], "file"
    else:
        a_inf, _ = added_mass_inf_from_ogilvie(omega[keep], a, b)
        origin = "ogilvie"
    scalars = {key: float(data[key].values) for key in ("rho", "g", "water_depth") if key in data}
    if len(scalars) < 3:
        raise InputError(f"{path}: needs rho, g and water_depth, found {sorted(scalars)}")
    inertia = matrix("inertia_matrix").values if "inertia_matrix" in data else None
    return HydroDB.from_arrays(
        omega=omega[keep],
        added_mass=a,
        damping=b,
        added_mass_inf=a_inf,
        added_mass_zero=added.values[zero_rows[0]] if zero_rows.size else None,
        hydrostatic_stiffness=matrix("hydrostatic_stiffness").values,
        excitation=excitation.values[keep],
        headings=np.rad2deg(data.wave_direction.values),
        rho=scalars["rho"],
        g=scalars["g"],
        water_depth=scalars["water_depth"],
        body_names=bodies,
        reference_points=reference_points,
        gravity_in_stiffness=gravity_in_stiffness,
        source=f"Capytaine {data.attrs.get('capytaine_version', '?')}: {path.name}",
        mass_matrix=inertia,
        added_mass_inf_origin=origin,
    )
