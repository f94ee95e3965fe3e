"""NEMOH (v2 layout) results to :class:`HydroDB`.

A NEMOH case folder holds ``Nemoh.cal``, ``results/`` (``RadiationCoefficients.tec``,
``ExcitationForce.tec``, ``IRF.tec``) and ``mesh/`` (``KH.dat``,
``Hydrostatics.dat``). The ``.tec`` files are Tecplot ASCII in dimensional SI units:

- ``RadiationCoefficients.tec``: one zone per radiating DOF j ("Motion of body b
  in DoF j"), rows ``w, A(1,j), B(1,j), ..., A(n,j), B(n,j)``: column pair k is
  the force on DOF k due to motion of DOF j, i.e. ``A[k, j]``;
- ``ExcitationForce.tec``: one zone per heading ("... beta = <deg> deg"), rows
  ``w, |F_1|, angle(F_1), ...``, angle in radians, total excitation per metre of
  wave amplitude;
- ``IRF.tec``: one zone per DOF j, rows ``t, AddedMass(1,j), IRF(1,j), ...``;
  ``AddedMass`` is NEMOH's infinite-frequency added mass (the same at every t)
  and ``IRF`` the radiation kernel ``K(t) = (2/pi) int B(w) cos(w t) dw`` over the
  computed frequencies.

Time convention, found from the data (tests/test_nemoh.py checks both points):

1. Heave of the NEMOH cylinder (R = 5 m, draft 10 m): for long waves a small body
   follows the water, so its heave excitation is ``C33 - w^2 (rho V + A33) + i w B33``
   in exp(+i w t) (the damping term leads by 90 deg), whose phase is *positive*
   and tiny at low frequency; WAMIT's sphere file (exp(+i w t)) has exactly
   that sign (+0.58 deg at 0.4 rad/s). NEMOH's file has the same magnitude with
   the *opposite* sign: -0.00321 deg at 0.04 rad/s where the formula with NEMOH's
   own A33, B33 gives +0.00323 deg, -0.518 vs +0.528 deg at 0.4 rad/s. The heave
   force does not depend on the wave direction for an axisymmetric body, so this
   tells the time convention alone: NEMOH writes the phase of ``X`` in
   ``Re{X exp(-i w t)}``.
2. Surge: in exp(+i w t), for waves travelling toward +x, the Froude-Krylov surge
   force leads the elevation at the origin by +90 deg (WAMIT's sphere: +89.99981
   deg at 0.02 rad/s). NEMOH gives -90.0 deg at beta = 0; conjugated, +90 deg:
   NEMOH's beta = 0 is waves travelling toward +x, like vlfs's heading.

So NEMOH uses exp(-i w t) (as Capytaine) with the heading of vlfs, and the reader
converts ``X_vlfs = |F| exp(-i angle)`` (the complex conjugate). A and B need no
conversion.

``Nemoh.cal`` gives rho, g, the depth (0 = deep water), the bodies, their DOFs
(the six rigid-body modes are required, in order) and rotation centres (the
database's reference points) and the headings; KH.dat (``KH_<k>.dat`` for
several bodies) the hydrostatic stiffness. NEMOH's mesher is understood to add the
weight term ``-rho V g z_G`` for the z_G it was given (``Hydrostatics.dat`` reports
it as ZG); the cylinder has ZG = 0, and its C44 = -3.377e7 N m is
``rho g (I_wp + V z_B)`` = -3.368e7 N m to mesh accuracy, so the file cannot tell.
By default ``gravity_in_stiffness`` is therefore read from ``Hydrostatics.dat``:
true when its ZG is not zero (the weight term is in KH.dat), false when it is
(no weight term, so vlfs adds the modules' own); the caller may say otherwise.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from .database import HydroDB
from .wamit import _float, _int

__all__ = ["read_nemoh", "read_nemoh_irf"]

_INTS = re.compile(r"\d+")
_BETA = re.compile(r"beta\s*=\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)", re.IGNORECASE)
#: The six DOFs of a body in ``Nemoh.cal``: type (1 translation, 2 rotation) and axis.
_RIGID_DOFS = (
    (1, (1, 0, 0)),
    (1, (0, 1, 0)),
    (1, (0, 0, 1)),
    (2, (1, 0, 0)),
    (2, (0, 1, 0)),
    (2, (0, 0, 1)),
)


# --- Tecplot ASCII -------------------------------------------------------------------


@dataclass
class _Zone:
    """One zone of a Tecplot file.

    Attributes
    ----------
    title : str
        The zone's ``T = "..."``.
    lineno : int
        Line number of its ``ZONE`` line.
    count : int or None
        The rows it announces (``I = ...``), if it does.
    rows : list of list of float
        Its numbers, one list per row.
    lines : list of int
        The line number of each row.
    """

    title: str
    lineno: int
    count: int | None
    rows: list[list[float]] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)


def _read_tec(path: Path) -> tuple[list[str], list[_Zone]]:
    """Variable names and zones of a Tecplot ASCII (POINT) file, every number checked.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    names : list of str
        The ``VARIABLES``.
    zones : list of _Zone

    Raises
    ------
    InputError
        Naming the file and line: missing file, data before the first zone, a
        row of another width, a number that is not one, a zone with fewer or more
        rows than it announces, or none.
    """
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    names: list[str] = []
    zones: list[_Zone] = []
    width: int | None = None
    for lineno, line in enumerate(
        path.read_text(encoding="utf-8", errors="replace").splitlines(), 1
    ):
        text = line.strip()
        if not text:
            continue
        where = f"{path}, line {lineno}"
        upper = text.upper()
        if upper.startswith("VARIABLES") or (text.startswith('"') and not zones):
            names.extend(re.findall(r'"([^"]*)"', text))
            continue
        if upper.startswith("ZONE"):
            title = re.search(r't\s*=\s*"([^"]*)"', text, re.IGNORECASE)
            count = re.search(r"\bI\s*=\s*(\d+)", text, re.IGNORECASE)
            zones.append(
                _Zone(
                    title.group(1) if title else "", lineno, int(count.group(1)) if count else None
                )
            )
            continue
        if not zones:
            raise InputError(f"{where}: data before the first ZONE line: {text[:60]!r}")
        tokens = text.split()
        if width is None:
            width = len(names) or len(tokens)
        if len(tokens) != width:
            raise InputError(
                f"{where}: expected {width} numbers ({len(names)} variables), got {len(tokens)} "
                "(line truncated?)"
            )
        zone = zones[-1]
        zone.rows.append([_float(t, where, f"column {k + 1}") for k, t in enumerate(tokens)])
        zone.lines.append(lineno)
    if not zones:
        raise InputError(f"{path}: no ZONE found (not a Tecplot file?)")
    for zone in zones:
        if zone.count is not None and len(zone.rows) != zone.count:
            raise InputError(
                f"{path}, line {zone.lineno}: zone {zone.title!r} announces I = {zone.count} rows, "
                f"has {len(zone.rows)} (file truncated?)"
            )
        if not zone.rows:
            raise InputError(f"{path}, line {zone.lineno}: zone {zone.title!r} has no rows")
    return names, zones


def _dof_of(label: str, where: str) -> int:
    """The 0-based DOF a label names.

    Parameters
    ----------
    label : str
        Holding "body dof" (two integers, 1-based) or a global DOF (one integer).
    where : str
        The file and line, for messages.

    Returns
    -------
    int

    Raises
    ------
    InputError
        When the label holds no such numbers.
    """
    numbers = [int(v) for v in _INTS.findall(label)]
    if len(numbers) >= 2:
        body, mode = numbers[-2], numbers[-1]
        if body < 1 or not 1 <= mode <= 6:
            raise InputError(f"{where}: cannot read body and DOF from {label!r}")
        return 6 * (body - 1) + mode - 1
    if len(numbers) == 1 and numbers[0] >= 1:
        return numbers[0] - 1
    raise InputError(f"{where}: cannot read a DOF number from {label!r}")


def _pair_columns(path: Path, names: list[str], n_expected: int | None = None) -> list[int]:
    """The DOF of each column pair after the first column, from the variable names.

    Parameters
    ----------
    path : pathlib.Path
        The file, for messages.
    names : list of str
        Its variables.
    n_expected : int, optional
        The number of DOFs to assume when the file has no variable names.

    Returns
    -------
    list of int
        0-based DOFs, one per column pair.

    Raises
    ------
    InputError
        When the columns do not come in pairs, or do not name DOFs 1..n once each.
    """
    labels = names[1:]
    if len(labels) % 2:
        raise InputError(f"{path}: {len(labels)} variables after the first; expected pairs")
    if not labels:
        if n_expected is None:
            raise InputError(f"{path}: no VARIABLES line")
        return list(range(n_expected))
    dofs = [_dof_of(labels[2 * k], str(path)) for k in range(len(labels) // 2)]
    if sorted(dofs) != list(range(len(dofs))):
        raise InputError(
            f"{path}: the variables name DOFs {[d + 1 for d in dofs]}; expected 1..{len(dofs)}"
        )
    return dofs


def _zone_matrix(
    path: Path, names: list[str], zones: list[_Zone], what: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two matrices from a file with one zone per DOF ``j`` and a column pair per DOF ``k``.

    Parameters
    ----------
    path : pathlib.Path
        The file, for messages.
    names : list of str
        Its variables.
    zones : list of _Zone
        Its zones, one per (radiating) DOF ``j``.
    what : str
        What the column pairs hold, for messages.

    Returns
    -------
    x : numpy.ndarray
        (n_x,): the first column (the same in every zone).
    first, second : numpy.ndarray
        (n_x, n, n): the pairs' first and second columns, ``[:, k, j]``.

    Raises
    ------
    InputError
        When the zones and the column pairs do not match, a zone repeats a DOF,
        or the zones' first columns differ.
    """
    n = len(zones)
    dofs = _pair_columns(path, names, n)
    if len(dofs) != n:
        raise InputError(
            f"{path}: {n} zones (one per radiating DOF) but {len(dofs)} {what} column pairs"
        )
    x = np.array([r[0] for r in zones[0].rows])
    first = np.zeros((x.size, n, n))
    second = np.zeros((x.size, n, n))
    seen = set()
    for zone in zones:
        j = _dof_of(zone.title, f"{path}, line {zone.lineno}")
        if j >= n or j in seen:
            raise InputError(
                f"{path}, line {zone.lineno}: zone {zone.title!r} repeats or exceeds DOF {n}"
            )
        seen.add(j)
        rows = np.array(zone.rows)
        if rows.shape[0] != x.size or not np.array_equal(rows[:, 0], x):
            raise InputError(
                f"{path}, line {zone.lineno}: zone {zone.title!r} has other abscissae than "
                "the first zone"
            )
        for col, k in enumerate(dofs):
            first[:, k, j] = rows[:, 1 + 2 * col]
            second[:, k, j] = rows[:, 2 + 2 * col]
    return x, first, second


# --- Nemoh.cal -----------------------------------------------------------------------------


@dataclass
class _NemohCal:
    """What vlfs takes from ``Nemoh.cal``.

    Attributes
    ----------
    path : pathlib.Path
        The file.
    rho : float
        kg/m^3.
    g : float
        m/s^2.
    depth : float
        m; ``inf`` for deep water (NEMOH's 0).
    n_bodies : int
    mesh_names : list of str
        Each body's mesh file, as written.
    reference_points : numpy.ndarray
        (n_bodies, 3), m: each body's rotation centre.
    headings : numpy.ndarray or None
        The wave directions, deg, if given.
    """

    path: Path
    rho: float
    g: float
    depth: float
    n_bodies: int
    mesh_names: list[str]
    reference_points: np.ndarray
    headings: np.ndarray | None


class _CalLines:
    """The significant lines of ``Nemoh.cal``, read one after the other.

    Comments (after ``!``), blank lines and ``---`` section lines are skipped.

    Parameters
    ----------
    path : pathlib.Path
        ``Nemoh.cal``.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        self.position = 0

    def next(self, what: str) -> tuple[int, list[str]]:
        """The next significant line.

        Parameters
        ----------
        what : str
            What it should hold, for messages.

        Returns
        -------
        lineno : int
        tokens : list of str
            Its words before any ``!``.

        Raises
        ------
        InputError
            When the file ends first.
        """
        while self.position < len(self.lines):
            self.position += 1
            line = self.lines[self.position - 1]
            tokens = line.split("!")[0].split()
            if line.lstrip().startswith("---") or not tokens:
                continue
            return self.position, tokens
        raise InputError(f"{self.path}: file ends before {what}")

    def number(self, what: str) -> tuple[float, int, list[str]]:
        """The first word of the next significant line, as a float.

        Parameters
        ----------
        what : str
            What it should hold, for messages.

        Returns
        -------
        value : float
        lineno : int
        tokens : list of str

        Raises
        ------
        InputError
            When the file ends first or the word is not a finite number.
        """
        lineno, tokens = self.next(what)
        return _float(tokens[0], f"{self.path}, line {lineno}", what), lineno, tokens

    def integer(self, what: str) -> tuple[int, int, list[str]]:
        """The first word of the next significant line, as an integer.

        Parameters
        ----------
        what : str
            What it should hold, for messages.

        Returns
        -------
        value : int
        lineno : int
        tokens : list of str

        Raises
        ------
        InputError
            When the file ends first or the word is not an integer.
        """
        lineno, tokens = self.next(what)
        return _int(tokens[0], f"{self.path}, line {lineno}", what), lineno, tokens

    def skip(self, count: int) -> None:
        """Skips raw lines (a body's free-form additional lines).

        Parameters
        ----------
        count : int
            Number of lines, blank and comment lines included.
        """
        self.position += count


def _read_cal_body(lines: _CalLines, body: int) -> tuple[str, np.ndarray]:
    """One body's section of ``Nemoh.cal``.

    Parameters
    ----------
    lines : _CalLines
        Positioned at the body's mesh file line.
    body : int
        0-based, for messages.

    Returns
    -------
    mesh_name : str
    rotation_centre : numpy.ndarray
        (3,), m.

    Raises
    ------
    InputError
        When the body does not have the six rigid-body DOFs in vlfs's order, or
        its rotations are about different points.
    """
    label = f"body {body + 1}"
    path = lines.path
    _, tokens = lines.next(f"mesh file of {label}")
    mesh_name = tokens[0]
    lines.next(f"points and panels of {label}")
    n_dof, lineno, _ = lines.integer(f"number of DOFs of {label}")
    if n_dof != 6:
        raise InputError(
            f"{path}, line {lineno}: {label} has {n_dof} DOFs; vlfs needs the 6 "
            "rigid-body modes (surge, sway, heave, roll, pitch, yaw)"
        )
    centres = []
    for k in range(6):
        lineno, tokens = lines.next(f"DOF {k + 1} of {label}")
        where = f"{path}, line {lineno}"
        if len(tokens) < 7:
            raise InputError(f"{where}: expected 'type nx ny nz x y z', got {' '.join(tokens)!r}")
        kind = _int(tokens[0], where, "DOF type")
        axis = tuple(_float(t, where, "direction") for t in tokens[1:4])
        if (kind, axis) != _RIGID_DOFS[k]:
            raise InputError(
                f"{where}: DOF {k + 1} of {label} is type {kind} along {axis}; "
                f"vlfs needs type {_RIGID_DOFS[k][0]} along {_RIGID_DOFS[k][1]} (modes in the "
                "order surge, sway, heave, roll, pitch, yaw)"
            )
        centres.append([_float(t, where, "point") for t in tokens[4:7]])
    rotation = np.array(centres[3:])
    if np.ptp(rotation, axis=0).max() > 1e-9:
        raise InputError(f"{path}: {label} rotates about different points {rotation.tolist()}")
    n_force, _, _ = lines.integer(f"number of forces of {label}")
    for k in range(n_force):
        lines.next(f"force {k + 1} of {label}")
    n_more, _, _ = lines.integer(f"additional lines of {label}")
    lines.skip(n_more)
    return mesh_name, rotation[0]


def _read_nemoh_cal(path: Path) -> _NemohCal:
    """Reads ``Nemoh.cal``: environment, bodies and wave directions.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    _NemohCal

    Raises
    ------
    InputError
        Naming the file and line of the first value that cannot be read, or a
        body that vlfs cannot take (:func:`_read_cal_body`).
    """
    lines = _CalLines(path)
    rho = lines.number("RHO")[0]
    g = lines.number("G")[0]
    depth = lines.number("DEPTH")[0]
    lines.next("XEFF YEFF")
    n_bodies, _, _ = lines.integer("number of bodies")
    mesh_names: list[str] = []
    points = np.zeros((max(n_bodies, 0), 3))
    for body in range(n_bodies):
        mesh_name, points[body] = _read_cal_body(lines, body)
        mesh_names.append(mesh_name)
    headings = None
    lines.next("wave frequencies")
    lineno, tokens = lines.next("wave directions")
    where = f"{path}, line {lineno}"
    if len(tokens) >= 3:
        count = _int(tokens[0], where, "number of wave directions")
        lo, hi = (_float(t, where, "direction") for t in tokens[1:3])
        headings = np.linspace(lo, hi, count) if count > 1 else np.array([lo])
    return _NemohCal(
        path, rho, g, math.inf if depth == 0 else depth, n_bodies, mesh_names, points, headings
    )


# --- locating the files --------------------------------------------------------------------


def _case_folders(folder_or_results_dir: str | Path) -> tuple[Path, Path]:
    """The case folder and its results folder.

    Parameters
    ----------
    folder_or_results_dir : str or pathlib.Path
        The case folder, its ``results/`` folder, or a file in either.

    Returns
    -------
    case : pathlib.Path
    results : pathlib.Path
        The folder holding ``RadiationCoefficients.tec``.

    Raises
    ------
    InputError
        When there is no ``RadiationCoefficients.tec`` in it or its ``results/``.
    """
    path = Path(folder_or_results_dir)
    if path.is_file():
        path = path.parent
    if (path / "results" / "RadiationCoefficients.tec").is_file():
        return path, path / "results"
    if (path / "RadiationCoefficients.tec").is_file():
        case = path if (path / "Nemoh.cal").is_file() or path.name != "results" else path.parent
        return case, path
    raise InputError(
        f"{path}: no RadiationCoefficients.tec in it or in its results/ folder (not a NEMOH case?)"
    )


def _find(names: Sequence[str], folders: Sequence[Path]) -> Path | None:
    """The first file of ``names`` found, looking in ``folders`` in order.

    Parameters
    ----------
    names : sequence of str
        File names, in order of preference.
    folders : sequence of pathlib.Path
        Where to look, in order.

    Returns
    -------
    pathlib.Path or None
    """
    for folder in folders:
        for name in names:
            if (folder / name).is_file():
                return folder / name
    return None


def _agree(name: str, given: float | None, found: float | None, source: Path | None) -> float:
    """The value of a parameter, from ``Nemoh.cal`` or the caller, refusing a contradiction.

    Parameters
    ----------
    name : str
        The keyword (``"rho"``, ``"g"``, ``"water_depth"``).
    given : float or None
        The caller's value.
    found : float or None
        ``Nemoh.cal``'s value (None without one).
    source : pathlib.Path or None
        ``Nemoh.cal``, for messages.

    Returns
    -------
    float

    Raises
    ------
    InputError
        When neither gives it, or they differ (the results are dimensional).
    """
    if found is None:
        if given is None:
            raise InputError(f"no Nemoh.cal found: pass {name}=")
        return float(given)
    if given is not None and not math.isclose(float(given), found, rel_tol=1e-9):
        raise InputError(
            f"{name}={given!r} contradicts {source}'s {found!r}; the .tec results are dimensional "
            f"and were computed with {name} = {found!r}"
        )
    return found


# --- each results file ------------------------------------------------------------------------


class _Radiation(NamedTuple):
    """``RadiationCoefficients.tec``: frequencies (rad/s), A and B (n_w, n, n), in file order."""

    omega: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray


def _read_radiation(path: Path) -> _Radiation:
    """Reads ``RadiationCoefficients.tec``.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    _Radiation
        A in kg, kg m, kg m^2 and B in N s/m, N s, N m s, ``[:, k, j]`` the force
        on DOF k due to the motion of DOF j.

    Raises
    ------
    InputError
        When the file cannot be read or its DOFs are not 6 per body.
    """
    names, zones = _read_tec(path)
    omega, added, damping = _zone_matrix(path, names, zones, "A/B")
    if added.shape[1] % 6:
        raise InputError(f"{path}: {added.shape[1]} DOFs; vlfs needs 6 per body")
    return _Radiation(omega, added, damping)


def _read_excitation(
    path: Path, omega: np.ndarray, n: int, cal: _NemohCal | None, radiation_path: Path
) -> tuple[np.ndarray, np.ndarray]:
    """Reads ``ExcitationForce.tec``, converted to vlfs's ``exp(+i w t)``.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    omega : numpy.ndarray
        The radiation file's frequencies, rad/s (each zone must have them).
    n : int
        The number of DOFs.
    cal : _NemohCal or None
        For the headings when a zone title has none, and to check them.
    radiation_path : pathlib.Path
        For messages.

    Returns
    -------
    headings : numpy.ndarray
        (n_headings,), deg, in file order.
    excitation : numpy.ndarray
        (n_w, n_headings, n), complex, N/m and N m/m: the complex conjugate of
        NEMOH's ``|F| exp(i angle)``.

    Raises
    ------
    InputError
        When the file cannot be read, its DOFs or frequencies differ from the
        radiation file's, a zone has no heading, or the headings differ from
        ``Nemoh.cal``'s.
    """
    names, zones = _read_tec(path)
    dofs = _pair_columns(path, names, n)
    if len(dofs) != n:
        raise InputError(f"{path}: {len(dofs)} DOFs, {radiation_path} {n}")
    headings = []
    excitation = np.zeros((omega.size, len(zones), n), dtype=complex)
    for b, zone in enumerate(zones):
        found = _BETA.search(zone.title)
        if found:
            headings.append(float(found.group(1)))
        elif cal is not None and cal.headings is not None and len(cal.headings) == len(zones):
            headings.append(float(cal.headings[b]))
        else:
            raise InputError(
                f"{path}, line {zone.lineno}: no 'beta = <deg>' in zone title {zone.title!r}"
            )
        rows = np.array(zone.rows)
        if rows.shape[0] != omega.size or not np.allclose(rows[:, 0], omega, rtol=1e-6, atol=0):
            raise InputError(
                f"{path}, line {zone.lineno}: frequencies differ from {radiation_path}'s "
                f"({rows.shape[0]} vs {omega.size} rows)"
            )
        for col, k in enumerate(dofs):
            # NEMOH: Re{|F| exp(i angle) exp(-i w t)}; vlfs: the complex conjugate
            excitation[:, b, k] = rows[:, 1 + 2 * col] * np.exp(-1j * rows[:, 2 + 2 * col])
    directions = np.array(headings)
    if cal is not None and cal.headings is not None:
        if cal.headings.size != directions.size or not np.allclose(
            cal.headings, directions, atol=1e-3
        ):
            raise InputError(
                f"{path}: headings {directions.tolist()} deg differ from {cal.path}'s "
                f"{cal.headings.tolist()}"
            )
    return directions, excitation


def read_nemoh_irf(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reads NEMOH's ``IRF.tec``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file, a results folder or a case folder.

    Returns
    -------
    t : numpy.ndarray
        (n_t,), s.
    kernel : numpy.ndarray
        (n_t, n, n): ``K[:, k, j]``, the kernel of the force on DOF k due to the
        velocity of DOF j (N/m per s, ...), ``K(t) = (2/pi) int B(w) cos(w t) dw``
        over NEMOH's frequencies.
    added_mass_inf : numpy.ndarray
        (n, n): NEMOH's ``AddedMass`` column, kg, kg m, kg m^2.

    Raises
    ------
    InputError
        When there is no ``IRF.tec``, it cannot be read, or its ``AddedMass``
        columns change with t.
    """
    path = Path(path)
    if path.is_dir():
        found = _find(["IRF.tec"], [path / "results", path])
        if found is None:
            raise InputError(f"{path}: no IRF.tec in it or in its results/ folder")
        path = found
    names, zones = _read_tec(path)
    t, added, kernel = _zone_matrix(path, names, zones, "AddedMass/IRF")
    spread = np.abs(added - added[:1]).max()
    if spread > 1e-6 * max(np.abs(added).max(), 1e-300):
        raise InputError(
            f"{path}: the AddedMass columns change with t (by {spread:g}); expected constants"
        )
    return t, kernel, added[0].copy()


def _infinite_frequency_added_mass(
    results: Path, added: np.ndarray, allow_missing_inf: bool, radiation_path: Path
) -> tuple[np.ndarray, str]:
    """``added_mass_inf`` from ``IRF.tec``, or else the highest frequency's if allowed.

    Parameters
    ----------
    results : pathlib.Path
        The results folder.
    added : numpy.ndarray
        (n_w, n, n): A, frequencies increasing.
    allow_missing_inf : bool
        Whether to take ``added[-1]`` without ``IRF.tec``.
    radiation_path : pathlib.Path
        For messages.

    Returns
    -------
    added_mass_inf : numpy.ndarray
        (n, n), kg, kg m, kg m^2.
    origin : str
        ``"file"`` or ``"highest-frequency"``.

    Raises
    ------
    InputError
        Without ``IRF.tec`` unless ``allow_missing_inf``, or when its DOFs differ.
    """
    n = added.shape[1]
    irf_path = _find(["IRF.tec"], [results])
    if irf_path is not None:
        _, _, added_inf = read_nemoh_irf(irf_path)
        if added_inf.shape != (n, n):
            raise InputError(f"{irf_path}: {added_inf.shape[0]} DOFs, {radiation_path} {n}")
        return added_inf, "file"
    if allow_missing_inf:
        return added[-1].copy(), "highest-frequency"
    raise InputError(
        f"{results}: no IRF.tec, so no infinite-frequency added mass; run NEMOH with the IRF "
        "option, or pass allow_missing_inf=True to use the highest-frequency added mass"
    )


def _read_kh(path: Path) -> np.ndarray:
    """Reads a ``KH.dat``: one body's 6 x 6 hydrostatic stiffness.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    numpy.ndarray
        (6, 6): N/m, N, N m.

    Raises
    ------
    InputError
        When it is not 6 rows of 6 numbers.
    """
    rows = []
    for lineno, line in enumerate(
        path.read_text(encoding="utf-8", errors="replace").splitlines(), 1
    ):
        tokens = line.split()
        if not tokens:
            continue
        where = f"{path}, line {lineno}"
        if len(tokens) != 6:
            raise InputError(
                f"{where}: expected 6 numbers (a row of the 6 x 6 stiffness), got {len(tokens)}"
            )
        rows.append([_float(t, where, f"column {k + 1}") for k, t in enumerate(tokens)])
    if len(rows) != 6:
        raise InputError(f"{path}: expected 6 rows of the 6 x 6 stiffness, got {len(rows)}")
    return np.array(rows)


def _read_stiffness(case: Path, n_bodies: int) -> np.ndarray:
    """The hydrostatic stiffness of every body, from ``mesh/KH.dat`` or ``KH_<k>.dat``.

    One ``KH.dat`` for one body; ``KH_<k>.dat`` per body (numbered from 0 or from 1)
    for several. Without them the stiffness is zero, with a warning.

    Parameters
    ----------
    case : pathlib.Path
        The case folder (the files are looked for in ``mesh/`` and then in it).
    n_bodies : int
        Number of bodies.

    Returns
    -------
    numpy.ndarray
        (6 n_bodies, 6 n_bodies), block diagonal: N/m, N, N m.

    Raises
    ------
    InputError
        When a file is not 6 rows of 6 numbers.
    """
    n = 6 * n_bodies
    stiffness = np.zeros((n, n))
    mesh = [case / "mesh", case]
    single = _find(["KH.dat"], mesh) if n_bodies == 1 else None
    if single is not None:
        return _read_kh(single)
    for start in (0, 1):
        found = [_find([f"KH_{k + start}.dat"], mesh) for k in range(n_bodies)]
        paths = [p for p in found if p is not None]
        if len(paths) == n_bodies:
            for k, p in enumerate(paths):
                stiffness[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = _read_kh(p)
            return stiffness
    warnings.warn(
        f"{case}: no mesh/KH.dat; the hydrostatic stiffness is set to zero",
        stacklevel=3,
    )
    return stiffness


def _weight_in_kh(path: Path | None) -> bool:
    """Whether NEMOH's ``KH.dat`` holds a weight term: ZG != 0 in ``Hydrostatics.dat``.

    Parameters
    ----------
    path : pathlib.Path or None
        ``Hydrostatics.dat``, if there is one.

    Returns
    -------
    bool
        False without the file or a ZG line.

    Raises
    ------
    InputError
        When its ZG line cannot be read.
    """
    if path is None:
        return False
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if "ZG" in line:
            try:
                return float(line.split("ZG")[1].split("=")[1].split()[0]) != 0.0
            except (IndexError, ValueError):
                raise InputError(f"{path}:{number}: cannot read ZG from {line.strip()!r}") from None
    return False


def _body_names(cal: _NemohCal | None, n_bodies: int) -> list[str]:
    """The bodies' names: their mesh files' stems if distinct, else ``body1``, ``body2``...

    Parameters
    ----------
    cal : _NemohCal or None
        ``Nemoh.cal`` (None without one).
    n_bodies : int
        Number of bodies.

    Returns
    -------
    list of str
    """
    stems = [Path(m.replace("\\", "/")).stem for m in cal.mesh_names] if cal else []
    return stems if len(set(stems)) == n_bodies else [f"body{k + 1}" for k in range(n_bodies)]


# --- the case -------------------------------------------------------------------------------


def read_nemoh(
    folder_or_results_dir: str | Path,
    *,
    rho: float | None = None,
    g: float | None = None,
    water_depth: float | None = None,
    body_names: Sequence[str] | None = None,
    gravity_in_stiffness: bool | None = None,
    allow_missing_inf: bool = False,
) -> HydroDB:
    """Reads a NEMOH case (or its ``results/`` folder) into a :class:`HydroDB`.

    The excitation is converted from NEMOH's ``exp(-i w t)`` to vlfs's
    ``exp(+i w t)`` (the module's docstring says how this was established);
    frequencies and headings are sorted.

    Parameters
    ----------
    folder_or_results_dir : str or pathlib.Path
        The case folder (with ``Nemoh.cal``, ``results/`` and ``mesh/``), its
        ``results/`` folder, or a file in either.
    rho, g, water_depth : float, optional
        Water density (kg/m^3), gravity (m/s^2) and depth (m; 0 or ``inf``: deep
        water). They come from ``Nemoh.cal``;
        pass them only without one (given and different from ``Nemoh.cal``'s,
        they are refused: the results are dimensional).
    body_names : sequence of str, optional
        The bodies' names (default: their mesh files' stems).
    gravity_in_stiffness : bool, optional
        Whether ``KH.dat`` holds the weight terms (default: when
        ``Hydrostatics.dat`` gives a ZG other than 0).
    allow_missing_inf : bool, optional
        Without ``IRF.tec``, take the highest frequency's added mass as
        ``added_mass_inf`` (attribute ``added_mass_inf_origin =
        "highest-frequency"``) instead of refusing the case.

    Returns
    -------
    HydroDB
        ``added_mass_inf`` is NEMOH's ``AddedMass`` of ``IRF.tec``. Without
        ``mesh/KH.dat`` the stiffness is zero, with a warning.

    Raises
    ------
    InputError
        When a file is missing or cannot be read (naming it and the line), the
        files disagree with each other, or a parameter contradicts ``Nemoh.cal``.
    """
    case, results = _case_folders(folder_or_results_dir)
    cal_path = _find(["Nemoh.cal", "nemoh.cal"], [case])
    cal = _read_nemoh_cal(cal_path) if cal_path is not None else None
    rho = _agree("rho", rho, cal.rho if cal else None, cal_path)
    g = _agree("g", g, cal.g if cal else None, cal_path)
    if water_depth is not None and water_depth == 0:
        water_depth = math.inf
    depth = _agree("water_depth", water_depth, cal.depth if cal else None, cal_path)

    radiation_path = results / "RadiationCoefficients.tec"
    omega, added, damping = _read_radiation(radiation_path)
    n = added.shape[1]
    n_bodies = n // 6
    if cal is not None and cal.n_bodies != n_bodies:
        raise InputError(
            f"{cal_path} has {cal.n_bodies} bodies, {radiation_path} {n_bodies} (6 DOFs each)"
        )
    headings, excitation = _read_excitation(
        results / "ExcitationForce.tec", omega, n, cal, radiation_path
    )

    order = np.argsort(omega)
    if np.any(np.diff(omega[order]) <= 0):
        raise InputError(f"{radiation_path}: repeated frequency in {omega.tolist()}")
    omega, added, damping, excitation = (
        omega[order],
        added[order],
        damping[order],
        excitation[order],
    )
    heading_order = np.argsort(headings, kind="stable")
    headings, excitation = headings[heading_order], excitation[:, heading_order]

    added_inf, origin = _infinite_frequency_added_mass(
        results, added, allow_missing_inf, radiation_path
    )
    stiffness = _read_stiffness(case, n_bodies)
    if gravity_in_stiffness is None:
        hydrostatics_path = _find(["Hydrostatics.dat"], [case / "mesh", case])
        gravity_in_stiffness = _weight_in_kh(hydrostatics_path)
    return HydroDB.from_arrays(
        omega=omega,
        added_mass=added,
        damping=damping,
        added_mass_inf=added_inf,
        hydrostatic_stiffness=stiffness,
        excitation=excitation,
        headings=headings,
        rho=rho,
        g=g,
        water_depth=depth,
        body_names=list(body_names) if body_names is not None else _body_names(cal, n_bodies),
        reference_points=cal.reference_points if cal else None,
        gravity_in_stiffness=gravity_in_stiffness,
        source=f"NEMOH {case}",
        added_mass_inf_origin=origin,
    )
