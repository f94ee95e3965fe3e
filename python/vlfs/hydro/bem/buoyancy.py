"""Buoyancy of Capytaine bodies: hydrostatic stiffness, displacement, metacentric heights.

And their check against the stated data of the paper's module.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from ._capytaine import BEMError, import_capytaine
from .bodies import components, rigid_dof_names, rotation_center
from .geometry import MASS, WATERPLANE_AREA

LOG = logging.getLogger(__name__)

#: Default water density, kg/m^3.
RHO = 1025.0
#: Default acceleration of gravity, m/s^2.
G = 9.81


def _two_point_quadrature(body: Any) -> Any:
    """Copy of a ``FloatingBody`` whose hull uses the 2-point Gauss-Legendre quadrature.

    Exact water-plane moments and volume integrals on flat panels (the default
    one point per panel makes C44 0.5% low on the paper's module).

    Parameters
    ----------
    body : capytaine.FloatingBody
        One body.

    Returns
    -------
    capytaine.FloatingBody
        Without a lid; with the one-point hull, and a warning, when Capytaine has
        no 2-point quadrature.
    """
    cpt = import_capytaine()
    try:
        mesh = body.mesh.with_quadrature("Gauss-Legendre 2")
    except (AttributeError, ValueError, NotImplementedError):  # older Capytaine
        LOG.warning(
            "Capytaine %s: no 2-point quadrature; hydrostatics with 1 point per panel",
            cpt.__version__,
        )
        mesh = body.mesh
    return cpt.FloatingBody(
        mesh=mesh,
        dofs=body.dofs,
        center_of_mass=body.center_of_mass,
        mass=body.mass,
        name=body.name,
    )


def hydrostatics(body: Any, *, rho: float = RHO, g: float = G) -> dict[str, Any]:
    """Hydrostatics of each component of a body (Capytaine, 2-point quadrature).

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Acceleration of gravity, m/s^2.

    Returns
    -------
    dict
        ``stiffness``: (6 n, 6 n), N/m, N, N m, block diagonal (no hydrostatic
        coupling between separate bodies), including the weight terms
        ``-m g z_G`` in roll and pitch about each body's rotation centre, with
        the body's mass (or the displaced mass if it has none). Per body, lists
        of ``displaced_volume`` (m^3), ``displaced_mass`` and ``mass`` (kg),
        ``waterplane_area`` (m^2), ``center_of_buoyancy`` and ``center_of_mass``
        ((3,) arrays, m), ``gm_t`` and ``gm_l`` (metacentric heights with the
        displaced volume, ``BM - (z_G - z_B)``, about the body's own centre of
        flotation, m) and ``gm_t_effective`` / ``gm_l_effective`` (``C44 / (m g)``
        and ``C55 / (m g)`` with the body's own mass, m).

    Raises
    ------
    InputError
        When a component lacks a rigid-body DOF or one rotation centre.
    """
    parts = components(body)
    n = 6 * len(parts)
    stiffness = np.zeros((n, n))
    out: dict[str, Any] = {
        key: []
        for key in (
            "displaced_volume",
            "displaced_mass",
            "mass",
            "waterplane_area",
            "center_of_buoyancy",
            "center_of_mass",
            "gm_t",
            "gm_l",
            "gm_t_effective",
            "gm_l_effective",
        )
    }
    for k, component in enumerate(parts):
        hb = _two_point_quadrature(component)
        names = rigid_dof_names(component)
        c = hb.compute_hydrostatic_stiffness(rho=rho, g=g)
        c = c.sel(influenced_dof=names, radiating_dof=names).values
        stiffness[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = c
        volume = float(hb.disp_volume)
        mass = float(hb.mass) if hb.mass is not None else rho * volume
        out["displaced_volume"].append(volume)
        out["displaced_mass"].append(rho * volume)
        out["mass"].append(mass)
        out["waterplane_area"].append(float(hb.waterplane_area))
        out["center_of_buoyancy"].append(np.asarray(hb.center_of_buoyancy, dtype=float))
        out["center_of_mass"].append(np.asarray(hb.center_of_mass, dtype=float))
        # metacentric heights about the body's own centre of flotation (Capytaine's
        # properties take the moments of the water plane about the global origin)
        immersed = hb.mesh.immersed_part()
        centre = immersed.waterplane_center  # None if fully submerged
        xf, yf = rotation_center(component)[:2] if centre is None else centre
        points = immersed.quadrature_points[0]
        bm_t = immersed.waterplane_integral((points[:, :, 1] - yf) ** 2) / volume
        bm_l = immersed.waterplane_integral((points[:, :, 0] - xf) ** 2) / volume
        bg = float(hb.center_of_mass[2] - hb.center_of_buoyancy[2])
        out["gm_t"].append(float(bm_t - bg))
        out["gm_l"].append(float(bm_l - bg))
        out["gm_t_effective"].append(float(c[3, 3] / (mass * g)))
        out["gm_l_effective"].append(float(c[4, 4] / (mass * g)))
    out["stiffness"] = stiffness
    return out


def is_paper_module(body: Any, hydro: dict[str, Any]) -> bool:
    """Whether every component of a body is a paper module (its mass and water plane).

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.
    hydro : dict
        Its :func:`hydrostatics`.

    Returns
    -------
    bool
        Every component has the stated mass and a water-plane area within 1% of
        the module's.
    """
    masses = all(c.mass is not None and np.isclose(c.mass, MASS) for c in components(body))
    return masses and bool(np.allclose(hydro["waterplane_area"], WATERPLANE_AREA, rtol=0.01))


def check_paper_hydrostatics(hydro: dict[str, Any], *, rho: float = RHO, g: float = G) -> list[str]:
    """Compares the hydrostatics of paper modules with the stated data.

    Parameters
    ----------
    hydro : dict
        :func:`hydrostatics` of one or more paper modules.
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Acceleration of gravity, m/s^2.

    Returns
    -------
    list of str
        The report: per body, C33 against ``rho g A_wp``, the displacement against
        the stated mass, and the metacentric heights.

    Raises
    ------
    BEMError
        When C33 is more than 1% from ``rho g A_wp`` or a metacentric height is
        not positive.
    """
    lines = []
    analytic = rho * g * WATERPLANE_AREA
    for k in range(len(hydro["mass"])):
        c33 = hydro["stiffness"][6 * k + 2, 6 * k + 2]
        disp = hydro["displaced_mass"][k]
        lines += [
            f"body {k}: C33 = {c33:.6e} N/m vs rho g A_wp = {analytic:.6e} N/m "
            f"(A_wp = 8 pi 12.5^2 = {WATERPLANE_AREA:.2f} m^2): ratio {c33 / analytic:.6f}",
            f"body {k}: displacement of the mesh {hydro['displaced_volume'][k]:.1f} m^3 = "
            f"{disp:.5e} kg vs stated {MASS:.4e} kg ({100 * (disp / MASS - 1):+.2f}%)",
            f"body {k}: GM_T = {hydro['gm_t'][k]:.3f} m, GM_L = {hydro['gm_l'][k]:.3f} m "
            f"(BM - BG, displaced volume); C44/(m g) = {hydro['gm_t_effective'][k]:.3f} m, "
            f"C55/(m g) = {hydro['gm_l_effective'][k]:.3f} m (stated mass)",
        ]
        if abs(c33 / analytic - 1) > 0.01:
            raise BEMError(
                f"body {k}: C33 = {c33:.4e} N/m is more than 1% from rho g A_wp = {analytic:.4e}"
            )
        if (
            min(
                hydro["gm_t"][k],
                hydro["gm_l"][k],
                hydro["gm_t_effective"][k],
                hydro["gm_l_effective"][k],
            )
            <= 0
        ):
            raise BEMError(f"body {k}: a metacentric height is not positive: {lines[-1]}")
    return lines
