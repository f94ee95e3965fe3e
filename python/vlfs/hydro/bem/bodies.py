"""Capytaine bodies as vlfs sees them: components, DOFs in vlfs's order, rotation centres.

Also builds a body from a mesh or a mesh file (:func:`body_from`), for the bodies
that are not the paper's module.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from ..database import DOF_NAMES
from ._capytaine import import_capytaine

LOG = logging.getLogger(__name__)


def is_multibody(body: Any) -> bool:
    """Whether ``body`` is a ``capytaine.Multibody`` (a ``FloatingBody`` has no ``body_masks``).

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.

    Returns
    -------
    bool
    """
    return hasattr(body, "body_masks")


def components(body: Any) -> list[Any]:
    """The ``FloatingBody`` components of a ``FloatingBody`` or a ``Multibody``.

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.

    Returns
    -------
    list of capytaine.FloatingBody
        ``[body]`` for a single body.
    """
    return list(body.bodies) if is_multibody(body) else [body]


def rotation_center(body: Any) -> np.ndarray:
    """The one point a body's rotation DOFs rotate about.

    Parameters
    ----------
    body : capytaine.FloatingBody
        One body.

    Returns
    -------
    numpy.ndarray
        (3,), m.

    Raises
    ------
    InputError
        When its rotation DOFs do not share one rotation centre.
    """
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


def rigid_dof_names(body: Any) -> list[str]:
    """Capytaine names of the six rigid-body DOFs of a ``FloatingBody``, in vlfs's order.

    Parameters
    ----------
    body : capytaine.FloatingBody
        One body.

    Returns
    -------
    list of str
        Surge, sway, heave, roll, pitch, yaw.

    Raises
    ------
    InputError
        When one of the six is missing.
    """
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


def dof_names(body: Any) -> list[str]:
    """Capytaine names of all DOFs of a body, in vlfs's order (body-major).

    Parameters
    ----------
    body : capytaine.FloatingBody or capytaine.Multibody
        A body or an array of bodies.

    Returns
    -------
    list of str
        Six per component, ``"<component>__<Mode>"`` in a ``Multibody``.

    Raises
    ------
    InputError
        When a component lacks a rigid-body DOF.
    """
    if not is_multibody(body):
        return rigid_dof_names(body)
    names = []
    for component in components(body):
        for name in rigid_dof_names(component):
            full = name if "__" in name else f"{component.name}__{name}"
            if full not in body.dofs:
                raise InputError(f"multibody DOF {full!r} not found among {list(body.dofs)[:8]}...")
            names.append(full)
    return names


def body_from(
    body_or_mesh_path: Any,
    *,
    lid: bool,
    center_of_mass: Sequence[float] | None,
    mass: float | None,
    reference_point: Sequence[float],
) -> tuple[Any, bool]:
    """A Capytaine body from a body, a mesh or a mesh file.

    A mesh or a mesh file is cut to its immersed part, given a lid at z = 0 (if
    ``lid`` and Capytaine can make one) and the six rigid-body DOFs about
    ``reference_point``.

    Parameters
    ----------
    body_or_mesh_path : capytaine body or mesh, str or os.PathLike
        A body is returned as it is.
    lid : bool
        Whether to generate a lid for a mesh.
    center_of_mass : sequence of float or None
        (3,), m: for a mesh, where its weight acts (None: no weight terms).
    mass : float or None
        For a mesh, kg (None: the displaced mass).
    reference_point : sequence of float
        (3,), m: for a mesh, the point its rotations are about.

    Returns
    -------
    body : capytaine.FloatingBody or capytaine.Multibody
    weight_in_stiffness : bool
        Whether its hydrostatic stiffness will include the weight terms (every
        component has a centre of mass, or one was given).

    Raises
    ------
    InputError
        When the mesh file does not exist or Capytaine cannot read it, or the
        argument is none of the above.
    """
    cpt = import_capytaine()
    if hasattr(body_or_mesh_path, "dofs"):
        parts = components(body_or_mesh_path)
        return body_or_mesh_path, all(c.center_of_mass is not None for c in parts)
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
        center_of_mass=tuple(reference_point) if center_of_mass is None else tuple(center_of_mass),
        mass=mass,
        name=name,
    )
    return body, weight
