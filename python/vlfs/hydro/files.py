"""`read_hydro`: one entry point for every hydrodynamic file vlfs reads."""

from __future__ import annotations

import inspect
from importlib.resources import files
from pathlib import Path
from typing import Any

import xarray as xr

from ..errors import InputError
from .capytaine_netcdf import read_capytaine
from .database import READABLE_FORMATS, HydroDB, unreadable_netcdf

BUILTIN = "builtin:paper-module"
WAMIT_SUFFIXES = (".1", ".3", ".hst")


def paper_module_hydro() -> HydroDB:
    """The shipped database of the paper's semi-submersible module.

    Computed with Capytaine; ``vlfs/hydro/data/README.md`` says how.

    Returns
    -------
    HydroDB
    """
    path = files("vlfs.hydro") / "data" / "paper_module.nc"
    return HydroDB.from_netcdf(Path(str(path)))


def _call(reader: Any, path: Any, kind: str, options: dict[str, Any]) -> HydroDB:
    """``reader(path, **options)``, refusing options the format does not take.

    Parameters
    ----------
    reader : callable
        The format's reader.
    path : str or pathlib.Path
        What to read (shown in messages).
    kind : str
        The format's name in messages, e.g. ``"a WAMIT"``.
    options : dict
        Keyword arguments for ``reader``.

    Returns
    -------
    HydroDB

    Raises
    ------
    InputError
        When an option is not one of ``reader``'s keyword-only parameters.
    """
    accepted = inspect.signature(reader).parameters
    keywords = sorted(k for k, p in accepted.items() if p.kind is inspect.Parameter.KEYWORD_ONLY)
    for key in options:
        if key not in keywords:
            raise InputError(
                f"{path}: option {key!r} does not apply to {kind} database (it takes {keywords})"
            )
    return reader() if reader is paper_module_hydro else reader(path, **options)


def read_hydro(path: str | Path, **options: Any) -> HydroDB:
    """Reads a hydrodynamic database, recognising its format.

    Parameters
    ----------
    path : str or pathlib.Path
        One of:

        - ``"builtin:paper-module"``: :func:`paper_module_hydro`;
        - a folder: NEMOH output (``RadiationCoefficients.tec`` in it or in
          ``results/``), :func:`vlfs.hydro.nemoh.read_nemoh`;
        - ``.nc``: a vlfs database (:meth:`HydroDB.to_netcdf`, this or an earlier
          format), else Capytaine's export
          (:func:`vlfs.hydro.capytaine_netcdf.read_capytaine`);
        - ``.1``, ``.3``, ``.hst``, or their common stem: WAMIT
          (:func:`vlfs.hydro.wamit.read_wamit`).
    **options
        Keyword arguments of the format's reader (e.g. ``rho``, ``g`` and ``ulen``
        for WAMIT's non-dimensional files, ``reference_points`` for Capytaine).

    Returns
    -------
    HydroDB

    Raises
    ------
    InputError
        When the format is not recognised, the file is missing, an option does
        not apply to the format, or the reader refuses the file.
    """
    if str(path) == BUILTIN:
        return _call(paper_module_hydro, BUILTIN, "the built-in", options)
    path = Path(path)
    if path.is_dir():
        from .nemoh import read_nemoh

        return _call(read_nemoh, path, "a NEMOH", options)
    if path.suffix == ".nc":
        if not path.is_file():
            raise InputError(f"{path}: no such file")
        try:
            with xr.open_dataset(path) as opened:
                is_vlfs = opened.attrs.get("format") in READABLE_FORMATS
        except (OSError, ValueError, KeyError) as err:
            raise unreadable_netcdf(path, err) from None
        if is_vlfs:
            return _call(HydroDB.from_netcdf, path, "a vlfs", options)
        return _call(read_capytaine, path, "a Capytaine", options)
    stem = path.with_suffix("") if path.suffix in WAMIT_SUFFIXES else path
    if any(stem.with_suffix(s).is_file() for s in WAMIT_SUFFIXES):
        from .wamit import read_wamit

        return _call(read_wamit, stem, "a WAMIT", options)
    raise InputError(
        f"{path}: not a recognised hydrodynamic database (expected {BUILTIN!r}, a NEMOH folder, "
        "a .nc file, or WAMIT .1/.3/.hst files)"
    )
