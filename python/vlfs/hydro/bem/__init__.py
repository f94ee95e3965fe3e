"""Generating a :class:`~vlfs.hydro.HydroDB` with the BEM solver Capytaine.

Mesh a body (the paper's semi-submersible module, an array of them, or any mesh
file Capytaine reads), solve the linear radiation and diffraction problems with
Capytaine frequency by frequency, and convert the result into vlfs's database
(units, DOF order, phase convention). One concept per module:

- :mod:`~vlfs.hydro.bem.geometry`: the paper's module (dimensions, mesh, mass,
  Capytaine bodies of one module and of an array);
- :mod:`~vlfs.hydro.bem.bodies`: Capytaine bodies as vlfs sees them (DOF order,
  rotation centres), and bodies from a mesh file;
- :mod:`~vlfs.hydro.bem.buoyancy`: hydrostatic stiffness, displacement, metacentric
  heights, and their check on the paper's module;
- :mod:`~vlfs.hydro.bem.driver`: the solves, one frequency at a time, in bounded
  memory, every value checked to be finite;
- :mod:`~vlfs.hydro.bem.cache`: per-frequency results in a folder, so that a
  killed run resumes;
- :mod:`~vlfs.hydro.bem.symmetry`: headings mirrored about the xz-plane,
  symmetrized radiation matrices;
- :mod:`~vlfs.hydro.bem.compute`: :func:`compute_hydrodynamics`, all of the above
  into a :class:`~vlfs.hydro.HydroDB`;
- :mod:`~vlfs.hydro.bem.cli`: ``vlfs bem`` and ``python -m vlfs.hydro.bem``.

Capytaine is an optional dependency (``pip install vlfs[bem]``), imported only
inside the functions that need it.
"""

from ._capytaine import BEMError
from .buoyancy import RHO, G, check_paper_hydrostatics, hydrostatics
from .cli import main
from .compute import compute_hydrodynamics, default_omegas
from .geometry import (
    ARRAY_SPACING,
    COLUMN_RADIUS,
    COLUMN_X,
    DRAFT,
    KG,
    MASS,
    PONTOON_HEIGHT,
    PONTOON_LENGTH,
    PONTOON_WIDTH,
    PONTOON_Y,
    RADII_OF_GYRATION,
    WATERPLANE_AREA,
    Z_G,
    module_mass_matrix,
    paper_array_body,
    paper_module_body,
    paper_module_mesh,
)
from .symmetry import ALL_HEADINGS, HALF_HEADINGS, XZ_MIRROR_SIGN, symmetrized

__all__ = [
    "ALL_HEADINGS",
    "ARRAY_SPACING",
    "COLUMN_RADIUS",
    "COLUMN_X",
    "DRAFT",
    "G",
    "HALF_HEADINGS",
    "KG",
    "MASS",
    "PONTOON_HEIGHT",
    "PONTOON_LENGTH",
    "PONTOON_WIDTH",
    "PONTOON_Y",
    "RADII_OF_GYRATION",
    "RHO",
    "WATERPLANE_AREA",
    "XZ_MIRROR_SIGN",
    "Z_G",
    "BEMError",
    "check_paper_hydrostatics",
    "compute_hydrodynamics",
    "default_omegas",
    "hydrostatics",
    "main",
    "module_mass_matrix",
    "paper_array_body",
    "paper_module_body",
    "paper_module_mesh",
    "symmetrized",
]
