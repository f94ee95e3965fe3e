"""Files written whole or not at all: a temporary file beside the target, flushed to
disk, then renamed over it, so a failure or a kill never leaves half a file."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import xarray as xr

from .errors import InputError


def check_file_target(path: str | Path, *, inputs: Sequence[str | Path] = ()) -> Path:
    """``path`` as an output file, checked before any work: it must not exist or be a
    regular file, and must not be one of the ``inputs`` (e.g. the scenario file).

    Raises
    ------
    InputError
        Naming ``path`` and what it is instead.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        kind = "a folder" if path.is_dir() else "not a regular file"
        raise InputError(f"{path}: is {kind}; give a file name to write to")
    for given in inputs:
        if path.exists() and Path(given).exists() and os.path.samefile(path, given):
            raise InputError(f"{path}: is an input of this run ({given}); give another file")
    return path


def check_folder_target(path: str | Path) -> Path:
    """``path`` as an output folder, checked before any work: it must not exist or be
    a folder.

    Raises
    ------
    InputError
        Naming ``path`` when it is a file.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: is a file, not a folder; give a folder to write into")
    return path


def write_atomically(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Calls ``write(temporary)`` on a new file beside ``path``, flushes it to disk and
    renames it to ``path`` (made readable as the umask allows, as a new file would be).

    Only a regular file is ever replaced: a ``path`` that exists and is not one (a
    folder, a device, a pipe) is an :class:`~vlfs.errors.InputError`, and nothing is
    written. Missing parent folders are made.
    """
    path = check_file_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        write(temporary)
        with open(temporary, "rb") as written:
            os.fsync(written.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 is not what a result file wants
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


def write_netcdf(data: xr.Dataset, path: str | Path) -> Path:
    """``data`` written to the NetCDF file ``path`` (h5netcdf) by :func:`write_atomically`."""
    return write_atomically(path, lambda temporary: data.to_netcdf(temporary, engine="h5netcdf"))
