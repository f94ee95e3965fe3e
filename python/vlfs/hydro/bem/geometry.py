"""The paper's semi-submersible module: its dimensions, mesh, mass and Capytaine bodies.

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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ...errors import InputError
from ._capytaine import import_capytaine

#: Draft, m: the baseline (pontoon bottom) is at z = -DRAFT.
DRAFT = 28.95
#: Each pontoon's length (x), width (y) and height (z), m.
PONTOON_LENGTH, PONTOON_WIDTH, PONTOON_HEIGHT = 275.0, 34.5, 12.5
#: ``|y|`` of the pontoons' (and the columns') centre lines, m.
PONTOON_Y = 45.0
#: Radius of the columns, m.
COLUMN_RADIUS = 12.5
#: ``|x|`` of the columns' centres, m.
COLUMN_X = (33.75, 101.25)
#: Stated mass, kg.
MASS = 2.975e8
#: Centre of gravity above the baseline, m.
KG = 30.99
#: Centre of gravity above the still-water line, m (+2.04).
Z_G = KG - DRAFT
#: Radii of gyration about the centre of gravity (roll, pitch, yaw), m.
RADII_OF_GYRATION = (50.41, 80.49, 90.67)
#: Water-plane area of the eight columns, m^2 (3927).
WATERPLANE_AREA = 8 * math.pi * COLUMN_RADIUS**2
#: Spacing of the five-module array (modules end to end, 300 m apart in x), m.
ARRAY_SPACING = 300.0

#: A function giving, at a panel's centre, a vector on the side its normal must point to.
Outward = Callable[[np.ndarray], np.ndarray]


def _area_preserving_radius(radius: float, n_sides: int) -> float:
    """Radius of the regular polygon whose area is that of a circle.

    Keeps the water-plane area and the displaced volume of a faceted column exact.

    Parameters
    ----------
    radius : float
        The circle's radius, m.
    n_sides : int
        The polygon's number of sides.

    Returns
    -------
    float
        The polygon's circumradius, m.
    """
    angle = 2 * math.pi / n_sides
    return radius * math.sqrt(angle / math.sin(angle))


def _panel_count(length: float, size: float, minimum: int = 1) -> int:
    """Number of panels of at most ``size`` along ``length`` (at least ``minimum``).

    Parameters
    ----------
    length, size : float
        The length to cover and the largest panel size, m.
    minimum : int, optional
        The fewest panels.

    Returns
    -------
    int
    """
    return max(minimum, int(math.ceil(length / size - 1e-9)))


def _upward(point: np.ndarray) -> np.ndarray:
    """Normal side of the pontoon tops: up.

    Parameters
    ----------
    point : numpy.ndarray
        (3,): a face's centre, m (not used: the same everywhere).

    Returns
    -------
    numpy.ndarray
        (3,): +z.
    """
    return np.array([0.0, 0.0, 1.0])


def _downward(point: np.ndarray) -> np.ndarray:
    """Normal side of the lid: down, Capytaine's convention for lids.

    Parameters
    ----------
    point : numpy.ndarray
        (3,): a face's centre, m (not used: the same everywhere).

    Returns
    -------
    numpy.ndarray
        (3,): -z.
    """
    return np.array([0.0, 0.0, -1.0])


def _away_from_axis(centre: np.ndarray) -> Outward:
    """Normal side of a column wall: away from the column's vertical axis.

    Parameters
    ----------
    centre : numpy.ndarray
        (2,): the axis' x and y, m.

    Returns
    -------
    callable
    """

    def outward(point: np.ndarray) -> np.ndarray:
        return np.array([point[0] - centre[0], point[1] - centre[1], 0.0])

    return outward


class _PanelSet:
    """Vertices and quadrilateral or triangular faces, with outward normals enforced."""

    def __init__(self) -> None:
        self.vertices: list[np.ndarray] = []
        self.faces: list[list[int]] = []
        self._count = 0

    def add(self, vertices: np.ndarray, faces: Sequence[Sequence[int]], outward: Outward) -> None:
        """Appends a patch, each face turned so that its normal points to ``outward``'s side.

        Parameters
        ----------
        vertices : numpy.ndarray
            (n_vertices, 3), m.
        faces : sequence of sequence of int
            Vertex indices of each face (3 or 4), into ``vertices``.
        outward : callable
            ``outward(centre) -> vector``: the side the normal of the face with
            that centre must point to.
        """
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
        """The patches as one Capytaine ``Mesh``.

        Parameters
        ----------
        name : str
            The mesh's name.

        Returns
        -------
        capytaine.Mesh
        """
        cpt = import_capytaine()
        return cpt.Mesh(np.concatenate(self.vertices), self.faces, name=name)


def _grid(
    origin: np.ndarray, u: np.ndarray, v: np.ndarray, nu: int, nv: int
) -> tuple[np.ndarray, list[list[int]]]:
    """Structured ``nu`` x ``nv`` grid of the parallelogram ``origin + [0,1] u + [0,1] v``.

    Parameters
    ----------
    origin, u, v : numpy.ndarray
        (3,), m.
    nu, nv : int
        Panels along ``u`` and ``v``.

    Returns
    -------
    vertices : numpy.ndarray
        ((nu + 1) (nv + 1), 3), m.
    faces : list of list of int
        Four vertex indices per panel.
    """
    s = np.linspace(0.0, 1.0, nu + 1)
    t = np.linspace(0.0, 1.0, nv + 1)
    vertices = (origin + s[:, None, None] * u + t[None, :, None] * v).reshape(-1, 3)
    faces = [
        [i * (nv + 1) + j, (i + 1) * (nv + 1) + j, (i + 1) * (nv + 1) + j + 1, i * (nv + 1) + j + 1]
        for i in range(nu)
        for j in range(nv)
    ]
    return vertices, faces


def _ring_faces(n_rings: int, n_theta: int, first: int = 0) -> list[list[int]]:
    """Quadrilaterals between consecutive rings of ``n_theta`` vertices each.

    Parameters
    ----------
    n_rings : int
        Number of bands (rings - 1).
    n_theta : int
        Vertices per ring.
    first : int, optional
        Index of the first ring's first vertex.

    Returns
    -------
    list of list of int
    """
    return [
        [
            first + k * n_theta + i,
            first + k * n_theta + (i + 1) % n_theta,
            first + (k + 1) * n_theta + (i + 1) % n_theta,
            first + (k + 1) * n_theta + i,
        ]
        for k in range(n_rings)
        for i in range(n_theta)
    ]


def _module_quarter(resolution: float, lid: bool) -> tuple[Any, Any]:
    """Hull and lid panels of the quarter x <= 0, y <= 0 of the module.

    Parameters
    ----------
    resolution : float
        Nominal panel size, m.
    lid : bool
        Whether to mesh the lid.

    Returns
    -------
    hull : capytaine.Mesh
    lid : capytaine.Mesh or None
    """
    h = float(resolution)
    z_bottom, z_top = -DRAFT, -DRAFT + PONTOON_HEIGHT
    half_width = PONTOON_WIDTH / 2
    x_end = -PONTOON_LENGTH / 2
    yc = -PONTOON_Y
    y0, y1 = yc - half_width, yc + half_width
    # Columns: polygon with n_theta sides (a multiple of 8 so the O-grid meets the
    # corners of its square), radius chosen so that its area is pi R^2.
    n_theta = 8 * _panel_count(2 * math.pi * COLUMN_RADIUS / h / 8, 1.0, minimum=3)
    radius = _area_preserving_radius(COLUMN_RADIUS, n_theta)
    theta = 2 * math.pi * np.arange(n_theta) / n_theta
    ring = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    columns_x = [-COLUMN_X[0], -COLUMN_X[1]]

    hull = _PanelSet()

    def out_of_box(p: np.ndarray) -> np.ndarray:
        # outward normal of the pontoon faces: away from the box centre, along the face
        centre = np.array([x_end / 2, yc, (z_bottom + z_top) / 2])
        d = (p - centre) / np.array([-x_end / 2, half_width, PONTOON_HEIGHT / 2])
        axis = int(np.argmax(np.abs(d)))
        vector = np.zeros(3)
        vector[axis] = np.sign(d[axis])
        return vector

    nx = _panel_count(-x_end, h)
    ny = _panel_count(PONTOON_WIDTH, h)
    nz = _panel_count(PONTOON_HEIGHT, h)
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
    square = half_width
    n_radial = _panel_count(square * (math.sqrt(2) + 1) / 2 - radius, h)  # mean O-grid depth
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
        hull.add(vertices, _ring_faces(n_radial, n_theta), _upward)
        spans.append((xc - square, xc + square))
    edges = sorted([x_end, 0.0] + [e for span in spans for e in span])
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        if b - a > 1e-9:
            hull.add(
                *_grid(
                    np.array([a, y0, z_top]),
                    np.array([b - a, 0, 0]),
                    np.array([0, PONTOON_WIDTH, 0]),
                    _panel_count(b - a, h),
                    ny,
                ),
                _upward,
            )

    # column walls from the pontoon top to the water line
    n_vertical = _panel_count(-z_top, h)
    z_levels = np.linspace(z_top, 0.0, n_vertical + 1)
    lid_panels = _PanelSet()
    n_lid = _panel_count(radius, 1.5 * h)
    for xc in columns_x:
        centre = np.array([xc, yc])
        vertices = np.concatenate(
            [np.column_stack([centre + radius * ring, np.full(n_theta, z)]) for z in z_levels]
        )
        hull.add(vertices, _ring_faces(n_vertical, n_theta), _away_from_axis(centre))
        if lid:
            # lid: polar rings at z = 0 around a centre vertex, normals down
            rings = [
                np.column_stack([centre + radius * r / n_lid * ring, np.zeros(n_theta)])
                for r in range(1, n_lid + 1)
            ]
            vertices = np.concatenate([np.array([[centre[0], centre[1], 0.0]]), *rings])
            faces = [[0, 1 + i, 1 + (i + 1) % n_theta] for i in range(n_theta)]
            faces += _ring_faces(n_lid - 1, n_theta, first=1)
            lid_panels.add(vertices, faces, _downward)
    return hull.mesh("module_quarter"), (lid_panels.mesh("module_lid_quarter") if lid else None)


def paper_module_mesh(resolution: float = 3.0, *, lid: bool = True) -> tuple[Any, Any]:
    """Wetted hull of the paper's module and its lid, as Capytaine meshes.

    Each mesh is a quarter (x <= 0, y <= 0) reflected about yOz then xOz
    (``capytaine.ReflectionSymmetricMesh``), so the solver uses both planes of
    symmetry. The columns are regular polygons whose area is exactly pi R^2, so
    the water-plane area and the displaced volume are exact.

    Parameters
    ----------
    resolution : float, optional
        Nominal panel size, m, in [0.3, 50] (the lid's panels are 1.5 times larger).
    lid : bool, optional
        Whether to mesh the lid (the water plane inside the columns).

    Returns
    -------
    hull : capytaine.ReflectionSymmetricMesh
    lid : capytaine.ReflectionSymmetricMesh or None
        None when ``lid=False``.

    Raises
    ------
    InputError
        When ``resolution`` is not a panel size in [0.3, 50] m.
    ImportError
        Without Capytaine 3.
    """
    if not (isinstance(resolution, (int, float)) and 0.3 <= resolution <= 50):
        raise InputError(
            f"resolution must be a panel size in metres in [0.3, 50], got {resolution!r}"
        )
    cpt = import_capytaine()
    quarter, quarter_lid = _module_quarter(float(resolution), lid)

    def symmetric(mesh: Any, name: str) -> Any:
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
    """Rigid-body mass matrix about a reference point.

    Parameters
    ----------
    mass : float, optional
        Mass, kg (default the paper module's).
    center_of_gravity : sequence of float, optional
        (3,), m.
    radii_of_gyration : sequence of float, optional
        (3,) about the centre of gravity, principal axes along x, y, z, m.
    reference_point : sequence of float, optional
        (3,), m: the point rotations are about.

    Returns
    -------
    numpy.ndarray
        (6, 6): kg, kg m, kg m^2.
    """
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
    """The paper's module as a Capytaine ``FloatingBody``.

    The mesh of :func:`paper_module_mesh`, six rigid-body DOFs about (0, 0, 0),
    the stated mass 2.975e8 kg and centre of gravity (0, 0, +2.04 m).

    Parameters
    ----------
    resolution : float, optional
        Nominal panel size, m.
    lid : bool, optional
        Whether the body has a lid.
    name : str, optional
        The body's name (its DOFs' prefix in a ``Multibody``).

    Returns
    -------
    capytaine.FloatingBody

    Raises
    ------
    InputError
        When ``resolution`` is not a panel size in [0.3, 50] m.
    """
    cpt = import_capytaine()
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
    """Paper modules end to end along x, as one Capytaine ``Multibody``.

    Centred on x = 0, with full hydrodynamic interaction; 6 DOFs per module,
    about each module's water-plane centre. The array keeps the xz-plane of
    symmetry (the solver uses it); each module's own yz-plane is lost by the
    translation.

    Parameters
    ----------
    resolution : float, optional
        Nominal panel size, m.
    n_modules : int, optional
        Number of modules (default 5, the paper's array).
    spacing : float, optional
        Distance between module centres, m (more than the pontoon length).
    lid : bool, optional
        Whether each module has a lid.

    Returns
    -------
    capytaine.Multibody
        Bodies ``module1`` ... ``module<n>``, in increasing x.

    Raises
    ------
    InputError
        When ``n_modules`` is not a positive integer, ``spacing`` does not exceed
        the pontoon length, or ``resolution`` is out of range.
    """
    cpt = import_capytaine()
    if not (isinstance(n_modules, int) and n_modules >= 1):
        raise InputError(f"n_modules must be a positive integer, got {n_modules!r}")
    if not spacing > PONTOON_LENGTH:
        raise InputError(
            f"spacing must exceed the pontoon length {PONTOON_LENGTH} m, got {spacing!r}"
        )
    hull, lid_mesh = paper_module_mesh(resolution, lid=lid)
    offsets = (np.arange(n_modules) - (n_modules - 1) / 2) * float(spacing)

    def shifted(mesh: Any, x: float, name: str) -> Any:
        # keep the xOz symmetry (shared by the whole array), drop each module's own yOz
        return cpt.ReflectionSymmetricMesh(
            mesh.half.merged().translated((x, 0.0, 0.0)), plane="xOz", name=name
        )

    bodies = []
    for k, offset in enumerate(offsets):
        x = float(offset)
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
