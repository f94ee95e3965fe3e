"""Symmetries of a BEM result: headings mirrored about the xz-plane, symmetric radiation matrices.

A body symmetric about the xz-plane (y -> -y) that rotates about a point with
y = 0 has ``X(-beta) = s X(beta)``, ``s = (+1, -1, +1, -1, +1, -1)`` per body
(sway, roll and yaw change sign): only the headings folded into [0, 180] deg
are solved. Radiation matrices are symmetric in theory, and :func:`symmetrized`
makes them so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..database import HydroDB
from .bodies import components, rotation_center

#: Headings solved when a body is symmetric about the xz-plane, deg; the others are
#: filled by beta -> -beta.
HALF_HEADINGS = tuple(float(h) for h in range(0, 181, 15))
#: Every 15 deg, deg: the headings of the shipped database.
ALL_HEADINGS = tuple(float(h) for h in range(0, 360, 15))
#: Sign of each rigid-body mode under the reflection y -> -y.
XZ_MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def is_xz_symmetric(body: Any, tol: float = 1e-6) -> bool:
    """Whether a body's excitation at ``-beta`` follows from that at ``beta``.

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.
    tol : float, optional
        Largest ``|y|`` of a rotation centre, m, and largest mismatch of a mirrored
        panel relative to the body's size.

    Returns
    -------
    bool
        True if every component's mesh is symmetric about the xz-plane (each
        panel's mirror image is a panel: centre, normal and area) and it
        rotates about a point with y = 0.
    """
    from scipy.spatial import cKDTree

    for component in components(body):
        if abs(rotation_center(component)[1]) > tol:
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


def solved_headings(
    headings_deg: np.ndarray, symmetric: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The headings to solve for the requested ones.

    Parameters
    ----------
    headings_deg : numpy.ndarray
        (n,) requested headings, deg.
    symmetric : bool
        Whether the body is symmetric about the xz-plane (:func:`is_xz_symmetric`).

    Returns
    -------
    solved : numpy.ndarray
        The distinct headings to solve, deg, increasing: in [0, 180] if
        ``symmetric``, else in [-180, 180).
    index : numpy.ndarray
        (n,) int: for each requested heading, its solved heading in ``solved``.
    mirror : numpy.ndarray
        (n,) bool: whether the requested heading is the mirror image (``-beta``)
        of its solved heading.
    """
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


def unfolded_excitation(
    solved: np.ndarray, index: np.ndarray, mirror: np.ndarray, n_bodies: int
) -> np.ndarray:
    """The excitation at the requested headings from that at the solved ones.

    Parameters
    ----------
    solved : numpy.ndarray
        (n_w, n_solved, 6 n_bodies), complex: at the solved headings.
    index, mirror : numpy.ndarray
        (n,) of :func:`solved_headings`.
    n_bodies : int
        Number of bodies (6 DOFs each).

    Returns
    -------
    numpy.ndarray
        (n_w, n, 6 n_bodies), complex: ``s X(beta)`` at a mirrored heading.
    """
    excitation = solved[:, index, :]
    excitation[:, mirror, :] *= np.tile(XZ_MIRROR_SIGN, n_bodies)
    return excitation


def symmetrized(db: HydroDB) -> tuple[HydroDB, dict[str, float]]:
    """The database with its radiation matrices replaced by ``(M + M^T) / 2``.

    Radiation matrices are symmetric in theory; the direct method leaves an
    asymmetry of O(1%) on coarse meshes, and the time stepper needs a symmetric
    ``M + A_inf``. The largest asymmetry removed is also stored in the attrs as
    ``max_relative_asymmetry_<name>``, and ``symmetrized = 1``.

    Parameters
    ----------
    db : HydroDB
        A database, e.g. of :func:`~vlfs.hydro.bem.compute.compute_hydrodynamics`.

    Returns
    -------
    HydroDB
        ``added_mass``, ``damping``, ``added_mass_inf`` and (if present)
        ``added_mass_zero`` symmetrized.
    dict of str to float
        Per matrix, the largest asymmetry removed,
        ``|M_ij - M_ji| / sqrt(|M_ii M_jj|)`` (for the damping only at the
        frequencies where both diagonal entries are above 1% of their peak).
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
