"""Capytaine, the optional dependency of :mod:`vlfs.hydro.bem`, and its failures.

Capytaine is imported only inside the functions that need it, so that the rest
of vlfs works without it (``pip install vlfs[bem]`` installs it).
"""

from __future__ import annotations

from types import ModuleType

from ...errors import VlfsError

INSTALL_HINT = "the BEM solver needs Capytaine 3: pip install vlfs[bem]  (capytaine>=3.0)"


class BEMError(VlfsError, RuntimeError):
    """A BEM solve returned a non-finite value, or Capytaine failed."""


def import_capytaine() -> ModuleType:
    """Imports Capytaine 3 or later.

    Returns
    -------
    types.ModuleType
        The ``capytaine`` package.

    Raises
    ------
    ImportError
        With the install hint, when Capytaine is missing or older than 3.0 (2.x
        has another mesh API: symmetry planes as objects, ``CollectionOfMeshes``).
    """
    try:
        import capytaine as cpt
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(f"{INSTALL_HINT} ({error})") from error
    major = str(getattr(cpt, "__version__", "0")).split(".")[0]
    if not (major.isdigit() and int(major) >= 3):
        raise ImportError(f"Capytaine {cpt.__version__} is too old; {INSTALL_HINT}")
    return cpt
