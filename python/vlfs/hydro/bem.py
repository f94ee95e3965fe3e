"""Generating a :class:`~vlfs.hydro.HydroDB` with the BEM solver Capytaine.

One concept: mesh a body (the paper's semi-submersible module, an array of
them, or any mesh file Capytaine reads), solve the linear radiation and
diffraction problems with Capytaine frequency by frequency, and convert the
result into vlfs's database (units, DOF order, phase convention).

The module (Gu et al. 2015, dimensions of Hamamoto 1996), frame at the centre
of the water plane on the still-water line, x forward, z up:

- two pontoons 275 x 34.5 x 12.5 m centred at y = +/-45 m, bottom at the
  baseline z = -28.95 m (the draft), top at z = -16.45 m;
- eight columns, diameter 25 m, at x = +/-33.75, +/-101.25 m, y = +/-45 m,
  standing on the pontoons and cut by the water line;
- the upper hull is above water and is not meshed;
- mass 2.975e8 kg, centre of gravity 30.99 m above the baseline
  (z_G = +2.04 m), radii of gyration 50.41, 80.49, 90.67 m about it.

Only the wetted surface is meshed, plus a lid (the water plane inside the
columns) that removes the irregular frequencies. The mesh is stored as a
quarter reflected about the yOz and xOz planes, and Capytaine's solver uses
both symmetries (four times fewer unknowns in each block).

Conventions of the result (those of :mod:`vlfs.hydro.database`): rotations
about the reference point (0, 0, 0), the water-plane centre on the still-water
line (for an array, each module's own water-plane centre); ``exp(+i w t)``, so
the excitation is the complex conjugate of Capytaine's (``exp(-i w t)``);
headings in degrees, the direction the waves travel to, counter-clockwise from
+x; ``added_mass[omega, i, j]`` is the force in DOF ``i`` due to the motion of
DOF ``j``.

Capytaine is an optional dependency (``pip install vlfs[bem]``), imported only
inside the functions that need it.
"""

from __future__ import annotations

import argparse
import gc
import hashlib
import logging
import math
import os
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import InputError, VlfsError
from .database import DOF_NAMES, HydroDB

LOG = logging.getLogger(__name__)

RHO = 1025.0
G = 9.81

# --- the paper's module ------------------------------------------------------

DRAFT = 28.95
PONTOON_LENGTH, PONTOON_WIDTH, PONTOON_HEIGHT = 275.0, 34.5, 12.5
PONTOON_Y = 45.0
COLUMN_RADIUS = 12.5
COLUMN_X = (33.75, 101.25)
MASS = 2.975e8
KG = 30.99  # centre of gravity above the baseline
Z_G = KG - DRAFT  # +2.04 m above the still-water line
RADII_OF_GYRATION = (50.41, 80.49, 90.67)
WATERPLANE_AREA = 8 * math.pi * COLUMN_RADIUS**2  # 3927 m^2
#: Spacing of the five-module array (modules end to end, 300 m apart in x).
ARRAY_SPACING = 300.0

#: Headings solved when a body is symmetric about the xz-plane; the others are
#: filled by beta -> -beta (sway, roll and yaw change sign).
HALF_HEADINGS = tuple(float(h) for h in range(0, 181, 15))
ALL_HEADINGS = tuple(float(h) for h in range(0, 360, 15))
#: Sign of each rigid-body mode under the reflection y -> -y.
XZ_MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])

_INSTALL_HINT = "the BEM solver needs Capytaine 3: pip install vlfs[bem]  (capytaine>=3.0)"


class BEMError(VlfsError, RuntimeError):
    """A BEM solve returned a non-finite value, or Capytaine failed."""


def _capytaine() -> Any:
    """Imports Capytaine, or raises ImportError with the install hint."""
    try:
        import capytaine as cpt
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(f"{_INSTALL_HINT} ({error})") from error
    major = str(getattr(cpt, "__version__", "0")).split(".")[0]
    if not (major.isdigit() and int(major) >= 3):
        # 2.x has another mesh API (symmetry planes as objects, CollectionOfMeshes)
        raise ImportError(f"Capytaine {cpt.__version__} is too old; {_INSTALL_HINT}")
    return cpt


def default_omegas() -> np.ndarray:
    """The shipped frequency grid: 0.05 to 2.5 rad/s every 0.05 rad/s (50 values)."""
    return np.round(np.arange(1, 51) * 0.05, 10)


# --- meshing -------------------------------------------------------------------


def _area_preserving_radius(radius: float, n_sides: int) -> float:
    """Radius of the regular n-gon whose area is pi radius^2 (keeps the water-plane
    area and the displaced volume of a faceted column exact)."""
    angle = 2 * math.pi / n_sides
    return radius * math.sqrt(angle / math.sin(angle))


class _PanelSet:
    """Vertices and quadrilateral or triangular faces, with outward normals enforced."""

    def __init__(self) -> None:
        self.vertices: list[np.ndarray] = []
        self.faces: list[list[int]] = []
        self._count = 0

    def add(self, vertices: np.ndarray, faces: Sequence[Sequence[int]], outward: Any) -> None:
        """Appends a patch. ``outward(centre) -> vector`` gives the wanted normal side."""
        vertices = np.asarray(vertices, dtype=float)
        for face in faces:
            points = vertices[list(face)]
            # Newell's normal of the polygon, oriented by the right-hand rule
            normal = np.zeros(3)
            for k in range(len(face)):
                p, q = points[k], points[(k + 1) % len(face)]
                normal += np.cross(p, q)
            if np.dot(normal, outward(points.mean(axis=0))) < 0:
                face = list(face)[::-1]
            self.faces.append([int(v) + self._count for v in face])
        self.vertices.append(vertices)
        self._count += len(vertices)

    def mesh(self, name: str) -> Any:
        cpt = _capytaine()
        return cpt.Mesh(np.concatenate(self.vertices), self.faces, name=name)


def _grid(origin: np.ndarray, u: np.ndarray, v: np.ndarray, nu: int, nv: int):
    """Structured nu x nv grid of the parallelogram origin + [0,1] u + [0,1] v."""
    s = np.linspace(0.0, 1.0, nu + 1)
    t = np.linspace(0.0, 1.0, nv + 1)
    vertices = (origin + s[:, None, None] * u + t[None, :, None] * v).reshape(-1, 3)
    faces = [
        [i * (nv + 1) + j, (i + 1) * (nv + 1) + j, (i + 1) * (nv + 1) + j + 1, i * (nv + 1) + j + 1]
        for i in range(nu)
        for j in range(nv)
    ]
    return vertices, faces


def _n(length: float, size: float, minimum: int = 1) -> int:
    return max(minimum, int(math.ceil(length / size - 1e-9)))


def _module_quarter(resolution: float, lid: bool) -> tuple[Any, Any]:
    """Hull and lid panels of the quarter x <= 0, y <= 0 of the module."""
    h = float(resolution)
    z_bottom, z_top = -DRAFT, -DRAFT + PONTOON_HEIGHT
    half_width = PONTOON_WIDTH / 2
    x_end = -PONTOON_LENGTH / 2
    yc = -PONTOON_Y
    y0, y1 = yc - half_width, yc + half_width
    # Columns: polygon with n_theta sides (a multiple of 8 so the O-grid meets the
    # corners of its square), radius chosen so that its area is pi R^2.
    n_theta = 8 * _n(2 * math.pi * COLUMN_RADIUS / h / 8, 1.0, minimum=3)
    radius = _area_preserving_radius(COLUMN_RADIUS, n_theta)
    theta = 2 * math.pi * np.arange(n_theta) / n_theta
    ring = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    columns_x = [-COLUMN_X[0], -COLUMN_X[1]]

    hull = _PanelSet()

    def out_of_box(p):
        # outward normal of the pontoon faces: away from the box centre, along the face
        centre = np.array([x_end / 2, yc, (z_bottom + z_top) / 2])
        d = (p - centre) / np.array([-x_end / 2, half_width, PONTOON_HEIGHT / 2])
        axis = int(np.argmax(np.abs(d)))
        vector = np.zeros(3)
        vector[axis] = np.sign(d[axis])
        return vector

    nx = _n(-x_end, h)
    ny = _n(PONTOON_WIDTH, h)
    nz = _n(PONTOON_HEIGHT, h)
    # bottom (z = -draft), the two long sides, the end x = -137.5 (no face at x = 0: symmetry plane)
    hull.add(
        *_grid(
            np.array([x_end, y0, z_bottom]),
            np.array([-x_end, 0, 0]),
            np.array([0, PONTOON_WIDTH, 0]),
            nx,
            ny,
        ),
        out_of_box,
    )
    for y in (y0, y1):
        hull.add(
            *_grid(
                np.array([x_end, y, z_bottom]),
                np.array([-x_end, 0, 0]),
                np.array([0, 0, PONTOON_HEIGHT]),
                nx,
                nz,
            ),
            out_of_box,
        )
    hull.add(
        *_grid(
            np.array([x_end, y0, z_bottom]),
            np.array([0, PONTOON_WIDTH, 0]),
            np.array([0, 0, PONTOON_HEIGHT]),
            ny,
            nz,
        ),
        out_of_box,
    )

    # pontoon top: a square O-grid around each column, rectangles in between
    up = lambda p: np.array([0.0, 0.0, 1.0])  # noqa: E731
    square = half_width
    n_radial = _n(square * (math.sqrt(2) + 1) / 2 - radius, h)  # mean O-grid depth
    corners = ring / np.max(np.abs(ring), axis=1, keepdims=True) * square
    t = np.linspace(0.0, 1.0, n_radial + 1)
    spans = []
    for xc in columns_x:
        centre = np.array([xc, yc])
        inner = centre + radius * ring
        outer = centre + corners
        vertices = np.concatenate(
            [np.column_stack([inner + tk * (outer - inner), np.full(n_theta, z_top)]) for tk in t]
        )
        faces = [
            [
                k * n_theta + i,
                k * n_theta + (i + 1) % n_theta,
                (k + 1) * n_theta + (i + 1) % n_theta,
                (k + 1) * n_theta + i,
            ]
            for k in range(n_radial)
            for i in range(n_theta)
        ]
        hull.add(vertices, faces, up)
        spans.append((xc - square, xc + square))
    edges = sorted([x_end, 0.0] + [e for span in spans for e in span])
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        if b - a > 1e-9:
            hull.add(
                *_grid(
                    np.array([a, y0, z_top]),
                    np.array([b - a, 0, 0]),
                    np.array([0, PONTOON_WIDTH, 0]),
                    _n(b - a, h),
                    ny,
                ),
                up,
            )

    # column walls from the pontoon top to the water line
    n_vertical = _n(-z_top, h)
    z_levels = np.linspace(z_top, 0.0, n_vertical + 1)
    lid_panels = _PanelSet()
    n_lid = _n(radius, 1.5 * h)
    for xc in columns_x:
        centre = np.array([xc, yc])
        vertices = np.concatenate(
            [np.column_stack([centre + radius * ring, np.full(n_theta, z)]) for z in z_levels]
        )
        faces = [
            [
                k * n_theta + i,
                k * n_theta + (i + 1) % n_theta,
                (k + 1) * n_theta + (i + 1) % n_theta,
                (k + 1) * n_theta + i,
            ]
            for k in range(n_vertical)
            for i in range(n_theta)
        ]
        hull.add(vertices, faces, lambda p, c=centre: np.array([p[0] - c[0], p[1] - c[1], 0.0]))
        if lid:
            # lid: polar rings at z = 0, normals down (Capytaine's convention for lids)
            rings = [
                np.column_stack([centre + radius * r / n_lid * ring, np.zeros(n_theta)])
                for r in range(1, n_lid + 1)
            ]
            vertices = np.concatenate([np.array([[centre[0], centre[1], 0.0]]), *rings])
            faces = [[0, 1 + i, 1 + (i + 1) % n_theta] for i in range(n_theta)]
            faces += [
                [
                    1 + k * n_theta + i,
                    1 + k * n_theta + (i + 1) % n_theta,
                    1 + (k + 1) * n_theta + (i + 1) % n_theta,
                    1 + (k + 1) * n_theta + i,
                ]
                for k in range(n_lid - 1)
                for i in range(n_theta)
            ]
            lid_panels.add(vertices, faces, lambda p: np.array([0.0, 0.0, -1.0]))
    return hull.mesh("module_quarter"), (lid_panels.mesh("module_lid_quarter") if lid else None)


def paper_module_mesh(resolution: float = 3.0, *, lid: bool = True) -> tuple[Any, Any]:
    """Wetted hull of the paper's module and its lid, as Capytaine meshes.

    ``resolution`` is the nominal panel size in metres (panels of the lid are
    1.5 times larger). Returns ``(hull, lid)`` (``lid`` is None when
    ``lid=False``), each a quarter (x <= 0, y <= 0) reflected about yOz then
    xOz (``capytaine.ReflectionSymmetricMesh``), so the solver uses both
    planes of symmetry. The columns are regular polygons whose area is exactly
    pi R^2, so the water-plane area and the displaced volume are exact.
    """
    if not (isinstance(resolution, (int, float)) and 0.3 <= resolution <= 50):
        raise InputError(
            f"resolution must be a panel size in metres in [0.3, 50], got {resolution!r}"
        )
    cpt = _capytaine()
    quarter, quarter_lid = _module_quarter(float(resolution), lid)

    def symmetric(mesh, name):
        half = cpt.ReflectionSymmetricMesh(mesh, plane="yOz", name=f"half_{name}")
        return cpt.ReflectionSymmetricMesh(half, plane="xOz", name=name)

    hull = symmetric(quarter, "paper_module")
    return hull, (symmetric(quarter_lid, "paper_module_lid") if lid else None)


def module_mass_matrix(
    mass: float = MASS,
    center_of_gravity: Sequence[float] = (0.0, 0.0, Z_G),
    radii_of_gyration: Sequence[float] = RADII_OF_GYRATION,
    reference_point: Sequence[float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """6 x 6 rigid-body mass matrix about ``reference_point`` (radii of gyration
    about the centre of gravity, principal axes along x, y, z)."""
    r = np.asarray(center_of_gravity, dtype=float) - np.asarray(reference_point, dtype=float)
    skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    inertia_g = mass * np.diag(np.square(radii_of_gyration))
    inertia_o = inertia_g + mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    matrix = np.zeros((6, 6))
    matrix[:3, :3] = mass * np.eye(3)
    matrix[:3, 3:] = -mass * skew
    matrix[3:, :3] = mass * skew
    matrix[3:, 3:] = inertia_o
    return matrix


def paper_module_body(resolution: float = 3.0, *, lid: bool = True, name: str = "module") -> Any:
    """The paper's module as a Capytaine ``FloatingBody``: mesh of
    :func:`paper_module_mesh`, six rigid-body DOFs about (0, 0, 0), the stated
    mass 2.975e8 kg and centre of gravity (0, 0, +2.04 m)."""
    cpt = _capytaine()
    hull, lid_mesh = paper_module_mesh(resolution, lid=lid)
    return cpt.FloatingBody(
        mesh=hull,
        lid_mesh=lid_mesh,
        dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
        center_of_mass=(0.0, 0.0, Z_G),
        mass=MASS,
        name=name,
    )


def paper_array_body(
    resolution: float = 3.0, *, n_modules: int = 5, spacing: float = ARRAY_SPACING, lid: bool = True
) -> Any:
    """``n_modules`` of the paper's modules end to end along x, ``spacing`` apart,
    centred on x = 0, joined in one Capytaine ``Multibody`` (hydrodynamic
    interaction; 6 DOFs per module, about each module's water-plane centre).
    The array keeps the xz-plane of symmetry (the solver uses it); the yz-plane
    of each module is lost by the translation."""
    cpt = _capytaine()
    if not (isinstance(n_modules, int) and n_modules >= 1):
        raise InputError(f"n_modules must be a positive integer, got {n_modules!r}")
    if not spacing > PONTOON_LENGTH:
        raise InputError(
            f"spacing must exceed the pontoon length {PONTOON_LENGTH} m, got {spacing!r}"
        )
    hull, lid_mesh = paper_module_mesh(resolution, lid=lid)
    offsets = (np.arange(n_modules) - (n_modules - 1) / 2) * float(spacing)

    def shifted(mesh, x, name):
        # keep the xOz symmetry (shared by the whole array), drop each module's own yOz
        return cpt.ReflectionSymmetricMesh(
            mesh.half.merged().translated((x, 0.0, 0.0)), plane="xOz", name=name
        )

    bodies = []
    for k, x in enumerate(offsets):
        x = float(x)
        bodies.append(
            cpt.FloatingBody(
                mesh=shifted(hull, x, f"module{k + 1}"),
                lid_mesh=shifted(lid_mesh, x, f"module{k + 1}_lid") if lid else None,
                dofs=cpt.rigid_body_dofs(rotation_center=(x, 0.0, 0.0)),
                center_of_mass=(x, 0.0, Z_G),
                mass=MASS,
                name=f"module{k + 1}",
            )
        )
    return cpt.Multibody(bodies, name=f"{n_modules}_modules")


# --- hydrostatics -----------------------------------------------------------------


def _is_multibody(body: Any) -> bool:
    return hasattr(body, "body_masks")  # capytaine.Multibody (a FloatingBody has none)


def _components(body: Any) -> list[Any]:
    """The FloatingBody components of a FloatingBody or a Multibody."""
    return list(body.bodies) if _is_multibody(body) else [body]


def _rotation_center(body: Any) -> np.ndarray:
    centers = {
        tuple(np.round(np.asarray(d.rotation_center, dtype=float), 9))
        for d in body.dofs.values()
        if hasattr(d, "rotation_center")
    }
    if len(centers) != 1:
        raise InputError(
            f"body {body.name!r}: expected one rotation centre for its rotation DOFs, got {centers}"
        )
    return np.array(next(iter(centers)))


def _two_point(body: Any) -> Any:
    """Copy of a FloatingBody whose hull uses the 2-point Gauss-Legendre quadrature
    (exact water-plane moments and volume integrals on flat panels)."""
    cpt = _capytaine()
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
    """Hydrostatics of each component of ``body`` (Capytaine, 2-point quadrature).

    Returns a dict with ``stiffness`` (6n x 6n, block diagonal: no hydrostatic
    coupling between separate bodies; includes the weight terms ``-m g z_G`` in
    roll and pitch, about each body's rotation centre, with the body's mass, or
    the displaced mass if it has none), and per body lists ``displaced_volume``,
    ``displaced_mass``, ``mass``, ``waterplane_area``, ``center_of_buoyancy``,
    ``gm_t`` and ``gm_l`` (metacentric heights with the displaced volume:
    ``BM - (z_G - z_B)``) and ``gm_t_effective`` / ``gm_l_effective``
    (``C44 / (m g)`` and ``C55 / (m g)`` with the body's own mass).
    """
    components = _components(body)
    n = 6 * len(components)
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
    for k, component in enumerate(components):
        hb = _two_point(component)
        names = _rigid_dof_names(component)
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
        xf, yf = _rotation_center(component)[:2] if centre is None else centre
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


def check_paper_hydrostatics(hydro: dict[str, Any], *, rho: float = RHO, g: float = G) -> list[str]:
    """Compares the hydrostatics of paper modules with the stated data; returns the
    report lines and raises :class:`BEMError` when C33 is off by more than 1% or a
    metacentric height is not positive."""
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


# --- solving ------------------------------------------------------------------------


def _rigid_dof_names(body: Any) -> list[str]:
    """Capytaine names of the six rigid-body DOFs of a FloatingBody, in vlfs's order."""
    names = []
    lowered = {str(name).rpartition("__")[2].lower(): name for name in body.dofs}
    for mode in DOF_NAMES:
        if mode not in lowered:
            raise InputError(
                f"body {body.name!r} has no {mode} DOF (it has {list(body.dofs)}); "
                "vlfs needs the six rigid-body modes"
            )
        names.append(lowered[mode])
    return names


def _dof_names(body: Any) -> list[str]:
    """Capytaine names of all DOFs of ``body`` in vlfs's order (body-major)."""
    if not _is_multibody(body):
        return _rigid_dof_names(body)
    names = []
    for component in _components(body):
        for name in _rigid_dof_names(component):
            full = name if "__" in name else f"{component.name}__{name}"
            if full not in body.dofs:
                raise InputError(f"multibody DOF {full!r} not found among {list(body.dofs)[:8]}...")
            names.append(full)
    return names


def _is_xz_symmetric(body: Any, tol: float = 1e-6) -> bool:
    """True if every component is symmetric about the xz-plane (y -> -y) and
    rotates about a point with y = 0, so X(-beta) = s X(beta), s = (+,-,+,-,+,-)."""
    from scipy.spatial import cKDTree

    for component in _components(body):
        if abs(_rotation_center(component)[1]) > tol:
            return False
        mesh = component.mesh
        size = max(1.0, float(np.ptp(mesh.vertices, axis=0).max()))
        points = np.column_stack(
            [mesh.faces_centers, mesh.faces_normals * size * 1e-3, mesh.faces_areas[:, None] / size]
        )
        mirrored = points * np.array([1, -1, 1, 1, -1, 1, 1])
        distance, _ = cKDTree(points).query(mirrored)
        if np.max(distance) > 1e-6 * size:
            return False
    return True


def _solved_headings(
    headings_deg: Sequence[float], symmetric: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Headings to solve, and for each requested heading the index of its solved
    heading and whether it is the mirror (-beta) of it."""
    requested = np.asarray(headings_deg, dtype=float)
    wrapped = (requested + 180.0) % 360.0 - 180.0  # in [-180, 180)
    if symmetric:
        magnitude = np.where(np.isclose(wrapped, -180.0), 180.0, np.abs(wrapped))
        mirror = (wrapped < 0) & ~np.isclose(wrapped, -180.0)
    else:
        magnitude, mirror = wrapped, np.zeros(requested.size, dtype=bool)
    magnitude = np.round(magnitude, 9)
    solved = np.unique(magnitude)
    index = np.searchsorted(solved, magnitude)
    return solved, index, mirror


def _cache_key(
    body: Any, rho: float, g: float, water_depth: float, headings: np.ndarray, method: str
) -> str:
    """Digest of everything a per-frequency result depends on."""
    digest = hashlib.sha256()
    cpt = _capytaine()
    for mesh in (body.mesh, body.lid_mesh):
        if mesh is None:
            digest.update(b"none")
            continue
        digest.update(np.ascontiguousarray(np.round(mesh.faces_centers, 8)).tobytes())
        digest.update(np.ascontiguousarray(np.round(mesh.faces_areas, 8)).tobytes())
        digest.update(type(mesh).__name__.encode())
    for name in _dof_names(body):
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


def _frequency_label(omega: float) -> str:
    if omega == 0:
        return "zero"
    if np.isinf(omega):
        return "inf"
    return f"{omega:.8f}"


class _FrequencySolver:
    """Solves all problems of one frequency at a time and clears Capytaine's cache."""

    def __init__(
        self,
        body: Any,
        *,
        rho: float,
        g: float,
        water_depth: float,
        wave_directions: np.ndarray,
        method: str,
        n_threads: int | None,
    ) -> None:
        cpt = _capytaine()
        self.cpt = cpt
        self.body = body
        self.rho, self.g, self.water_depth = float(rho), float(g), float(water_depth)
        self.wave_directions = np.asarray(wave_directions, dtype=float)
        self.dofs = _dof_names(body)
        self.method = method
        self.n_threads = n_threads
        self.solver = cpt.BEMSolver(method=method)

    def clear(self) -> None:
        """Drops the engine's cached influence matrices and LU factors (~ a few GB)."""
        engine = self.solver.engine
        for attribute in ("last_computed_matrices", "last_computed_inputs"):
            if hasattr(engine, attribute):
                setattr(engine, attribute, None)
        # Capytaine 3.0 also keeps every NestedBlockCirculantMatrix converted for the
        # LU solve in a class-level functools.lru_cache (maxsize 128): about 1.8 GB
        # per frequency at 8,500 panels, never released. Empty those caches too.
        try:
            from capytaine.tools import block_circulant_matrices as circulant
        except ImportError:  # other versions
            circulant = None
        if circulant is not None:
            for value in vars(circulant).values():
                if isinstance(value, type):
                    for member in vars(value).values():
                        if hasattr(member, "cache_clear"):
                            member.cache_clear()
        gc.collect()

    def _solve(self, problem: Any, what: str, omega: float) -> Any:
        try:
            with warnings.catch_warnings():
                # omega = 0 or inf: Capytaine's symbolic factors cast complex to float
                warnings.filterwarnings("ignore", message="Casting complex values to real")
                return self.solver.solve(
                    problem, keep_details=False, n_threads=self.n_threads, _check_wavelength=False
                )
        except Exception as error:  # noqa: BLE001 - re-raised with the frequency and problem
            self.clear()
            raise BEMError(
                f"Capytaine failed at omega = {_frequency_label(omega)} rad/s, {what}: {error}"
            ) from error

    def _check(self, values: np.ndarray, what: str, omega: float) -> np.ndarray:
        values = np.asarray(values)
        if not np.all(np.isfinite(values)):
            self.clear()
            bad = sorted({self.dofs[i] for i in np.argwhere(~np.isfinite(values))[:, 0]})
            raise BEMError(
                f"non-finite result at omega = {_frequency_label(omega)} rad/s, {what} "
                f"(DOFs {bad}); check the mesh"
            )
        return values

    def solve(self, omega: float) -> xr.Dataset:
        """Radiation of every DOF and (at finite, non-zero omega) diffraction at
        every wave direction. Values in Capytaine's convention (exp(-i w t))."""
        from capytaine.bem.airy_waves import froude_krylov_force

        cpt = self.cpt
        n = len(self.dofs)
        added = np.zeros((n, n))
        damping = np.zeros((n, n))
        common = dict(
            body=self.body, rho=self.rho, g=self.g, water_depth=self.water_depth, omega=omega
        )
        for j, dof in enumerate(self.dofs):
            what = f"radiation of {dof}"
            result = self._solve(cpt.RadiationProblem(radiating_dof=dof, **common), what, omega)
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Casting complex values to real")
                added[:, j] = self._check([result.added_mass[d] for d in self.dofs], what, omega)
                damping[:, j] = self._check(
                    [result.radiation_damping[d] for d in self.dofs], what, omega
                )
        regular = 0.0 < omega < np.inf
        n_dir = self.wave_directions.size if regular else 0
        diffraction = np.zeros((n_dir, n), dtype=complex)
        froude_krylov = np.zeros((n_dir, n), dtype=complex)
        for k in range(n_dir):
            beta = float(self.wave_directions[k])
            problem = cpt.DiffractionProblem(wave_direction=beta, **common)
            what = f"diffraction at heading {np.degrees(beta):g} deg"
            result = self._solve(problem, what, omega)
            diffraction[k] = self._check([result.forces[d] for d in self.dofs], what, omega)
            fk = froude_krylov_force(problem)
            froude_krylov[k] = self._check(
                [fk[d] for d in self.dofs], f"Froude-Krylov force, {what}", omega
            )
        self.clear()
        split = lambda x: np.stack([x.real, x.imag], axis=-1)  # noqa: E731
        return xr.Dataset(
            {
                "added_mass": (("i", "j"), added),
                "damping": (("i", "j"), damping),
                "diffraction": (("direction", "i", "complex"), split(diffraction)),
                "froude_krylov": (("direction", "i", "complex"), split(froude_krylov)),
            },
            coords={"direction": self.wave_directions[:n_dir], "complex": ["re", "im"]},
            attrs={
                "omega": float(omega),
                "phase": "capytaine exp(-i omega t)",
                "dofs": list(self.dofs),
            },
        )


def _as_body(
    body_or_mesh_path: Any,
    *,
    lid: bool,
    center_of_mass: Sequence[float] | None,
    mass: float | None,
    reference_point: Sequence[float],
) -> tuple[Any, bool]:
    """A Capytaine body from a body, a mesh or a mesh file; and whether its
    stiffness will include the weight terms (a centre of mass was given)."""
    cpt = _capytaine()
    if hasattr(body_or_mesh_path, "dofs"):
        components = _components(body_or_mesh_path)
        return body_or_mesh_path, all(c.center_of_mass is not None for c in components)
    if isinstance(body_or_mesh_path, (str, os.PathLike)):
        path = Path(body_or_mesh_path)
        if not path.exists():
            raise InputError(f"mesh file {path} does not exist")
        try:
            mesh = cpt.load_mesh(str(path))
        except Exception as error:  # noqa: BLE001
            raise InputError(f"{path}: Capytaine cannot read this mesh ({error})") from error
        name = path.stem
    elif hasattr(body_or_mesh_path, "faces_centers"):
        mesh, name = body_or_mesh_path, getattr(body_or_mesh_path, "name", None) or "body"
    else:
        raise InputError(
            "body_or_mesh_path must be a Capytaine FloatingBody/Multibody, a Capytaine mesh "
            f"or the path of a mesh file, got {type(body_or_mesh_path).__name__}"
        )
    mesh = mesh.immersed_part()
    lid_mesh = None
    if lid:
        try:
            lid_mesh = mesh.generate_lid(z=0.0)
            if lid_mesh.nb_faces == 0:
                lid_mesh = None
        except Exception as error:  # noqa: BLE001 - a lid is an improvement, not a requirement
            LOG.warning(
                "no lid generated for %s (%s): irregular frequencies are not removed", name, error
            )
    weight = center_of_mass is not None
    body = cpt.FloatingBody(
        mesh=mesh,
        lid_mesh=lid_mesh,
        dofs=cpt.rigid_body_dofs(rotation_center=tuple(reference_point)),
        center_of_mass=tuple(center_of_mass) if weight else tuple(reference_point),
        mass=mass,
        name=name,
    )
    return body, weight


def compute_hydrodynamics(
    body_or_mesh_path: Any,
    omegas: Sequence[float] | np.ndarray,
    headings_deg: Sequence[float] | np.ndarray = ALL_HEADINGS,
    *,
    rho: float = RHO,
    g: float = G,
    water_depth: float = np.inf,
    cache: str | os.PathLike | None = None,
    progress: bool = True,
    method: str = "direct",
    n_threads: int | None = None,
    zero_frequency: bool = True,
    use_symmetry: bool | None = None,
    lid: bool = True,
    center_of_mass: Sequence[float] | None = None,
    mass: float | None = None,
    mass_matrix: np.ndarray | None = None,
    reference_point: Sequence[float] = (0.0, 0.0, 0.0),
    source: str | None = None,
) -> HydroDB:
    """Radiation and diffraction with Capytaine, converted into a :class:`HydroDB`.

    ``body_or_mesh_path``: a Capytaine ``FloatingBody`` or ``Multibody`` (e.g.
    :func:`paper_module_body`, :func:`paper_array_body`), a Capytaine mesh, or
    the path of any mesh file Capytaine reads (then the immersed part is kept,
    a lid is generated at z = 0 if ``lid``, the six rigid-body DOFs rotate about
    ``reference_point``, and ``center_of_mass`` / ``mass`` give the weight terms
    of the stiffness; without ``center_of_mass`` the stiffness is buoyancy only
    and ``gravity_in_stiffness`` is False).

    Solves, for each frequency of ``omegas`` (rad/s, > 0) and at omega = inf
    (``added_mass_inf``) and, if ``zero_frequency``, omega = 0
    (``added_mass_zero``), the radiation problem of every DOF and the diffraction
    problem at every heading (degrees). When every component of the body is
    symmetric about the xz-plane (``use_symmetry=None`` detects it), only the
    headings folded into [0, 180] are solved and X(-beta) = s X(beta) with
    s = (+1, -1, +1, -1, +1, -1) per body fills the others.

    One frequency at a time: the solver's cached matrices are dropped after each
    (Capytaine otherwise keeps about 1.8 GB per frequency on 8,000 panels), every
    force is checked to be finite (:class:`BEMError` names the frequency and the
    problem), and with ``cache`` (a folder) each frequency is written to NetCDF as
    soon as it is solved, so a killed run resumes where it stopped. ``method``
    "direct" (default; the indirect method is 4-7% low in heave, roll and pitch
    damping on this module).

    The hydrostatic stiffness (:func:`hydrostatics`, 2-point quadrature) is
    stored with the attributes of the check (displacement, water-plane area,
    metacentric heights) in the database's attrs.
    """
    from tqdm.auto import tqdm

    cpt = _capytaine()
    omegas = np.asarray(omegas, dtype=float).ravel()
    if omegas.size < 2 or not np.all(np.isfinite(omegas)) or np.any(omegas <= 0):
        raise InputError(
            "omegas must hold at least 2 finite positive frequencies (rad/s); "
            "infinite and zero frequency are added by compute_hydrodynamics"
        )
    omegas = np.unique(omegas)
    headings = np.asarray(headings_deg, dtype=float).ravel()
    if headings.size == 0 or not np.all(np.isfinite(headings)):
        raise InputError("headings_deg must hold at least one finite heading (degrees)")
    if not (water_depth > 0):
        raise InputError(
            f"water_depth must be positive (np.inf for deep water), got {water_depth!r}"
        )
    if method not in ("direct", "indirect"):
        raise InputError(f"method must be 'direct' or 'indirect', got {method!r}")

    body, weight_in_stiffness = _as_body(
        body_or_mesh_path,
        lid=lid,
        center_of_mass=center_of_mass,
        mass=mass,
        reference_point=reference_point,
    )
    components = _components(body)
    dof_names = _dof_names(body)
    n = len(dof_names)
    symmetric = _is_xz_symmetric(body) if use_symmetry is None else bool(use_symmetry)
    solved, heading_index, mirror = _solved_headings(headings, symmetric)

    hydro = hydrostatics(body, rho=rho, g=g)
    names = [c.name for c in components]
    is_paper = all(
        c.mass is not None and np.isclose(c.mass, MASS) for c in components
    ) and np.allclose(hydro["waterplane_area"], WATERPLANE_AREA, rtol=0.01)
    report = check_paper_hydrostatics(hydro, rho=rho, g=g) if is_paper else []
    for line in report:
        LOG.info("%s", line)
    if mass_matrix is None and is_paper:
        mass_matrix = np.zeros((n, n))
        for k in range(len(components)):
            mass_matrix[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = module_mass_matrix()

    key = _cache_key(body, rho, g, water_depth, solved, method)
    folder = Path(cache) if cache is not None else None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    solver = _FrequencySolver(
        body,
        rho=rho,
        g=g,
        water_depth=water_depth,
        wave_directions=np.radians(solved),
        method=method,
        n_threads=n_threads,
    )
    special = [np.inf] + ([0.0] if zero_frequency else [])
    todo = [*special, *omegas.tolist()]
    results: dict[float, xr.Dataset] = {}
    started = time.perf_counter()
    n_solved = 0
    bar = tqdm(
        todo,
        desc=f"Capytaine ({body.mesh_including_lid.nb_faces} panels)",
        unit="freq",
        disable=not progress,
        file=sys.stderr,
    )
    for omega in bar:
        path = folder / f"{key}_omega_{_frequency_label(omega)}.nc" if folder is not None else None
        bar.set_postfix_str(f"omega={_frequency_label(omega)}")
        if path is not None and path.exists():
            with xr.open_dataset(path, engine="h5netcdf") as opened:
                data = opened.load()
            if data.attrs.get("key") == key:
                results[omega] = data
                continue
        tic = time.perf_counter()
        data = solver.solve(omega)
        n_solved += 1
        data.attrs["key"] = key
        data.attrs["solve_seconds"] = time.perf_counter() - tic
        if path is not None:
            partial = path.with_suffix(".part")
            data.to_netcdf(partial, engine="h5netcdf")
            os.replace(partial, path)
        results[omega] = data
    bar.close()
    elapsed = time.perf_counter() - started
    LOG.info("solved %d of %d frequencies in %.1f s", n_solved, len(todo), elapsed)

    # --- conversion into vlfs's conventions ---
    finite = omegas.tolist()
    added = np.stack([results[w]["added_mass"].values for w in finite])
    damping = np.stack([results[w]["damping"].values for w in finite])
    capytaine_x = np.stack(
        [
            (results[w]["diffraction"] + results[w]["froude_krylov"]).sel(complex="re").values
            + 1j
            * (results[w]["diffraction"] + results[w]["froude_krylov"]).sel(complex="im").values
            for w in finite
        ]
    )  # (omega, solved heading, i), exp(-i w t)
    excitation = np.conj(capytaine_x)[:, heading_index, :]
    sign = np.tile(XZ_MIRROR_SIGN, len(components))
    excitation[:, mirror, :] *= sign
    added_mass_inf = results[np.inf]["added_mass"].values
    added_mass_zero = results[0.0]["added_mass"].values if zero_frequency else None
    reference_points = np.array([_rotation_center(c) for c in components])

    source = source or (
        f"Capytaine {cpt.__version__} ({method} method), {body.mesh.nb_faces} hull + "
        f"{0 if body.lid_mesh is None else body.lid_mesh.nb_faces} lid panels"
        f"{', xz heading symmetry' if symmetric else ''}"
    )
    db = HydroDB.from_arrays(
        omega=omegas,
        added_mass=added,
        damping=damping,
        added_mass_inf=added_mass_inf,
        hydrostatic_stiffness=hydro["stiffness"],
        excitation=excitation,
        headings=headings,
        rho=rho,
        g=g,
        water_depth=water_depth,
        body_names=names,
        reference_points=reference_points,
        gravity_in_stiffness=weight_in_stiffness,
        source=source,
        added_mass_zero=added_mass_zero,
        mass_matrix=mass_matrix,
        added_mass_inf_origin="file",
    )
    attrs = db.dataset.attrs
    attrs.update(
        {
            "capytaine_version": str(cpt.__version__),
            "bem_method": method,
            "n_hull_panels": int(body.mesh.nb_faces),
            "n_lid_panels": int(0 if body.lid_mesh is None else body.lid_mesh.nb_faces),
            "max_panel_radius_m": float(body.mesh_including_lid.faces_radiuses.max()),
            "heading_symmetry_xz": int(symmetric),
            "solved_headings_deg": solved.astype(float),
            "reference_point_note": (
                "rotations about each body's water-plane centre on the still-water line"
            ),
            "stiffness_note": (
                "Capytaine's hydrostatic stiffness, 2-point quadrature; includes the weight terms "
                "-m g z_G in roll and pitch (mass = stated mass)"
                if weight_in_stiffness
                else "Capytaine's hydrostatic stiffness (buoyancy only, no weight terms)"
            ),
            "displaced_volume_m3": np.asarray(hydro["displaced_volume"]),
            "displaced_mass_kg": np.asarray(hydro["displaced_mass"]),
            "mass_kg": np.asarray(hydro["mass"]),
            "waterplane_area_m2": np.asarray(hydro["waterplane_area"]),
            "center_of_buoyancy_m": np.concatenate(hydro["center_of_buoyancy"]),
            "center_of_gravity_m": np.concatenate(hydro["center_of_mass"]),
            "gm_t_m": np.asarray(hydro["gm_t"]),
            "gm_l_m": np.asarray(hydro["gm_l"]),
            "gm_t_effective_m": np.asarray(hydro["gm_t_effective"]),
            "gm_l_effective_m": np.asarray(hydro["gm_l_effective"]),
            "hydrostatics_report": "\n".join(report),
            "wall_time_this_call_s": float(elapsed),
            "n_frequencies_solved_now": int(n_solved),
        }
    )
    seconds = [results[w].attrs.get("solve_seconds") for w in todo]
    if all(t is not None for t in seconds):  # older cache files did not record it
        attrs["bem_solve_time_s"] = float(sum(seconds))
    if is_paper:
        attrs["c33_over_rho_g_awp"] = float(hydro["stiffness"][2, 2] / (rho * g * WATERPLANE_AREA))
        attrs["displacement_over_stated_mass"] = float(hydro["displaced_mass"][0] / MASS)
    return db


def symmetrized(db: HydroDB) -> tuple[HydroDB, dict[str, float]]:
    """The database with A, B, A_inf and A_0 replaced by (M + M^T) / 2.

    Radiation matrices are symmetric in theory; the direct method leaves an
    asymmetry of O(1%) on coarse meshes, and the time stepper needs a symmetric
    M + A_inf. Returns the new database and, per matrix, the largest asymmetry
    removed, |M_ij - M_ji| / sqrt(|M_ii M_jj|) (for the damping only at the
    frequencies where the diagonal is not ~0, i.e. above 1% of its peak), also
    stored in the attrs as ``max_relative_asymmetry_<name>``.
    """
    data = db.dataset.copy()
    worst: dict[str, float] = {}
    for name in ("added_mass", "damping", "added_mass_inf", "added_mass_zero"):
        if name not in data:
            continue
        values = data[name].values
        diagonal = np.abs(np.einsum("...ii->...i", values))
        scale = np.sqrt(diagonal[..., :, None] * diagonal[..., None, :])
        transposed = np.swapaxes(values, -1, -2)
        relative = np.abs(values - transposed) / np.where(scale > 0, scale, 1.0)
        if name == "damping":
            peak = diagonal.max(axis=0)  # per DOF over the frequencies
            significant = (diagonal[:, :, None] > 0.01 * peak[:, None]) & (
                diagonal[:, None, :] > 0.01 * peak[None, :]
            )
            relative = np.where(significant, relative, 0.0)
        worst[name] = float(np.max(relative))
        data[name] = (data[name].dims, (values + transposed) / 2)
        data.attrs[f"max_relative_asymmetry_{name}"] = worst[name]
    data.attrs["symmetrized"] = 1
    return HydroDB(data), worst


# --- command line ---------------------------------------------------------------------


def _parse_grid(text: str, what: str) -> np.ndarray:
    """``"a:b:step"`` (inclusive) or a comma-separated list."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if step <= 0:
                raise ValueError("step must be positive")
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            return np.round(start + step * np.arange(count), 10)
        return np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError as error:
        raise InputError(
            f"--{what}: expected 'start:stop:step' or a comma-separated list, got {text!r} "
            f"({error})"
        ) from error


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vlfs.hydro.bem --output FILE ...``: computes a database with Capytaine."""
    parser = argparse.ArgumentParser(
        prog="python -m vlfs.hydro.bem",
        description="Hydrodynamic database of the paper's semi-submersible module (or of an "
        "array of them, or of any mesh file) with Capytaine, written with HydroDB.to_netcdf.",
    )
    parser.add_argument("--output", required=True, type=Path, help="NetCDF file to write")
    parser.add_argument(
        "--resolution",
        type=float,
        default=2.5,
        help="nominal panel size of the module's mesh in metres (default 2.5: "
        "10,000 hull + 1,024 lid panels)",
    )
    parser.add_argument(
        "--omegas",
        default="0.05:2.5:0.05",
        help="wave frequencies in rad/s, 'start:stop:step' or a list (default "
        "0.05:2.5:0.05); infinite (and zero) frequency are always added",
    )
    parser.add_argument(
        "--headings", default="0:345:15", help="headings in degrees (default 0:345:15)"
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="folder for per-frequency results; a killed run resumes from it",
    )
    parser.add_argument(
        "--modules",
        type=int,
        default=1,
        help="number of modules end to end with hydrodynamic interaction (default 1; "
        "the paper's array is 5)",
    )
    parser.add_argument(
        "--spacing",
        type=float,
        default=ARRAY_SPACING,
        help="distance between module centres in metres (default 300)",
    )
    parser.add_argument(
        "--mesh",
        type=Path,
        default=None,
        help="any mesh file Capytaine reads, instead of the paper's module",
    )
    parser.add_argument(
        "--center-of-mass",
        type=float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="with --mesh: centre of mass, for the weight terms of the stiffness",
    )
    parser.add_argument("--mass", type=float, default=None, help="with --mesh: mass in kg")
    parser.add_argument(
        "--water-depth", type=float, default=np.inf, help="metres (default inf: deep water)"
    )
    parser.add_argument("--rho", type=float, default=RHO, help="water density (default 1025)")
    parser.add_argument("--g", type=float, default=G, help="gravity (default 9.81)")
    parser.add_argument("--method", choices=("direct", "indirect"), default="direct")
    parser.add_argument("--n-threads", type=int, default=None, help="BLAS/OpenMP threads")
    parser.add_argument(
        "--no-zero-frequency", action="store_true", help="skip the omega = 0 radiation"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--no-symmetrize",
        action="store_true",
        help="keep A and B as solved (default: replace them by (A + A^T)/2)",
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    LOG.setLevel(logging.INFO)
    try:
        omegas = _parse_grid(args.omegas, "omegas")
        headings = _parse_grid(args.headings, "headings")
        started = time.perf_counter()
        if args.mesh is not None:
            body: Any = args.mesh
        elif args.modules == 1:
            body = paper_module_body(args.resolution)
        else:
            body = paper_array_body(args.resolution, n_modules=args.modules, spacing=args.spacing)
        db = compute_hydrodynamics(
            body,
            omegas,
            headings,
            rho=args.rho,
            g=args.g,
            water_depth=args.water_depth,
            cache=args.cache,
            progress=not args.no_progress,
            method=args.method,
            n_threads=args.n_threads,
            zero_frequency=not args.no_zero_frequency,
            center_of_mass=args.center_of_mass,
            mass=args.mass,
        )
        if not args.no_symmetrize:
            db, asymmetry = symmetrized(db)
            LOG.info(
                "symmetrized A, B, A_inf, A_0; largest asymmetry removed, relative to "
                "sqrt(M_ii M_jj): %s",
                ", ".join(f"{name} {value:.2e}" for name, value in asymmetry.items()),
            )
        args.output.parent.mkdir(parents=True, exist_ok=True)
        db.to_netcdf(args.output)
    except (InputError, BEMError, ImportError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    attrs = db.dataset.attrs
    print(db)
    if attrs.get("hydrostatics_report"):
        print(attrs["hydrostatics_report"])
    print(
        f"wrote {args.output} ({args.output.stat().st_size / 1e6:.2f} MB) in "
        f"{time.perf_counter() - started:.0f} s "
        f"({attrs['n_frequencies_solved_now']} frequencies solved now, "
        f"{attrs['n_hull_panels']} hull + {attrs['n_lid_panels']} lid panels, Capytaine "
        f"{attrs['capytaine_version']})"
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
