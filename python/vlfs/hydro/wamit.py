"""WAMIT numeric output (``.1``, ``.3``, ``.hst``) to and from :class:`HydroDB`.

File layouts (one record a line, whitespace separated, an optional header line
first; a header is recognised by a first token without a digit):

- ``.1``  ``PER  I  J  Abar  Bbar``: added mass and radiation damping;
- ``.3``  ``PER  BETA  I  Mod  Pha  Re  Im``: total excitation (diffraction plus
  Froude-Krylov) per unit wave amplitude, ``Pha`` in degrees;
- ``.hst`` ``I  J  Cbar``: hydrostatic (and, if WAMIT was given the mass,
  gravitational) restoring.

``I`` and ``J`` are WAMIT mode numbers from 1: mode ``I`` is vlfs DOF ``I - 1``,
i.e. mode ``(I - 1) % 6`` of body ``(I - 1) // 6``; the number of bodies is the
largest mode number over the three files divided by 6 (rounded up), or
``len(body_names)``.

Special periods in ``.1``: ``PER = -1`` is infinite period, omega = 0
(-> ``added_mass_zero``); ``PER = 0`` is zero period, omega = infinity
(-> ``added_mass_inf``). Both rows carry ``Abar`` only. With
``first_column="frequency"`` the first column is omega in rad/s and the same two
markers are kept with the same meaning (-1: omega = 0, 0: omega = infinity), as
WAMIT writes them; beware that some WAMIT-format writers (HAMS) swap them in
frequency mode.

Missing entries: WAMIT lists only the ``(I, J)`` pairs that are not zero by
symmetry (VolturnUS-S lists 18 of 36). A pair left out is zero, but the set of
pairs must be the same at every regular period (WAMIT's omissions do not depend
on frequency), so a file cut short is an error, not a block of zeros. In
``.3`` every period and heading must list every mode ``1..6 * n_bodies``.
Left-out ``.hst`` pairs are zero.

Non-dimensionalisation (``L = ULEN``, per mode type, translation or rotation)::

    A_ij = rho L^k Abar_ij,       B_ij = rho omega L^k Bbar_ij,
           k = 3 + r_i + r_j  (3 translation-translation, 4 mixed, 5 rotation-rotation)
    C_ij = rho g L^k' Cbar_ij,    k' = 2 + r_i + r_j  (C33: m^2, C44: m^4)
    X_i  = rho g L^m Xbar_i,      m = 2 + r_i   (2 forces, 3 moments)

with ``r_i = 1`` for a rotational mode. Note for ``.hst``: the exponent is one
less than the added mass's (WAMIT manual, hydrostatic coefficients); with ULEN = 1
the two agree numerically.

Phase and heading: WAMIT's ``Re{X exp(+i omega t)}``, phase relative to the
incident elevation at the origin, ``BETA`` = direction of propagation from +x,
which is vlfs's convention (:mod:`vlfs.hydro.database`): no conversion.

WAMIT's ``.1/.3/.hst`` hold neither the body positions (XBODY) nor the water
depth: pass ``reference_points`` and ``water_depth``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .database import HydroDB

__all__ = ["read_wamit", "read_wamit_1", "read_wamit_3", "read_wamit_hst", "write_wamit"]

_NUMBER = re.compile(r"^[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+|[+-]\d{3})?$")
_INTEGER = re.compile(r"^[+-]?\d+$")
_FIRST_COLUMNS = ("period", "frequency")
_MOD_PHASE_RTOL = 1e-3
_MATCH_RTOL = 1e-5


# --- low-level parsing -------------------------------------------------------------


def _float(token: str, where: str, what: str) -> float:
    """A finite float from a Fortran-style token (E or D exponent, or ``1.0-100``)."""
    if not _NUMBER.match(token):
        raise InputError(f"{where}: {what} {token!r} is not a finite number")
    t = token.replace("D", "E").replace("d", "e")
    if "e" not in t.lower() and ("+" in t[1:] or "-" in t[1:]):
        cut = max(t.rfind("+"), t.rfind("-"))
        t = t[:cut] + "E" + t[cut:]
    value = float(t)
    if not math.isfinite(value):
        raise InputError(f"{where}: {what} {token!r} is not a finite number")
    return value


def _int(token: str, where: str, what: str) -> int:
    if not _INTEGER.match(token):
        raise InputError(f"{where}: {what} {token!r} is not an integer")
    return int(token)


def _data_lines(path: Path):
    """``(line number, tokens)`` of the non-blank lines, without an optional header line."""
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a text file ({exc})") from None
    first = True
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens:
            continue
        if first:
            first = False
            if not any(c.isdigit() for c in tokens[0]):
                continue  # header line
        yield lineno, tokens
    if first:
        raise InputError(f"{path}: file holds no data")


def _first_column_to_omega(value: float, first_column: str, where: str) -> float:
    if value <= 0:
        raise InputError(
            f"{where}: {first_column} {value!r} must be > 0, or -1 (omega = 0) or 0 "
            "(omega = infinity)"
        )
    return 2.0 * math.pi / value if first_column == "period" else value


def _describe(omega: float, first_column: str) -> str:
    if first_column == "period":
        return f"PER = {2.0 * math.pi / omega:.7g} s (omega = {omega:.7g} rad/s)"
    return f"omega = {omega:.7g} rad/s"


def _check_first_column(first_column: str) -> None:
    if first_column not in _FIRST_COLUMNS:
        raise InputError(f"first_column must be one of {_FIRST_COLUMNS}, got {first_column!r}")


def _match_index(reference: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Index into sorted ``reference`` of each of ``values`` within ``_MATCH_RTOL``, else -1."""
    pos = np.clip(np.searchsorted(reference, values), 1, max(reference.size - 1, 1))
    out = np.full(values.shape, -1, dtype=int)
    for k, v in enumerate(values):
        for p in (pos[k] - 1, pos[k]):
            if 0 <= p < reference.size and abs(reference[p] - v) <= _MATCH_RTOL * abs(v):
                out[k] = p
                break
    return out


# --- the three files, non-dimensional ---------------------------------------------


@dataclass
class Wamit1:
    """Contents of a ``.1`` file, still non-dimensional, sparse.

    ``omega`` is sorted ascending; ``pairs`` is the set of 0-based ``(i, j)`` listed at
    the regular periods; ``abar``/``bbar`` hold the values per frequency, keyed by
    pair; ``zero``/``inf`` the ``PER = -1`` and ``PER = 0`` rows (or ``None``).
    """

    path: Path
    omega: np.ndarray
    pairs: list[tuple[int, int]]
    abar: np.ndarray  # (n_omega, n_pairs)
    bbar: np.ndarray  # (n_omega, n_pairs)
    zero: dict[tuple[int, int], float] | None
    inf: dict[tuple[int, int], float] | None
    max_mode: int


def _parse_1(path: Path, first_column: str) -> Wamit1:
    _check_first_column(first_column)
    special: dict[float, dict[tuple[int, int], float]] = {}
    special_lines: dict[tuple[float, int, int], int] = {}
    regular: dict[float, dict[tuple[int, int], tuple[float, float, int]]] = {}
    max_mode = 0
    for lineno, tokens in _data_lines(path):
        where = f"{path}, line {lineno}"
        if len(tokens) not in (4, 5):
            raise InputError(
                f"{where}: expected 5 columns 'PER I J Abar Bbar' (4 at PER = -1 or 0), "
                f"got {len(tokens)}: {' '.join(tokens)!r}"
            )
        first = _float(tokens[0], where, "PER" if first_column == "period" else "omega")
        i = _int(tokens[1], where, "mode I")
        j = _int(tokens[2], where, "mode J")
        if i < 1 or j < 1:
            raise InputError(f"{where}: mode numbers start at 1, got I = {i}, J = {j}")
        max_mode = max(max_mode, i, j)
        a = _float(tokens[3], where, "Abar")
        if first in (-1.0, 0.0):
            if len(tokens) == 5:
                _float(tokens[4], where, "Bbar")
            key = (first, i, j)
            if key in special_lines:
                raise InputError(
                    f"{where}: mode pair ({i}, {j}) at {tokens[0]} already given on line "
                    f"{special_lines[key]}"
                )
            special_lines[key] = lineno
            special.setdefault(first, {})[(i - 1, j - 1)] = a
            continue
        if len(tokens) != 5:
            raise InputError(
                f"{where}: expected 5 columns 'PER I J Abar Bbar', got 4 (line truncated?): "
                f"{' '.join(tokens)!r}"
            )
        b = _float(tokens[4], where, "Bbar")
        omega = _first_column_to_omega(first, first_column, where)
        row = regular.setdefault(omega, {})
        if (i - 1, j - 1) in row:
            raise InputError(
                f"{where}: mode pair ({i}, {j}) at {_describe(omega, first_column)} already given "
                f"on line {row[(i - 1, j - 1)][2]}"
            )
        row[(i - 1, j - 1)] = (a, b, lineno)
    if not regular:
        raise InputError(f"{path}: no added mass at a finite, non-zero frequency")
    omegas = np.array(sorted(regular))
    pairs = sorted(set().union(*(set(r) for r in regular.values())))
    for omega in omegas:
        row = regular[omega]
        if len(row) != len(pairs):
            missing = next(p for p in pairs if p not in row)
            last = max(v[2] for v in row.values())
            raise InputError(
                f"{path}: mode pair ({missing[0] + 1}, {missing[1] + 1}) is missing at "
                f"{_describe(omega, first_column)} (block ending on line {last}) but listed at "
                "other frequencies; WAMIT leaves out the same pairs at every period, so the "
                "file is incomplete"
            )
    abar = np.array([[regular[w][p][0] for p in pairs] for w in omegas])
    bbar = np.array([[regular[w][p][1] for p in pairs] for w in omegas])
    return Wamit1(path, omegas, pairs, abar, bbar, special.get(-1.0), special.get(0.0), max_mode)


@dataclass
class Wamit3:
    """Contents of a ``.3`` file, non-dimensional: ``xbar`` (n_omega, n_heading, max_mode)."""

    path: Path
    omega: np.ndarray
    headings: np.ndarray
    xbar: np.ndarray
    max_mode: int


def _parse_3(path: Path, first_column: str, n_dof: int | None = None) -> Wamit3:
    _check_first_column(first_column)
    records: dict[tuple[float, float, int], tuple[complex, int]] = {}
    max_mode = 0
    for lineno, tokens in _data_lines(path):
        where = f"{path}, line {lineno}"
        if len(tokens) != 7:
            raise InputError(
                f"{where}: expected 7 columns 'PER BETA I Mod Pha Re Im', got {len(tokens)}: "
                f"{' '.join(tokens)!r}"
            )
        first = _float(tokens[0], where, "PER" if first_column == "period" else "omega")
        beta = _float(tokens[1], where, "BETA")
        i = _int(tokens[2], where, "mode I")
        if i < 1:
            raise InputError(f"{where}: mode numbers start at 1, got I = {i}")
        mod, pha, re_, im = (
            _float(t, where, name)
            for t, name in zip(tokens[3:], ("Mod", "Pha", "Re", "Im"), strict=True)
        )
        value = complex(re_, im)
        polar = mod * complex(math.cos(math.radians(pha)), math.sin(math.radians(pha)))
        if abs(polar - value) > _MOD_PHASE_RTOL * max(abs(mod), abs(value)):
            raise InputError(
                f"{where}: Mod/Pha ({mod:g}, {pha:g} deg) and Re/Im ({re_:g}, {im:g}) disagree "
                "(garbled number?)"
            )
        if first in (-1.0, 0.0):
            continue  # omega = 0 or infinity: no excitation in the database
        omega = _first_column_to_omega(first, first_column, where)
        key = (omega, beta, i)
        if key in records:
            raise InputError(
                f"{where}: mode {i} at {_describe(omega, first_column)}, BETA = {beta:g} deg "
                f"already given on line {records[key][1]}"
            )
        records[key] = (value, lineno)
        max_mode = max(max_mode, i)
    if not records:
        raise InputError(f"{path}: no excitation at a finite, non-zero frequency")
    omegas = np.array(sorted({k[0] for k in records}))
    headings = np.array(sorted({k[1] for k in records}))
    n = max(max_mode, n_dof or 0)
    xbar = np.zeros((omegas.size, headings.size, n), dtype=complex)
    seen = np.zeros(xbar.shape, dtype=bool)
    w_index = {w: k for k, w in enumerate(omegas)}
    b_index = {b: k for k, b in enumerate(headings)}
    for (omega, beta, i), (value, _) in records.items():
        xbar[w_index[omega], b_index[beta], i - 1] = value
        seen[w_index[omega], b_index[beta], i - 1] = True
    if not seen.all():
        kw, kb, ki = (int(v) for v in np.argwhere(~seen)[0])
        raise InputError(
            f"{path}: no row for {_describe(omegas[kw], first_column)}, "
            f"BETA = {headings[kb]:g} deg, "
            f"mode I = {ki + 1}; every period and heading must list modes 1..{n} "
            f"({int(seen.sum())} of {seen.size} combinations present)"
        )
    return Wamit3(path, omegas, headings, xbar, n)


def _parse_hst(path: Path) -> tuple[dict[tuple[int, int], float], int]:
    values: dict[tuple[int, int], float] = {}
    lines: dict[tuple[int, int], int] = {}
    max_mode = 0
    for lineno, tokens in _data_lines(path):
        where = f"{path}, line {lineno}"
        if len(tokens) != 3:
            raise InputError(
                f"{where}: expected 3 columns 'I J Cbar', got {len(tokens)}: {' '.join(tokens)!r}"
            )
        i = _int(tokens[0], where, "mode I")
        j = _int(tokens[1], where, "mode J")
        if i < 1 or j < 1:
            raise InputError(f"{where}: mode numbers start at 1, got I = {i}, J = {j}")
        c = _float(tokens[2], where, "Cbar")
        if (i, j) in lines:
            raise InputError(f"{where}: mode pair ({i}, {j}) already given on line {lines[(i, j)]}")
        lines[(i, j)] = lineno
        values[(i - 1, j - 1)] = c
        max_mode = max(max_mode, i, j)
    return values, max_mode


# --- dimensional values ----------------------------------------------------------------


def _rotational(n: int) -> np.ndarray:
    return (np.arange(n) % 6 >= 3).astype(int)


def _exponents(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ULEN exponents of (A and B, C, X) for ``n`` DOFs."""
    r = _rotational(n)
    k_ab = 3 + r[:, None] + r[None, :]
    return k_ab, k_ab - 1, 2 + r


def _n_dof(max_mode: int, body_names: Sequence[str] | None, where: str) -> int:
    if body_names is None:
        return 6 * max(1, math.ceil(max_mode / 6))
    n = 6 * len(body_names)
    if max_mode > n:
        raise InputError(
            f"{where}: mode {max_mode} found but {len(body_names)} bodies given "
            f"(body_names = {list(body_names)}), i.e. modes 1..{n}; generalised modes are "
            "not supported"
        )
    return n


def _check_scales(rho: float, g: float, ulen: float) -> None:
    for name, value in (("rho", rho), ("g", g), ("ulen", ulen)):
        if not (
            isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0
        ):
            raise InputError(f"{name} must be a positive finite number, got {value!r}")


def _dense(values: dict[tuple[int, int], float], n: int) -> np.ndarray:
    out = np.zeros((n, n))
    for (i, j), v in values.items():
        out[i, j] = v
    return out


def read_wamit_1(
    path: str | Path,
    *,
    rho: float = 1025.0,
    ulen: float = 1.0,
    first_column: str = "period",
    n_dof: int | None = None,
) -> dict[str, np.ndarray | None]:
    """Dimensional contents of a WAMIT ``.1`` file.

    Returns a dict with ``omega`` (rad/s, ascending), ``added_mass`` and ``damping``
    (n_omega, n, n), and ``added_mass_zero`` / ``added_mass_inf`` (n, n) from the
    ``PER = -1`` / ``PER = 0`` rows, or ``None`` where the file has no such rows.
    ``n`` is ``n_dof`` or 6 times the number of bodies the mode numbers imply.
    """
    _check_scales(rho, 1.0, ulen)
    parsed = _parse_1(Path(path), first_column)
    n = n_dof or _n_dof(parsed.max_mode, None, str(path))
    if parsed.max_mode > n:
        raise InputError(f"{path}: mode {parsed.max_mode} found but only {n} DOFs expected")
    return _dimensional_1(parsed, n, rho, ulen)


def _dimensional_1(parsed: Wamit1, n: int, rho: float, ulen: float) -> dict[str, np.ndarray | None]:
    scale = rho * float(ulen) ** _exponents(n)[0]
    added = np.zeros((parsed.omega.size, n, n))
    damping = np.zeros_like(added)
    for col, (i, j) in enumerate(parsed.pairs):
        added[:, i, j] = parsed.abar[:, col]
        damping[:, i, j] = parsed.bbar[:, col]
    added *= scale
    damping *= scale * parsed.omega[:, None, None]
    special = {
        name: None if values is None else _dense(values, n) * scale
        for name, values in (("added_mass_zero", parsed.zero), ("added_mass_inf", parsed.inf))
    }
    return {"omega": parsed.omega, "added_mass": added, "damping": damping, **special}


def read_wamit_3(
    path: str | Path,
    *,
    rho: float = 1025.0,
    g: float = 9.81,
    ulen: float = 1.0,
    first_column: str = "period",
    n_dof: int | None = None,
) -> dict[str, np.ndarray]:
    """Dimensional contents of a WAMIT ``.3`` file.

    Returns ``omega`` (ascending), ``headings`` (deg, ascending) and ``excitation``
    (n_omega, n_heading, n), complex, N/m and N m/m, exp(+i omega t).
    """
    _check_scales(rho, g, ulen)
    parsed = _parse_3(Path(path), first_column, n_dof)
    n = parsed.xbar.shape[2]
    if n % 6:
        n = 6 * math.ceil(n / 6)
        parsed = _parse_3(Path(path), first_column, n)  # reports the first missing mode
    m = _exponents(n)[2]
    return {
        "omega": parsed.omega,
        "headings": parsed.headings,
        "excitation": parsed.xbar * (rho * g * float(ulen) ** m),
    }


def read_wamit_hst(
    path: str | Path,
    *,
    rho: float = 1025.0,
    g: float = 9.81,
    ulen: float = 1.0,
    n_dof: int | None = None,
) -> np.ndarray:
    """Dimensional ``(n, n)`` restoring matrix of a WAMIT ``.hst`` file (N/m, N, N m)."""
    _check_scales(rho, g, ulen)
    values, max_mode = _parse_hst(Path(path))
    n = n_dof or _n_dof(max_mode, None, str(path))
    if max_mode > n:
        raise InputError(f"{path}: mode {max_mode} found but only {n} DOFs expected")
    return _dense(values, n) * (rho * g * float(ulen) ** _exponents(n)[1])


# --- the database --------------------------------------------------------------------------


def _stem(path_or_stem: str | Path) -> Path:
    path = Path(path_or_stem)
    if path.is_dir():
        found = sorted(path.glob("*.1"))
        if len(found) != 1:
            raise InputError(
                f"{path}: a folder must hold exactly one WAMIT .1 file to be read as a case, "
                f"found {[p.name for p in found]}; pass the file stem instead"
            )
        path = found[0]
    if path.suffix.lower() in (".1", ".3", ".hst"):
        path = path.with_suffix("")
    return path


def read_wamit(
    path_or_stem: str | Path,
    *,
    rho: float = 1025.0,
    g: float = 9.81,
    ulen: float = 1.0,
    water_depth: float = math.inf,
    first_column: str = "period",
    body_names: Sequence[str] | None = None,
    reference_points: np.ndarray | None = None,
    gravity_in_stiffness: bool = False,
    allow_missing_inf: bool = False,
) -> HydroDB:
    """Reads ``<stem>.1``, ``<stem>.3`` and ``<stem>.hst`` into a :class:`HydroDB`.

    ``path_or_stem`` is the stem (``case/sphere``), any of the three files, or a
    folder holding one ``.1`` file. ``rho``, ``g`` and ``ulen`` re-dimension the
    numbers (the files do not hold them); ``water_depth`` (m, ``inf`` for deep
    water), ``reference_points`` (n_bodies x 3, m; zeros by default) and
    ``gravity_in_stiffness`` (whether the ``.hst`` holds WAMIT's ``-m g z_G``
    terms, i.e. the run had the body mass) are recorded as given. Bodies are
    named ``body_names`` or ``body1``, ``body2``, ...

    ``added_mass_inf`` comes from the ``PER = 0`` rows. Without them the reader
    raises :class:`InputError`, unless ``allow_missing_inf=True``: then it holds
    the added mass at the highest frequency and the attribute
    ``added_mass_inf_origin`` is ``"highest-frequency"`` (``"file"`` otherwise),
    a marker for the caller to replace it with a fitted value.
    ``added_mass_zero`` comes from the ``PER = -1`` rows when present.

    Raises :class:`InputError` naming the file and line for truncated or garbled
    lines, non-finite numbers and duplicates, and naming the frequency, heading or
    mode for a period listed in one file but not the other, or a
    ``(PER, BETA, I)`` missing from ``.3``.
    """
    _check_scales(rho, g, ulen)
    _check_first_column(first_column)
    stem = _stem(path_or_stem)
    paths = {ext: Path(f"{stem}{ext}") for ext in (".1", ".3", ".hst")}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise InputError(f"WAMIT case {stem}: file(s) not found: {', '.join(missing)}")
    p1 = _parse_1(paths[".1"], first_column)
    p3 = _parse_3(paths[".3"], first_column)
    hst, hst_max = _parse_hst(paths[".hst"])
    n = _n_dof(max(p1.max_mode, p3.max_mode, hst_max), body_names, str(stem))
    if p3.xbar.shape[2] != n:
        p3 = _parse_3(paths[".3"], first_column, n)  # raises for the first missing mode
    n_bodies = n // 6
    names = (
        list(body_names) if body_names is not None else [f"body{k + 1}" for k in range(n_bodies)]
    )

    # frequencies: .1 and .3 must hold the same ones
    index = _match_index(p1.omega, p3.omega)
    if np.any(index < 0):
        w = p3.omega[int(np.argmax(index < 0))]
        raise InputError(
            f"{paths['.3']}: {_describe(w, first_column)} is not in {paths['.1']} "
            f"({p3.omega.size} frequencies in .3, {p1.omega.size} in .1)"
        )
    covered = np.zeros(p1.omega.size, dtype=bool)
    covered[index] = True
    if not covered.all():
        w = p1.omega[int(np.argmin(covered))]
        raise InputError(
            f"{paths['.1']}: {_describe(w, first_column)} has no excitation in {paths['.3']} "
            f"({p1.omega.size} frequencies in .1, {p3.omega.size} in .3)"
        )
    xbar = np.zeros((p1.omega.size, p3.headings.size, n), dtype=complex)
    xbar[index] = p3.xbar

    _, k_c, m_x = _exponents(n)
    d1 = _dimensional_1(p1, n, rho, ulen)
    added, damping = d1["added_mass"], d1["damping"]
    assert added is not None and damping is not None  # every .1 file has them
    stiffness = _dense(hst, n) * (rho * g * float(ulen) ** k_c)
    excitation = xbar * (rho * g * float(ulen) ** m_x)
    if d1["added_mass_inf"] is not None:
        added_inf, origin = d1["added_mass_inf"], "file"
    elif allow_missing_inf:
        added_inf, origin = added[-1].copy(), "highest-frequency"
    else:
        raise InputError(
            f"{paths['.1']}: no infinite-frequency added mass (rows with "
            f"{'PER' if first_column == 'period' else 'omega'} = 0); rerun WAMIT with it, or pass "
            "allow_missing_inf=True to use the highest-frequency added mass "
            "(attribute added_mass_inf_origin = 'highest-frequency')"
        )
    if reference_points is not None:
        reference_points = np.asarray(reference_points, dtype=float)
        if reference_points.shape != (n_bodies, 3):
            raise InputError(
                f"reference_points must have shape ({n_bodies}, 3) for {n_bodies} bodies, "
                f"got {reference_points.shape}"
            )
    if not (water_depth > 0):
        raise InputError(f"water_depth must be > 0 (inf for deep water), got {water_depth!r}")
    return HydroDB.from_arrays(
        omega=p1.omega,
        added_mass=added,
        damping=damping,
        added_mass_inf=added_inf,
        hydrostatic_stiffness=stiffness,
        excitation=excitation,
        headings=p3.headings,
        rho=rho,
        g=g,
        water_depth=water_depth,
        body_names=names,
        reference_points=reference_points,
        gravity_in_stiffness=gravity_in_stiffness,
        source=f"WAMIT {stem}",
        added_mass_zero=d1["added_mass_zero"],
        added_mass_inf_origin=origin,
    )


# --- writing ------------------------------------------------------------------------------

_E = "{:16.8E}"  # 9 significant digits


def write_wamit(db: HydroDB, stem: str | Path, *, ulen: float = 1.0) -> Path:
    """Writes ``<stem>.1``, ``<stem>.3`` and ``<stem>.hst``, non-dimensional, and returns ``stem``.

    Layout as WAMIT (first column = period, header line, ``PER = -1`` rows from
    ``added_mass_zero`` when present, ``PER = 0`` rows from ``added_mass_inf``,
    then periods in order of increasing frequency; every pair listed), numbers
    with 9 significant digits, so that ``read_wamit(write_wamit(db, stem),
    rho=db.rho, g=db.g, ulen=ulen)`` gives the database back to about 1e-8
    relative. The files do not hold rho, g, water depth, body names, reference
    points or ``added_mass_inf_origin``: pass them when reading back.
    """
    _check_scales(db.rho, db.g, ulen)
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    n = db.n_dof
    omega = db.omega
    k_ab, k_c, m_x = _exponents(n)
    scale_ab = db.rho * float(ulen) ** k_ab
    abar = db["added_mass"] / scale_ab
    bbar = db["damping"] / (scale_ab * omega[:, None, None])
    period = 2.0 * math.pi / omega
    header = (
        " WAMIT-format numeric output written by vlfs -- {}  "
        f"(non-dimensional: rho = {db.rho:g}, "
        f"g = {db.g:g}, ULEN = {float(ulen):g})\n"
    )
    pairs = [(i, j) for i in range(n) for j in range(n)]

    out = [header.format(stem.name + ".1")]
    specials = [(-1.0, "added_mass_zero"), (0.0, "added_mass_inf")]
    for per, name in specials:
        if name in db.dataset:
            matrix = db[name] / scale_ab
            out.extend(
                f"{_E.format(per)}{i + 1:6d}{j + 1:6d}{_E.format(matrix[i, j])}\n" for i, j in pairs
            )
    for k in range(omega.size):
        p = _E.format(period[k])
        out.extend(
            f"{p}{i + 1:6d}{j + 1:6d}{_E.format(abar[k, i, j])}{_E.format(bbar[k, i, j])}\n"
            for i, j in pairs
        )
    Path(f"{stem}.1").write_text("".join(out), encoding="ascii")

    xbar = db["excitation"] / (db.rho * db.g * float(ulen) ** m_x)
    out = [header.format(stem.name + ".3")]
    for k in range(omega.size):
        p = _E.format(period[k])
        for b, beta in enumerate(db.headings):
            bb = _E.format(beta)
            for i in range(n):
                x = xbar[k, b, i]
                out.append(
                    f"{p}{bb}{i + 1:6d}{_E.format(abs(x))}{_E.format(math.degrees(np.angle(x)))}"
                    f"{_E.format(x.real)}{_E.format(x.imag)}\n"
                )
    Path(f"{stem}.3").write_text("".join(out), encoding="ascii")

    cbar = db["hydrostatic_stiffness"] / (db.rho * db.g * float(ulen) ** k_c)
    out = [header.format(stem.name + ".hst")]
    out.extend(f"{i + 1:6d}{j + 1:6d}{_E.format(cbar[i, j])}\n" for i, j in pairs)
    Path(f"{stem}.hst").write_text("".join(out), encoding="ascii")
    return stem
