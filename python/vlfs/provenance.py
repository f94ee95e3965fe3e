"""What a results file records of how it was made: the package and its dependencies'
versions, the Python and platform, and when."""

from __future__ import annotations

import datetime
import platform
from importlib.metadata import PackageNotFoundError, version

#: The distributions whose versions a results file records.
DEPENDENCIES = ("numpy", "scipy", "xarray", "h5netcdf", "h5py")


def provenance() -> dict[str, str]:
    """Attributes for a results file: ``vlfs_version``, ``dependencies`` (name and
    version of each of ``DEPENDENCIES``), ``python`` and ``created_utc`` (ISO 8601)."""
    from . import __version__

    def installed(name: str) -> str:
        try:
            return f"{name} {version(name)}"
        except PackageNotFoundError:
            return f"{name} (not installed)"

    return {
        "vlfs_version": __version__,
        "dependencies": "; ".join(installed(name) for name in DEPENDENCIES),
        "python": f"{platform.python_implementation()} {platform.python_version()} "
        f"({platform.platform()})",
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
