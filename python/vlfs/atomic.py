"""Files written whole or not at all: a temporary file beside the target, flushed to
disk, then renamed over it, so a failure or a kill never leaves half a file."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import xarray as xr

from .errors import InputError


def write_atomically(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Calls ``write(temporary)`` on a new file beside ``path``, flushes it to disk and
    renames it to ``path`` (made readable as the umask allows, as a new file would be).

    Only a regular file is ever replaced: a ``path`` that exists and is not one (a
    folder, a device, a pipe) is an :class:`~vlfs.errors.InputError`, and nothing is
    written. Missing parent folders are made.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        raise InputError(f"{path}: exists and is not a regular file; refusing to replace it")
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
