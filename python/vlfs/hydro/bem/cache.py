"""A folder of per-frequency BEM results, so that a killed run resumes where it stopped.

Each solved frequency is one NetCDF file named by a digest of everything its
result depends on (:func:`problem_key`) and by the frequency. A file whose
recorded key differs from the folder's is solved again.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ...atomic import write_netcdf
from ._capytaine import import_capytaine
from .bodies import dof_names


def frequency_label(omega: float) -> str:
    """A frequency as it appears in file names and messages.

    Parameters
    ----------
    omega : float
        Frequency, rad/s, ``0`` and ``inf`` included.

    Returns
    -------
    str
        ``"zero"``, ``"inf"``, or the value with 8 decimals.
    """
    if omega == 0:
        return "zero"
    if np.isinf(omega):
        return "inf"
    return f"{omega:.8f}"


def problem_key(
    body: Any, rho: float, g: float, water_depth: float, headings: np.ndarray, method: str
) -> str:
    """Digest of everything a per-frequency result depends on.

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        Its hull and lid panels (centres, areas, mesh types) and its DOFs (names,
        directions, rotation centres).
    rho : float
        Water density, kg/m^3.
    g : float
        Acceleration of gravity, m/s^2.
    water_depth : float
        Water depth, m.
    headings : numpy.ndarray
        The solved headings, deg.
    method : str
        Capytaine's BEM method.

    Returns
    -------
    str
        16 hexadecimal digits (the Capytaine version is part of the digest).
    """
    digest = hashlib.sha256()
    cpt = import_capytaine()
    for mesh in (body.mesh, body.lid_mesh):
        if mesh is None:
            digest.update(b"none")
            continue
        digest.update(np.ascontiguousarray(np.round(mesh.faces_centers, 8)).tobytes())
        digest.update(np.ascontiguousarray(np.round(mesh.faces_areas, 8)).tobytes())
        digest.update(type(mesh).__name__.encode())
    for name in dof_names(body):
        dof = body.dofs[name]
        inner = getattr(dof, "dof", dof)
        digest.update(name.encode())
        for attribute in ("direction", "rotation_center"):
            if hasattr(inner, attribute):
                digest.update(
                    np.round(np.asarray(getattr(inner, attribute), dtype=float), 9).tobytes()
                )
    digest.update(
        repr((float(rho), float(g), float(water_depth), method, cpt.__version__)).encode()
    )
    digest.update(np.round(headings, 9).tobytes())
    return digest.hexdigest()[:16]


class FrequencyCache:
    """Per-frequency results of one set of problems, one NetCDF file each, in a folder.

    Parameters
    ----------
    folder : str or os.PathLike
        Created if missing; may hold the results of other problems too.
    key : str
        :func:`problem_key` of the problems.
    """

    def __init__(self, folder: str | os.PathLike[str], key: str) -> None:
        self.folder = Path(folder)
        self.key = key
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, omega: float) -> Path:
        """The file of one frequency.

        Parameters
        ----------
        omega : float
            Frequency, rad/s.

        Returns
        -------
        pathlib.Path
        """
        return self.folder / f"{self.key}_omega_{frequency_label(omega)}.nc"

    def load(self, omega: float) -> xr.Dataset | None:
        """The stored result of one frequency.

        Parameters
        ----------
        omega : float
            Frequency, rad/s.

        Returns
        -------
        xarray.Dataset or None
            None when there is no file, or its recorded key is not this cache's.
        """
        path = self.path(omega)
        if not path.exists():
            return None
        with xr.open_dataset(path, engine="h5netcdf") as opened:
            data = opened.load()
        return data if data.attrs.get("key") == self.key else None

    def store(self, omega: float, data: xr.Dataset) -> None:
        """Writes the result of one frequency, atomically (a kill leaves no partial file).

        Parameters
        ----------
        omega : float
            Frequency, rad/s.
        data : xarray.Dataset
            The result; its attribute ``key`` is set to this cache's.
        """
        data.attrs["key"] = self.key
        write_netcdf(data, self.path(omega))
