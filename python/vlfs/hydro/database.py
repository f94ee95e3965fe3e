"""`HydroDB`: frequency-domain hydrodynamic coefficients of one or more rigid bodies.

A thin wrapper around an :class:`xarray.Dataset` whose every array names its
axes. Dimensions: ``omega`` (rad/s, increasing), ``heading`` (deg),
``influenced_dof`` and ``radiating_dof`` (DOF indices, ``6 * n_bodies``; DOF
``k`` is mode ``k % 6`` of body ``k // 6``, modes surge, sway, heave, roll,
pitch, yaw about the body's reference point), ``body`` and ``xyz``. The DOF
dimensions are Capytaine's: a matrix's row is the DOF the force acts on, its
column the DOF whose motion causes it.

Variables (SI, per body DOF: kg, kg m, kg m^2 and N s/m, ...):

- ``added_mass`` and ``damping`` (omega, influenced_dof, radiating_dof):
  ``A(w)`` and ``B(w)``;
- ``added_mass_inf`` (influenced_dof, radiating_dof): ``A`` at infinite frequency;
- ``hydrostatic_stiffness`` (influenced_dof, radiating_dof): N/m, N, N m;
  attribute ``gravity_in_stiffness`` says whether the roll/pitch terms
  ``-m g z_G`` of the body's weight are included;
- ``excitation`` (omega, heading, influenced_dof), complex: diffraction plus
  Froude-Krylov force per metre of wave amplitude (N/m, N m/m);
- ``reference_point`` (body, xyz): m, in the database's frame;
- optional ``added_mass_zero`` and ``mass_matrix`` (influenced_dof, radiating_dof).

Files written before the DOF dimensions took Capytaine's names (format
``vlfs-hydro-1``, dimensions ``i`` and ``j``) are read with them renamed.

Phase convention (every reader and writer converts to and from it, as WAMIT
does): the incident wave elevation at the frame's origin is
``eta(t) = Re{a exp(i w t)}`` and the excitation force is
``F(t) = Re{a X(w, beta) exp(i w t)}``; heading ``beta`` is the direction the
waves travel to, counter-clockwise from +x (0 deg: waves travel toward +x).
Capytaine and NEMOH use ``exp(-i w t)``: their ``X`` is the conjugate of ours.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import InputError
from .retardation import KernelReport, find_spikes, kernel_from_damping, report

DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")
PHASE_CONVENTION = (
    "eta(t) = Re{a exp(i omega t)} at the origin; F(t) = Re{a X exp(i omega t)}; "
    "heading = direction of travel, counter-clockwise from +x"
)
#: The ``format`` attribute of the NetCDF files :meth:`HydroDB.to_netcdf` writes.
FORMAT_MARKER = "vlfs-hydro-2"
#: The DOF dimensions of the matrices: row (the force's DOF), column (the motion's DOF).
DOF_DIMS = ("influenced_dof", "radiating_dof")
#: Earlier formats :meth:`HydroDB.from_netcdf` reads, and how their dimensions are renamed.
OLD_FORMATS = {"vlfs-hydro-1": {"i": "influenced_dof", "j": "radiating_dof"}}
#: Every value of the ``format`` attribute that marks a vlfs database.
READABLE_FORMATS = (FORMAT_MARKER, *OLD_FORMATS)
MATRICES = ("added_mass_inf", "hydrostatic_stiffness", "added_mass_zero", "mass_matrix")


def unreadable_netcdf(path: str | Path, err: BaseException) -> InputError:
    """The error for a file at ``path`` that xarray cannot open (``err``), in one line."""
    message = (str(err).strip().splitlines() or [type(err).__name__])[0]
    if "did not find a match" in message:
        message = "it is neither NetCDF nor HDF5 (empty, truncated, or another kind of file)"
    return InputError(f"{path}: cannot be read as NetCDF: {message}")


class HydroDB:
    """Hydrodynamic database of ``n_bodies`` rigid bodies (6 DOF each).

    Build one with a reader (:func:`vlfs.read_hydro`), :meth:`from_arrays`, or
    by wrapping a dataset of the layout in this module's docstring.

    Parameters
    ----------
    dataset : xarray.Dataset
        Variables, dimensions and attributes of the layout in this module's
        docstring.

    Raises
    ------
    InputError
        Naming the first variable or attribute that does not fit the layout.
    """

    def __init__(self, dataset: xr.Dataset) -> None:
        self.dataset = dataset
        self._check()

    @classmethod
    def from_arrays(
        cls,
        *,
        omega: Sequence[float] | np.ndarray,
        added_mass: np.ndarray,
        damping: np.ndarray,
        added_mass_inf: np.ndarray,
        hydrostatic_stiffness: np.ndarray,
        excitation: np.ndarray,
        headings: Sequence[float] | np.ndarray,
        rho: float,
        g: float,
        water_depth: float,
        body_names: Sequence[str] = ("body",),
        reference_points: np.ndarray | None = None,
        gravity_in_stiffness: bool = False,
        source: str = "",
        added_mass_zero: np.ndarray | None = None,
        mass_matrix: np.ndarray | None = None,
        added_mass_inf_origin: str = "file",
    ) -> HydroDB:
        """Assembles a database from arrays in this module's units and phase convention.

        Parameters
        ----------
        omega : array_like
            (n_w,) wave frequencies, rad/s, increasing.
        added_mass, damping : numpy.ndarray
            (n_w, n, n): ``A(w)`` (kg, kg m, kg m^2) and ``B(w)`` (N s/m, N s, N m s),
            row the influenced DOF, column the radiating DOF.
        added_mass_inf : numpy.ndarray
            (n, n): added mass at infinite frequency.
        hydrostatic_stiffness : numpy.ndarray
            (n, n): N/m, N, N m.
        excitation : numpy.ndarray
            (n_w, n_headings, n), complex: force per metre of wave amplitude (N/m,
            N m/m), ``exp(+i w t)``.
        headings : array_like
            (n_headings,) directions the waves travel to, deg, counter-clockwise from +x.
        rho : float
            Water density, kg/m^3.
        g : float
            Acceleration of gravity, m/s^2.
        water_depth : float
            Water depth, m; ``inf`` for deep water.
        body_names : sequence of str, optional
            One per body (``n = 6 * len(body_names)``).
        reference_points : numpy.ndarray, optional
            (n_bodies, 3), m: the point each body's rotations are about (default
            the origin).
        gravity_in_stiffness : bool, optional
            Whether the stiffness holds the weight terms ``-m g z_G``.
        source : str, optional
            Where the data came from (shown in messages).
        added_mass_zero, mass_matrix : numpy.ndarray, optional
            (n, n): added mass at zero frequency; rigid-body mass matrix about the
            reference points (kg, kg m, kg m^2).
        added_mass_inf_origin : str, optional
            How ``added_mass_inf`` was obtained (``"file"``, ``"ogilvie"``,
            ``"highest-frequency"``).

        Returns
        -------
        HydroDB

        Raises
        ------
        InputError
            When the arrays do not fit together (see :class:`HydroDB`).
        """
        n = np.shape(added_mass_inf)[0]
        variables: dict[str, Any] = {
            "added_mass": (("omega", *DOF_DIMS), np.asarray(added_mass, dtype=float)),
            "damping": (("omega", *DOF_DIMS), np.asarray(damping, dtype=float)),
            "added_mass_inf": (DOF_DIMS, np.asarray(added_mass_inf, dtype=float)),
            "hydrostatic_stiffness": (DOF_DIMS, np.asarray(hydrostatic_stiffness, dtype=float)),
            "excitation": (
                ("omega", "heading", DOF_DIMS[0]),
                np.asarray(excitation, dtype=complex),
            ),
            "reference_point": (
                ("body", "xyz"),
                np.zeros((len(body_names), 3))
                if reference_points is None
                else np.asarray(reference_points, dtype=float),
            ),
        }
        for name, value in (("added_mass_zero", added_mass_zero), ("mass_matrix", mass_matrix)):
            if value is not None:
                variables[name] = (DOF_DIMS, np.asarray(value, dtype=float))
        dataset = xr.Dataset(
            variables,
            coords={
                "omega": ("omega", np.asarray(omega, dtype=float), {"units": "rad/s"}),
                "heading": ("heading", np.asarray(headings, dtype=float), {"units": "deg"}),
                DOF_DIMS[0]: np.arange(n),
                DOF_DIMS[1]: np.arange(n),
                "body": list(body_names),
                "xyz": ["x", "y", "z"],
            },
            attrs={
                "rho": float(rho),
                "g": float(g),
                "water_depth": float(water_depth),
                "gravity_in_stiffness": int(bool(gravity_in_stiffness)),
                "added_mass_inf_origin": added_mass_inf_origin,
                "source": source,
                "phase_convention": PHASE_CONVENTION,
                "format": FORMAT_MARKER,
            },
        )
        return cls(dataset)

    # --- what it holds -------------------------------------------------------

    @property
    def omega(self) -> np.ndarray:
        """Wave frequencies (rad/s), increasing."""
        return self.dataset.omega.values

    @property
    def headings(self) -> np.ndarray:
        """Wave headings (deg)."""
        return self.dataset.heading.values

    @property
    def n_dof(self) -> int:
        """Number of DOFs, 6 per body."""
        return self.dataset.sizes[DOF_DIMS[0]]

    @property
    def body_names(self) -> list[str]:
        """The bodies' names, in DOF order."""
        return [str(b) for b in self.dataset.body.values]

    @property
    def rho(self) -> float:
        """Water density (kg/m^3)."""
        return float(self.dataset.attrs["rho"])

    @property
    def g(self) -> float:
        """Acceleration of gravity (m/s^2)."""
        return float(self.dataset.attrs["g"])

    @property
    def water_depth(self) -> float:
        """Water depth (m); ``inf`` for deep water."""
        return float(self.dataset.attrs["water_depth"])

    @property
    def gravity_in_stiffness(self) -> bool:
        """Whether ``hydrostatic_stiffness`` holds the weight terms ``-m g z_G``."""
        return bool(self.dataset.attrs["gravity_in_stiffness"])

    def __getitem__(self, name: str) -> np.ndarray:
        """The values of variable ``name`` as a numpy array.

        Parameters
        ----------
        name : str
            A variable of the dataset, e.g. ``"added_mass"``.

        Returns
        -------
        numpy.ndarray
        """
        return self.dataset[name].values

    def dof_label(self, i: int) -> str:
        """The label ``"<body>.<mode>"`` of DOF ``i``.

        Parameters
        ----------
        i : int
            DOF index, ``0 .. n_dof - 1``.

        Returns
        -------
        str
        """
        return f"{self.body_names[i // 6]}.{DOF_NAMES[i % 6]}"

    def __repr__(self) -> str:
        w = self.omega
        return (
            f"<HydroDB {len(self.body_names)} body(ies) {self.body_names}, {w.size} frequencies "
            f"{w[0]:.3g}-{w[-1]:.3g} rad/s, {self.headings.size} headings, "
            f"depth {self.water_depth} m, "
            f"source {self.dataset.attrs.get('source', '')!r}>"
        )

    # --- time domain -------------------------------------------------------------

    def damping_without_spikes(self) -> np.ndarray:
        """``damping`` with isolated irregular-frequency spikes removed.

        The spikes of each diagonal entry (:func:`~vlfs.hydro.retardation.find_spikes`)
        are replaced by linear interpolation over frequency, in the whole row and
        column of the DOF at those frequencies; a warning names them.

        Returns
        -------
        numpy.ndarray
            (n_w, n, n), N s/m, N s, N m s.
        """
        damping = self["damping"].copy()
        omega = self.omega
        for i in range(self.n_dof):
            spikes = find_spikes(omega, damping[:, i, i])
            if spikes.size:
                keep = np.setdiff1d(np.arange(omega.size), spikes)
                for j in range(self.n_dof):
                    for row, col in ((i, j), (j, i)):
                        damping[spikes, row, col] = np.interp(
                            omega[spikes], omega[keep], damping[keep, row, col]
                        )
                warnings.warn(
                    f"{self.dataset.attrs.get('source', 'database')}: {self.dof_label(i)} damping "
                    f"spikes removed at omega = {', '.join(f'{w:g}' for w in omega[spikes])} rad/s",
                    stacklevel=2,
                )
        return damping

    def retardation(self, t: np.ndarray, *, remove_spikes: bool = False) -> np.ndarray:
        """Radiation kernel ``K(t) = 2/pi int B(w) cos(w t) dw``.

        Integrated exactly for piecewise-linear ``B``; see
        :mod:`vlfs.hydro.retardation` for the treatment of the frequency range's ends.

        Parameters
        ----------
        t : numpy.ndarray
            (n_t,) times, s.
        remove_spikes : bool, optional
            Use :meth:`damping_without_spikes` instead of ``damping``.

        Returns
        -------
        numpy.ndarray
            (n_t, n, n), N/m, N, N m (N s/m per s, ...).
        """
        damping = self.damping_without_spikes() if remove_spikes else self["damping"]
        return kernel_from_damping(self.omega, damping, np.asarray(t, dtype=float))

    def kernel_report(
        self, memory: float, dt: float = 0.05, tolerance: float = 1e-2
    ) -> KernelReport:
        """How well a memory length captures each DOF's kernel.

        Parameters
        ----------
        memory : float
            Memory length, s.
        dt : float, optional
            Time step, s.
        tolerance : float, optional
            Relative size of the kernel's tail deemed negligible.

        Returns
        -------
        KernelReport
            See :func:`vlfs.hydro.retardation.report`.
        """
        return report(self.omega, self["damping"], memory, dt=dt, tolerance=tolerance)

    # --- wave forces -----------------------------------------------------------

    def heading_weights(self, heading: float) -> list[tuple[int, float]]:
        """Database headings and weights that interpolate a heading linearly on the circle.

        Parameters
        ----------
        heading : float
            Direction the waves travel to, deg.

        Returns
        -------
        list of (int, float)
            Indices into :attr:`headings` and their weights (one heading with
            weight 1 when it is in the database).

        Raises
        ------
        InputError
            When ``heading`` is in a gap of the database's headings wider than
            1.5 times their typical spacing (or 180 deg), i.e. outside them.
        """
        table = np.mod(self.headings, 360.0)
        target = float(np.mod(heading, 360.0))
        exact = np.flatnonzero(np.abs(np.mod(table - target + 180.0, 360.0) - 180.0) < 1e-9)
        if exact.size:
            return [(int(exact[0]), 1.0)]
        order = np.argsort(table)
        ring = table[order]
        if ring.size < 2:
            raise InputError(
                f"heading {heading} deg is outside the database, which has only "
                f"{self.headings[0]:g} deg"
            )
        gaps = np.diff(np.concatenate([ring, [ring[0] + 360.0]]))
        after = int(np.searchsorted(ring, target)) % ring.size  # first heading above target
        before = (after - 1) % ring.size
        gap = gaps[before]
        if gap > 1.5 * np.median(gaps) or gap >= 180.0:
            raise InputError(
                f"heading {heading} deg is outside the database's headings "
                f"({', '.join(f'{h:g}' for h in self.headings)} deg)"
            )
        w = np.mod(target - ring[before], 360.0) / gap
        return [(int(order[before]), 1.0 - w), (int(order[after]), w)]

    def excitation_at(self, omega: np.ndarray, heading: float) -> np.ndarray:
        """Excitation per metre of amplitude at given frequencies and one heading.

        Linear in real and imaginary parts over frequency and heading. Above the
        last frequency it is zero, below the first it keeps the first frequency's
        value (:meth:`vlfs.structure.Structure.wave_phasors` says when that matters).

        Parameters
        ----------
        omega : numpy.ndarray
            (n_w,) frequencies, rad/s.
        heading : float
            Direction the waves travel to, deg.

        Returns
        -------
        numpy.ndarray
            (n_w, n), complex, N/m and N m/m, ``exp(+i w t)``.

        Raises
        ------
        InputError
            When ``heading`` is outside the database's headings
            (:meth:`heading_weights`).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        table = np.asarray(
            sum(w * self["excitation"][:, k, :] for k, w in self.heading_weights(heading))
        )
        known = self.omega
        out = np.empty((omega.size, self.n_dof), dtype=complex)
        for i in range(self.n_dof):
            out[:, i] = np.interp(omega, known, table[:, i].real) + 1j * np.interp(
                omega, known, table[:, i].imag
            )
        out[omega > known[-1]] = 0.0
        return out

    # --- files -----------------------------------------------------------------

    def to_netcdf(self, path: str | Path) -> Path:
        """Writes the database to NetCDF (complex values split along ``complex`` = re, im).

        Parameters
        ----------
        path : str or pathlib.Path
            The file to write (replaced if it exists).

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        path = Path(path)
        data = self.dataset.copy()
        x = data["excitation"]
        data["excitation"] = xr.concat([x.real, x.imag], dim="complex").transpose(..., "complex")
        data = data.assign_coords(complex=["re", "im"])
        data.to_netcdf(path, engine="h5netcdf")
        return path

    @classmethod
    def from_netcdf(cls, path: str | Path) -> HydroDB:
        """Reads a file written by :meth:`to_netcdf`, of this or an earlier vlfs.

        Parameters
        ----------
        path : str or pathlib.Path
            A NetCDF file whose ``format`` attribute is one of ``READABLE_FORMATS``;
            an earlier format's dimensions are renamed (``OLD_FORMATS``).

        Returns
        -------
        HydroDB

        Raises
        ------
        InputError
            When the file is not a vlfs database, or does not fit the layout.
        """
        try:
            with xr.open_dataset(path, engine="h5netcdf") as opened:
                data = opened.load()
        except (OSError, ValueError, KeyError) as err:
            raise unreadable_netcdf(path, err) from None
        marker = data.attrs.get("format")
        if marker not in READABLE_FORMATS:
            raise InputError(
                f"{path}: not a vlfs hydrodynamic database (attribute format "
                f"{marker!r}, expected one of {list(READABLE_FORMATS)})"
            )
        if marker in OLD_FORMATS:
            data = data.rename(OLD_FORMATS[marker])
            data.attrs["format"] = FORMAT_MARKER
        x = data["excitation"]
        data["excitation"] = x.sel(complex="re") + 1j * x.sel(complex="im")
        return cls(data.drop_vars("complex"))

    # --- checks ------------------------------------------------------------

    def _check(self) -> None:
        """Checks the dataset against the layout of this module's docstring.

        Raises
        ------
        InputError
            Naming the first variable, dimension or attribute that does not fit.
        """
        data = self.dataset
        where = data.attrs.get("source") or "hydrodynamic database"
        required = {
            "added_mass": ("omega", *DOF_DIMS),
            "damping": ("omega", *DOF_DIMS),
            "added_mass_inf": DOF_DIMS,
            "hydrostatic_stiffness": DOF_DIMS,
            "excitation": ("omega", "heading", DOF_DIMS[0]),
            "reference_point": ("body", "xyz"),
        }
        for name, dims in required.items():
            if name not in data:
                raise InputError(f"{where}: variable {name!r} is missing")
            if data[name].dims != dims:
                raise InputError(
                    f"{where}: {name!r} must have dimensions {dims}, got {data[name].dims}"
                )
        for name in MATRICES[2:]:
            if name in data and data[name].dims != DOF_DIMS:
                raise InputError(f"{where}: {name!r} must have dimensions {DOF_DIMS}")
        for key in ("rho", "g", "water_depth"):
            value = data.attrs.get(key)
            if not isinstance(value, (int, float, np.floating)) or not value > 0:
                raise InputError(
                    f"{where}: attribute {key!r} must be a positive number, got {value!r}"
                )
        n, n_radiating = data.sizes[DOF_DIMS[0]], data.sizes[DOF_DIMS[1]]
        if n_radiating != n or n != 6 * data.sizes["body"]:
            raise InputError(
                f"{where}: {n} x {n_radiating} DOFs for {data.sizes['body']} bodies; "
                "expected 6 DOFs per body"
            )
        omega = data.omega.values
        if (
            omega.size < 2
            or not np.all(np.isfinite(omega))
            or np.any(omega <= 0)
            or np.any(np.diff(omega) <= 0)
        ):
            raise InputError(
                f"{where}: omega must hold >= 2 finite, positive, increasing frequencies"
            )
        if not np.all(np.isfinite(data.heading.values)):
            raise InputError(f"{where}: headings must be finite")
        for variable in data.data_vars:
            values = data[variable].values
            if values.dtype.kind in "fc" and not np.all(np.isfinite(values)):
                index = tuple(int(k) for k in np.argwhere(~np.isfinite(values))[0])
                labels = dict(zip(data[variable].dims, index, strict=True))
                raise InputError(f"{where}: {variable} is not finite at {labels}")
