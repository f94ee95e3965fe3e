"""Passivity of a fitted memory: its damping made positive semi-definite.

The engine's memory damps motion at the step frequency ``theta = w dt`` with

    P(theta) = Re sum_k y_k exp(-i k theta),

``y_0 = dt/2 K_0`` and ``y_k`` the memory's weights on the past velocities: the
truncated convolution's ``dt w_k K_k`` or a fit's Markov parameters
``c a^(k-1) b``. Where ``P`` has a negative eigenvalue the memory feeds energy
into motion at that frequency, and over a long record a slow mode there grows.
A truncated kernel is not passive (the cut rings at the memory's scale,
``2 pi / T_m``), nor is a per-entry fit within a tolerance of each entry's peak:
both err at low frequency, where the drift modes' true damping is nearly zero.

:func:`enforce` changes a fit's residues (not its poles) as little as
possible, in the L2 norm of its Markov sequences (by Parseval, of its
frequency responses) relative to each DOF pair's scale, under the constraints
``u^T P(theta) u >= margin``, ``u`` the eigenvectors of the negative
eigenvalues found on a frequency grid refined around every dip, adding
constraints round by round until none is left (Gustavsen and Semlyen's residue
perturbation, IEEE Trans. Power Systems 16(1), 2001, 97-104). Each round is a
least-distance problem, solved through NNLS (Lawson and Hanson, *Solving Least
Squares Problems*, 1974, ch. 23). DOF groups that nothing couples are
corrected apart, and identical groups (identical modules) once. (The truncated
kernel's ripple gives thousands of such dips over the whole band, which makes
the same correction of the sampled kernel itself too slow to be worth it: a
passive fit is the remedy for long records.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import nnls
from scipy.sparse.csgraph import connected_components

from ..errors import InputError


class PassivityError(InputError):
    """The fitted poles' residues cannot be corrected into a passive memory."""


#: Constraint rounds before giving up.
MAX_ROUNDS = 60
#: Frequencies evaluated together (the response matrices stay in cache).
CHUNK = 4096
#: Most frequencies the correction checks ``P`` on.
MAX_GRID = 1 << 19
#: Local minima of the lowest eigenvalue on the grid below this (scaled as
#: ``MARGIN``) are searched between their grid neighbours for the true minimum.
DIP = 1e-2
#: The smallest eigenvalue of ``P`` kept, with each DOF scaled by its largest damping.
MARGIN = 1e-7


@dataclass(frozen=True)
class Slot:
    """One fitted kernel entry and the places it fills.

    Attributes
    ----------
    poles : numpy.ndarray
        Complex, one per real pole or conjugate pair (the pair's with positive
        imaginary part), per step ``dt``.
    coefficients : numpy.ndarray
        Real coefficients of the basis of :func:`basis` (N s/m, N s, N m s: the
        units of the damping of the DOF pair).
    positions : tuple of tuple of int
        The ``(output DOF, input DOF)`` positions the entry fills (two for a
        symmetric off-diagonal pair).
    """

    poles: np.ndarray
    coefficients: np.ndarray
    positions: tuple[tuple[int, int], ...]


def basis(poles: np.ndarray, lags: int) -> np.ndarray:
    """The Markov sequences of an entry's coefficients.

    Parameters
    ----------
    poles : numpy.ndarray
        Complex, one per real pole or conjugate pair (see :class:`Slot`).
    lags : int
        Length of the sequences (lags 1 .. ``lags``).

    Returns
    -------
    numpy.ndarray
        (lags, n_coefficients): columns ``Re p^k`` (and ``Im p^k`` for a pair),
        ``k = 0 .. lags - 1``, in pole order.
    """
    k = np.arange(lags)
    columns = []
    for p in poles:
        powers = p**k
        columns.append(powers.real)
        if p.imag != 0:
            columns.append(powers.imag)
    return np.array(columns).T


def responses(poles: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Frequency responses of the basis sequences of :func:`basis`.

    Parameters
    ----------
    poles : numpy.ndarray
        Complex, one per real pole or conjugate pair.
    z : numpy.ndarray
        Complex points, usually ``exp(i w dt)`` on the unit circle.

    Returns
    -------
    numpy.ndarray
        (len(z), n_coefficients), complex: ``sum_k y_k z^-k`` of each basis
        sequence ``y_k = Re p^(k-1)`` (and ``Im p^(k-1)`` for a pair).
    """
    low = 1.0 / (z[:, None] - poles[None, :])
    high = 1.0 / (z[:, None] - np.conj(poles)[None, :])
    pair = poles.imag != 0
    first = np.where(pair, 0.5 * (low + high), low)
    second = 0.5j * (high - low)
    # columns in pole order: a real pole's one, a pair's two
    order = np.argsort(np.concatenate([2 * np.arange(poles.size), 2 * np.flatnonzero(pair) + 1]))
    return np.concatenate([first, second[:, pair]], axis=1)[:, order]


def damping(slots: list[Slot], half_k0: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The memory's damping ``P`` at points of the unit circle.

    Parameters
    ----------
    slots : list of Slot
        The fitted entries.
    half_k0 : numpy.ndarray
        (n, n): ``dt/2 K_0``, the convolution's weight on the current velocity
        (N s/m, N s, N m s).
    z : numpy.ndarray
        Complex points ``exp(i w dt)``.

    Returns
    -------
    numpy.ndarray
        (len(z), n, n): the symmetric part of ``P`` at each point, in the units
        of ``half_k0``.
    """
    out = np.broadcast_to(half_k0, (z.size, *half_k0.shape)).copy()
    for slot in slots:
        real = np.concatenate(
            [
                (responses(slot.poles, part) @ slot.coefficients).real
                for part in np.array_split(z, max(1, z.size // CHUNK))
            ]
        )
        for i, j in slot.positions:
            out[:, i, j] += real
    return 0.5 * (out + out.transpose(0, 2, 1))


def _least_distance(g: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The shortest ``x`` with ``g x >= h`` (Lawson and Hanson's LDP by NNLS).

    Parameters
    ----------
    g : numpy.ndarray
        (m, n): the constraints' rows.
    h : numpy.ndarray
        (m,): their bounds.

    Returns
    -------
    numpy.ndarray
        (n,): the least-norm solution.

    Raises
    ------
    PassivityError
        When the constraints cannot all be met.
    """
    n = g.shape[1]
    norm = np.linalg.norm(g, axis=1)
    g, h = g / norm[:, None], h / norm  # the same constraints, rows of unit norm
    size = float(np.max(np.abs(h))) or 1.0  # and x in units of the largest distance
    e = np.vstack([g.T, h[None, :] / size])
    f = np.zeros(n + 1)
    f[-1] = 1.0
    u, _ = nnls(e, f, maxiter=50 * e.shape[1])
    r = e @ u - f
    if abs(r[-1]) < 1e-12:
        raise PassivityError("no correction of the residues makes the memory passive")
    return -size * r[:n] / r[-1]


def _least_distance_of(g: np.ndarray, h: np.ndarray, working: np.ndarray) -> np.ndarray:
    """:func:`_least_distance` of every constraint, solved on a working set.

    Solved on the ``working`` constraints, then with those the solution breaks
    added, then (if it still breaks some) on all: the solution over all of them
    either way, the problem being convex. A round then costs about its active
    set, not every constraint so far.

    Parameters
    ----------
    g, h : numpy.ndarray
        The constraints ``g x >= h``, (m, n) and (m,).
    working : numpy.ndarray
        (m,) bool, updated in place: on entry the constraints to start from, on
        return those the solution holds with little room to spare (the next
        round's start).

    Returns
    -------
    numpy.ndarray
        (n,): the least-norm solution of all the constraints.
    """
    norm = np.linalg.norm(g, axis=1)
    scale = float(np.max(np.abs(h) / norm))
    for attempt in range(3):
        if attempt == 2:
            working[:] = True
        x = _least_distance(g[working], h[working])
        slack = (g @ x - h) / norm
        broken = (slack < -1e-9 * scale) & ~working
        if not broken.any():
            break
        working |= broken
    working[:] = slack <= 1e-3 * scale
    return x


def _neighbours(values: np.ndarray) -> np.ndarray:
    """The smaller of each value's two neighbours (the one neighbour at the ends).

    Parameters
    ----------
    values : numpy.ndarray
        (m,), m >= 2.

    Returns
    -------
    numpy.ndarray
        (m,).
    """
    out = np.minimum(np.roll(values, 1), np.roll(values, -1))
    out[0], out[-1] = values[1], values[-2]
    return out


def _dips(
    z: np.ndarray, lowest: np.ndarray, lowest_at: Callable[[np.ndarray], np.ndarray]
) -> np.ndarray:
    """Where the lowest eigenvalue of ``P`` dips between the grid's points.

    Each local minimum on the grid below ``DIP`` is bracketed by its grid
    neighbours and searched to 1/64 of the grid step, by sampling the bracket and
    then the best sample's neighbourhood: a dip narrower than the grid is not
    missed.

    Parameters
    ----------
    z : numpy.ndarray
        The grid, ``exp(i theta)`` with ``theta`` evenly spaced from 0 to pi.
    lowest : numpy.ndarray
        The lowest (scaled) eigenvalue of ``P`` on the grid.
    lowest_at : callable
        ``lowest_at(points)``: the same at other points.

    Returns
    -------
    numpy.ndarray
        Complex, one point per dip (none if there is none).
    """
    theta = np.angle(z)
    dips = np.flatnonzero((lowest < DIP) & (lowest <= _neighbours(lowest)))
    if dips.size == 0:
        return np.zeros(0, dtype=complex)
    step = theta[1] - theta[0]
    centre, width = theta[dips], step
    for _ in range(2):
        offsets = np.linspace(-width, width, 17)
        samples = np.clip(centre[:, None] + offsets[None, :], 0.0, np.pi)
        values = lowest_at(np.exp(1j * samples.ravel())).reshape(samples.shape)
        centre, width = samples[np.arange(dips.size), np.argmin(values, axis=1)], width / 8
    return np.exp(1j * centre)


def _rounds(
    on_grid: Callable[[], np.ndarray],
    at: Callable[[np.ndarray], np.ndarray],
    original_at: Callable[[np.ndarray], np.ndarray],
    row: Callable[[np.ndarray, np.ndarray], np.ndarray],
    update: Callable[[np.ndarray], None],
    z: np.ndarray,
    size: np.ndarray,
) -> None:
    """Adds constraints round by round until ``P`` is passive on the grid and at its dips.

    Parameters
    ----------
    on_grid : callable
        ``on_grid()``: ``P`` of the current memory on the grid ``z``.
    at : callable
        ``at(points)``: the same at other points.
    original_at : callable
        ``original_at(points)``: ``P`` of the uncorrected memory.
    row : callable
        ``row(u, point)``: the coefficients of ``u^T P u`` at ``point`` in the
        correction's parameters ``d`` (it is linear in them).
    update : callable
        ``update(d)``: makes the memory the original corrected by ``d``.
    z : numpy.ndarray
        The grid on the unit circle.
    size : numpy.ndarray
        (n,): each DOF's scale (see :func:`_scales`).

    Raises
    ------
    PassivityError
        When ``MAX_ROUNDS`` rounds leave ``P`` not passive, or a round's
        constraints cannot be met.
    """
    scaled = 1.0 / np.outer(size, size)
    rows: list[np.ndarray] = []
    bounds: list[float] = []
    working = np.zeros(0, dtype=bool)  # the constraints the next round starts from
    for _ in range(MAX_ROUNDS):
        values, vectors = np.linalg.eigh(on_grid() * scaled)
        extra = _dips(z, values[:, 0], lambda p: np.linalg.eigvalsh(at(p) * scaled)[:, 0])
        more_values, more_vectors = np.linalg.eigh(at(extra) * scaled)
        points = np.concatenate([z, extra])
        order = np.argsort(np.angle(points))
        points = points[order]
        values = np.concatenate([values, more_values])[order]
        vectors = np.concatenate([vectors, more_vectors])[order]
        lowest = values[:, 0]
        below = lowest < 0.5 * MARGIN
        if not below.any():
            return
        for t in np.flatnonzero(below & (lowest <= _neighbours(lowest))):
            base = original_at(points[t : t + 1])[0]
            for e in np.flatnonzero(values[t] < 0.5 * MARGIN):
                u = vectors[t, :, e] / size  # u^T P u = (scaled eigenvector)^T P~ (...)
                rows.append(row(u, points[t : t + 1]))
                bounds.append(MARGIN - float(u @ base @ u))
        working = np.concatenate([working, np.ones(len(rows) - working.size, dtype=bool)])
        g, h = np.array(rows), np.array(bounds)
        update(_least_distance_of(g, h, working))
    raise PassivityError(f"the memory is still not passive after {MAX_ROUNDS} rounds of correction")


def _scales(p: np.ndarray) -> np.ndarray:
    """Each DOF's scale: the square root of its largest damping ``P_ii``.

    Parameters
    ----------
    p : numpy.ndarray
        (n_points, n, n): ``P`` on a grid.

    Returns
    -------
    numpy.ndarray
        (n,): ``sqrt(max P_ii)``, 1 where that is not positive.
    """
    size = np.sqrt(np.maximum(np.einsum("tii->ti", p).max(axis=0), 0.0))
    return np.where(size > 0, size, 1.0)


def _groups(coupled: np.ndarray) -> list[list[int]]:
    """DOF groups that no coupling links to one another.

    Parameters
    ----------
    coupled : numpy.ndarray
        (n, n) bool: whether DOFs ``i`` and ``j`` are coupled (either way round).

    Returns
    -------
    list of list of int
        The connected components of the coupling graph, each one's DOFs in
        increasing order, the components in the order of their first DOF.
    """
    _, labels = connected_components(coupled, directed=False)
    groups: dict[int, list[int]] = {}
    for dof, label in enumerate(labels.tolist()):
        groups.setdefault(label, []).append(dof)
    return list(groups.values())


def _enforce_group(slots: list[Slot], half_k0: np.ndarray, lags: int, z: np.ndarray) -> list[Slot]:
    """:func:`enforce` on one coupled group (local DOF numbers).

    DOFs of different units (N s/m, N m s) are scaled alike first: ``P`` by
    ``s_i s_j``, ``s_i^2`` the largest of ``P_ii``, so that eigenvectors, the
    margin and each entry's change (relative to ``s_i s_j``) mean the same in
    every DOF; passivity itself does not depend on the scaling.

    Parameters
    ----------
    slots : list of Slot
        The group's entries, positions in local DOF numbers.
    half_k0 : numpy.ndarray
        (m, m): the group's block of ``dt/2 K_0``.
    lags : int
        Length of the Markov sequences.
    z : numpy.ndarray
        The grid on the unit circle (refined here when a pole is closer to it).

    Returns
    -------
    list of Slot
        ``slots`` with corrected coefficients.
    """
    # a grid four points across the narrowest resonance (width 1 - |p| in theta),
    # up to MAX_GRID points
    closest = max(float(np.max(np.abs(slot.poles))) for slot in slots)
    points = min(int(np.ceil(4 * np.pi / max(1.0 - closest, 1e-12))), MAX_GRID)
    if points > z.size:
        z = np.exp(1j * np.linspace(0.0, np.pi, points))
    size = _scales(damping(slots, half_k0, z))
    # d = R dc / (s_i s_j) (R from the QR of each slot's basis sequences, counted
    # once per position): the objective |d|^2 is the relative Markov change squared.
    factors = []
    for slot in slots:
        i, j = slot.positions[0]
        r = np.linalg.qr(basis(slot.poles, lags), mode="r") * np.sqrt(len(slot.positions))
        factors.append(np.linalg.inv(r) * (size[i] * size[j]))
    offsets = np.concatenate([[0], np.cumsum([s.coefficients.size for s in slots])])
    current = list(slots)

    def row(u: np.ndarray, point: np.ndarray) -> np.ndarray:
        out = np.zeros(offsets[-1])
        for s, slot in enumerate(slots):
            weight = sum(u[i] * u[j] for i, j in slot.positions)
            real = responses(slot.poles, point)[0].real
            out[offsets[s] : offsets[s + 1]] = weight * real @ factors[s]
        return out

    def update(d: np.ndarray) -> None:
        for s, slot in enumerate(slots):
            change = factors[s] @ d[offsets[s] : offsets[s + 1]]
            current[s] = replace(slot, coefficients=slot.coefficients + change)

    _rounds(
        lambda: damping(current, half_k0, z),
        lambda points: damping(current, half_k0, points),
        lambda points: damping(slots, half_k0, points),
        row,
        update,
        z,
        size,
    )
    return current


def enforce(slots: list[Slot], half_k0: np.ndarray, lags: int, z: np.ndarray) -> list[Slot]:
    """Corrects the residues of a fit so that its memory is passive.

    Parameters
    ----------
    slots : list of Slot
        The fitted entries.
    half_k0 : numpy.ndarray
        (n, n): ``dt/2 K_0`` (N s/m, N s, N m s).
    lags : int
        Length of the Markov sequences.
    z : numpy.ndarray
        Points of the unit circle (see :func:`unit_circle`).

    Returns
    -------
    list of Slot
        ``slots`` with their coefficients corrected (poles and positions kept) so
        that ``P``, scaled by each DOF's largest damping, has no eigenvalue below
        ``MARGIN`` at the points ``z`` nor at the dips between them.

    Raises
    ------
    PassivityError
        When no correction of the residues makes the memory passive.
    """
    done: dict[bytes, list[Slot]] = {}
    out = list(slots)
    coupled = half_k0 != 0.0
    for slot in slots:
        for i, j in slot.positions:
            coupled[i, j] = True
    for group in _groups(coupled):
        local = {dof: k for k, dof in enumerate(group)}
        members = [s for s, slot in enumerate(slots) if slot.positions[0][0] in local]
        if not members:
            continue
        moved = [
            replace(slots[s], positions=tuple((local[i], local[j]) for i, j in slots[s].positions))
            for s in members
        ]
        block = np.ascontiguousarray(half_k0[np.ix_(group, group)])
        key = block.tobytes() + b"".join(
            m.poles.tobytes() + m.coefficients.tobytes() + repr(m.positions).encode() for m in moved
        )
        if key not in done:
            done[key] = _enforce_group(moved, block, lags, z)
        for s, fixed in zip(members, done[key], strict=True):
            out[s] = replace(slots[s], coefficients=fixed.coefficients)
    return out


def unit_circle(lags: int) -> np.ndarray:
    """The grid ``z = exp(i w dt)`` the fit is checked on, from w = 0 to pi / dt.

    Parameters
    ----------
    lags : int
        Length of the Markov sequences.

    Returns
    -------
    numpy.ndarray
        Complex: the frequencies of an FFT of 16 times ``lags`` (at least 4096),
        fine enough for the features of a sequence that long.
    """
    n_fft = 1 << int(np.ceil(np.log2(max(16 * lags, 4096))))
    return np.exp(2j * np.pi * np.arange(n_fft // 2 + 1) / n_fft)
