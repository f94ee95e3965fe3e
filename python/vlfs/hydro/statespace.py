"""State-space radiation: a discrete realisation of the memory kernel.

The stepper's memory history (the trapezoid sum of the convolution, truncated at
the memory length ``L dt``)

    h_{n+1} = sum_{k=1}^{L} dt w_k K_k v_{n+1-k},   w_k = 1, w_L = 1/2,

becomes ``h_{n+1} = C z_n`` with ``z_n = A z_{n-1} + B v_n``: the Markov parameters
``C A^(k-1) B`` stand for ``dt w_k K_k`` (and for 0 past the memory).

The fit works on each kernel entry on its own (single input, single output), the
symmetric pair ``K_ij = K_ji`` fitted once. An entry's states are the balanced
truncation of the exact finite-impulse-response system the truncated convolution
is: its Hankel matrix ``H[i, j] = y_{i+j+1}`` (zero past the memory) is
diagonalised, which gives the Hankel singular values and a stable reduced
realisation; its poles are kept and its residues refitted by least squares on
every lag. Each entry's order is the smallest whose frequency-response error
(largest over 0 .. pi/dt of ``|G_fit - G|``, ``G(w) = sum_k y_k exp(-i w k dt)``,
relative to ``sqrt(|G_ii|_max |G_jj|_max)``) is at most ``tolerance``; entries
smaller than that are left out. The frequency response is what the loads see:
a kernel error at one lag matters only through it.

The fitted entries' residues are then corrected, as little as they can be, so
that the memory's damping is positive semi-definite at every frequency
(:mod:`vlfs.hydro.passivity`); the per-entry tolerance alone does not give that,
and a slow mode where it fails grows over a long record.

Kernels longer than ``HANKEL_SIZE`` lags are decimated for the Hankel matrix (every
``r``-th lag; the poles are brought back to ``dt`` as ``r``-th roots) and the residues
still fitted on every lag.

The realisation is in real modal form: ``a`` is block diagonal with 1 x 1 (real
pole ``p``) and 2 x 2 (``[[re, -im], [im, re]]``, complex pair ``re +/- i im``) modes,
its connected components; each mode's ``b`` holds a single 1 (its first row, in the
column of the entry's input DOF) and its ``c`` columns are nonzero only in the entry's
output DOF row. :meth:`StateSpace.modes` gives the fit mode by mode, as the engine takes
it: a step then costs about ``3.5 q`` multiply-adds for ``q`` states (``q^2`` were ``a``
taken as dense).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import scipy
from scipy.linalg import block_diag, eigh, lstsq
from scipy.sparse.linalg import eigsh
from threadpoolctl import threadpool_limits

from ..errors import InputError
from . import passivity

#: What a fit depends on besides its arguments: this code and the libraries it calls
#: (the key of a cached fit, :func:`vlfs.simulate.radiation_fit`).
FITTING = hashlib.sha256(
    Path(__file__).read_bytes()
    + Path(passivity.__file__).read_bytes()
    + f"numpy {np.__version__} scipy {scipy.__version__}".encode()
).digest()
#: Stride of the frequency subset a trial order is checked on before the full grid.
COARSE = 16
#: Longest coarse sequence whose Hankel matrix is diagonalised (longer kernels are decimated).
HANKEL_SIZE = 1500
#: The default relative frequency-response error of each kernel entry's fit: it keeps
#: the paper's connector loads within 1% RMS of the convolution over 600 s (0.6% in
#: x at 0 deg, where the slow surge of the chain makes 5e-3 give 4.5%).
DEFAULT_TOLERANCE = 1e-3


class Modes(NamedTuple):
    """A fit in real modal form, mode by mode (:meth:`StateSpace.modes`), on ``dofs`` DOFs.

    Mode ``k`` is the real pole ``pole[k]`` (imaginary part 0, one state ``z``) or the
    pair ``pole[k]``, ``conj(pole[k])`` (two states, ``z <- [[re, -im], [im, re]] z``);
    each step adds the velocity of DOF ``input[k]`` (m/s, rad/s) to its first state and
    adds ``residue[k, 0] z_1 + residue[k, 1] z_2`` to the memory history of DOF
    ``output[k]`` (N, N m; a real pole's second residue is 0).
    """

    dofs: int
    pole: np.ndarray
    residue: np.ndarray
    input: np.ndarray
    output: np.ndarray


@dataclass(frozen=True)
class StateSpace:
    """``a`` (q, q), ``b`` (q, n), ``c`` (n, q) with ``c a^(k-1) b ~ dt w_k K_k``.

    ``error`` is the largest relative frequency-response error of the fitted entries
    (see the module's docstring), after the passivity correction, whose own largest
    relative change of an entry's response is ``correction`` (0 without one; where
    the truncated kernel itself is not passive, a passive fit departs from it, and
    a coarse fit needs a larger correction). ``orders`` the states of each fitted
    entry (a run of consecutive modes of ``a``), in order along ``a``'s diagonal,
    and ``blocks`` that entry's ``(output DOF, input DOF)``: a symmetric off-diagonal
    entry appears twice, ``(i, j)`` and ``(j, i)``, with the same modes. ``kernel_error`` is the
    largest time-domain error ``|c a^(k-1) b / (dt w_k) - K_k|`` over the lags, relative
    to ``sqrt(|K_ii(0) K_jj(0)|)`` (it includes the convolution's cut at the memory
    length, which no stable low-order system follows exactly)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    error: float
    orders: tuple[int, ...]
    blocks: tuple[tuple[int, int], ...] = ()
    kernel_error: float = float("nan")
    correction: float = 0.0

    @property
    def states(self) -> int:
        """Number of states ``q``."""
        return int(self.a.shape[0])

    def save(self, path: str | Path) -> None:
        """Writes the fit to ``path`` (NumPy ``.npz``; ``a``, ``b``, ``c`` by their nonzeros)."""
        arrays: dict[str, Any] = {
            "orders": np.array(self.orders, dtype=np.int64),
            "blocks": np.array(self.blocks, dtype=np.int64).reshape(-1, 2),
            "errors": np.array([self.error, self.kernel_error, self.correction]),
        }
        for name in ("a", "b", "c"):
            matrix = getattr(self, name)
            rows, cols = np.nonzero(matrix)
            arrays |= {
                f"{name}_shape": np.array(matrix.shape),
                f"{name}_rows": rows,
                f"{name}_cols": cols,
                f"{name}_values": matrix[rows, cols],
            }
        with open(path, "wb") as file:
            np.savez(file, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> StateSpace:
        """A fit written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            matrices = []
            for name in ("a", "b", "c"):
                matrix = np.zeros(tuple(data[f"{name}_shape"]))
                matrix[data[f"{name}_rows"], data[f"{name}_cols"]] = data[f"{name}_values"]
                matrices.append(matrix)
            error, kernel_error, correction = data["errors"]
            a, b, c = matrices
            fit = cls(
                a,
                b,
                c,
                float(error),
                tuple(int(q) for q in data["orders"]),
                tuple((int(i), int(j)) for i, j in data["blocks"]),
                float(kernel_error),
                float(correction),
            )
        (q, n), states = fit.b.shape, sum(fit.orders)
        if fit.a.shape != (q, q) or fit.c.shape != (n, q) or states != q:
            shapes = f"a {fit.a.shape}, b {fit.b.shape}, c {fit.c.shape}, orders {states}"
            raise ValueError(f"inconsistent shapes: {shapes}")
        return fit

    def modes(self) -> Modes:
        """The fit's modes, in the order of ``a``'s diagonal.

        Each entry of ``orders`` is a run of modes along ``a``'s diagonal, read by
        ``blocks``' output DOF from its input DOF; a mode is a pair where its block is
        2 x 2 (``a[k + 1, k] = im != 0``). Modes that no output reads (zero residues)
        are left out: they change no history.

        Returns
        -------
        Modes
            Poles, residues (N, N m per m/s, rad/s), input and output DOFs.

        Raises
        ------
        InputError
            ``a``, ``b`` and ``c`` are not in this real modal form (a fit not made by
            :func:`fit_kernel`).
        """
        a, b, c = self.a, self.b, self.c
        q, n = b.shape
        if a.shape != (q, q) or c.shape != (n, q) or sum(self.orders) != q:
            raise InputError(
                f"inconsistent state-space fit: a {a.shape}, b {b.shape}, "
                f"c {c.shape}, orders adding up to {sum(self.orders)}"
            )
        if len(self.blocks) != len(self.orders):
            raise InputError("a state-space fit without its entries' DOFs (`blocks`) has no modes")
        poles, residues, inputs, outputs = [], [], [], []
        # Nonzeros of a, b and c inside the modes' blocks, to show there are no others.
        inside = [0, 0, 0]
        start = 0
        for order, (output, into) in zip(self.orders, self.blocks, strict=True):
            k = start
            while k < start + order:
                pair = k + 1 < start + order and a[k + 1, k] != 0.0
                size = 2 if pair else 1
                block = a[k : k + size, k : k + size]
                re, im = block[0, 0], (block[1, 0] if pair else 0.0)
                modal = np.array([[re, -im], [im, re]])[:size, :size]
                unit = np.zeros(size)
                unit[0] = 1.0
                if not (
                    np.array_equal(block, modal) and np.array_equal(b[k : k + size, into], unit)
                ):
                    raise InputError(
                        f"state {k} of the state-space fit is not in real modal form "
                        "(a 1 x 1 or [[re, -im], [im, re]] block of a, one 1 in b)"
                    )
                residue = np.zeros(2)
                residue[:size] = c[output, k : k + size]
                inside[0] += int(np.count_nonzero(block))
                inside[1] += 1
                inside[2] += int(np.count_nonzero(residue))
                if residue.any():
                    poles.append(complex(re, im))
                    residues.append(residue)
                    inputs.append(into)
                    outputs.append(output)
                k += size
            start += order
        if [np.count_nonzero(m) for m in (a, b, c)] != inside:
            raise InputError(
                "the state-space fit is not in real modal form: a, b or c has nonzeros "
                "outside its modes' blocks"
            )
        return Modes(
            n,
            np.array(poles, dtype=np.complex128),
            np.array(residues, dtype=np.float64).reshape(-1, 2),
            np.array(inputs, dtype=np.int64),
            np.array(outputs, dtype=np.int64),
        )

    def markov(self, lags: int) -> np.ndarray:
        """``c a^(k-1) b`` for ``k = 1 .. lags``, shape (lags, n, n)."""
        out = np.empty((lags, self.c.shape[0], self.b.shape[1]))
        state = self.b.copy()
        for k in range(lags):
            out[k] = self.c @ state
            state = self.a @ state
        return out


@dataclass(frozen=True)
class _Entry:
    """One SISO realisation in modal form: poles (one per real pole or complex pair,
    the pair's with positive imaginary part) and real coefficients of the basis
    ``Re p^k`` (real pole) or ``Re p^k, Im p^k`` (pair)."""

    poles: np.ndarray
    coefficients: np.ndarray

    @property
    def order(self) -> int:
        return int(sum(1 if p.imag == 0 else 2 for p in self.poles))

    def blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(a, b, c)`` of the modal realisation, ``b`` (q,) and ``c`` (q,)."""
        parts, b = [], []
        for p in self.poles:
            if p.imag == 0:
                parts.append(np.array([[p.real]]))
                b.append([1.0])
            else:
                parts.append(np.array([[p.real, -p.imag], [p.imag, p.real]]))
                b.append([1.0, 0.0])
        return block_diag(*parts), np.concatenate(b), self.coefficients.copy()

    def markov(self, lags: int) -> np.ndarray:
        """``y_k``, k = 1 .. lags."""
        return passivity.basis(self.poles, lags) @ self.coefficients

    def response(self, z: np.ndarray) -> np.ndarray:
        """``sum_k y_k z^-k`` of the realisation at the points ``z``."""
        return passivity.responses(self.poles, z) @ self.coefficients


def _modal_poles(a: np.ndarray, step: int) -> np.ndarray | None:
    """Poles at the fine step of ``a`` (identified at ``step`` lags), one per real pole or
    conjugate pair; ``None`` if one is not inside the unit circle."""
    mu = np.linalg.eigvals(a)
    if np.any(np.abs(mu) >= 1.0) or np.any((mu.real <= 0) & (np.abs(mu.imag) < 1e-12) & (step > 1)):
        return None
    poles = mu ** (1.0 / step) if step > 1 else mu
    poles = poles[poles.imag >= 0]
    tiny = np.abs(poles.imag) <= 1e-10 * np.abs(poles)
    return np.where(tiny, poles.real + 0j, poles)


def _leading_eigenpairs(hankel: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` eigenpairs of the symmetric ``hankel`` largest in magnitude, as
    singular values (descending) and vectors (Lanczos: only the leading ones are used,
    from a fixed start vector, so that a fit is the same in every run)."""
    if k >= hankel.shape[0] - 1:
        values, vectors = eigh(hankel)
    else:
        start = np.random.default_rng(0).standard_normal(hankel.shape[0])
        values, vectors = eigsh(hankel, k=k, which="LM", v0=start)
    order = np.argsort(-np.abs(values))
    return np.abs(values[order]), vectors[:, order]


def _fit_entry(
    y: np.ndarray, dt: float, scale: float, tolerance: float, max_order: int
) -> tuple[_Entry, float]:
    """Smallest modal realisation of the Markov sequence ``y`` (lags 1..L) whose
    frequency-response error over ``scale`` is within ``tolerance``; returns it and
    the error."""
    lags = y.size
    step = max(1, int(np.ceil(lags / HANKEL_SIZE)))
    coarse = y[::step]
    m = coarse.size
    index = np.add.outer(np.arange(m), np.arange(m))
    hankel = np.where(index < m, coarse[np.minimum(index, m - 1)], 0.0)
    top = float(np.max(np.abs(coarse))) or 1.0
    z = passivity.unit_circle(lags)
    target = np.fft.rfft(np.concatenate([[0.0], y]), 2 * (z.size - 1))  # sum_k y_k z^-k
    # Every 16th frequency first: its error is a lower bound of the full one, so a
    # trial over tolerance there is rejected without the full evaluation.
    coarse_z, coarse_target = z[::COARSE], target[::COARSE]
    best: tuple[_Entry, float] | None = None
    limit, wanted, q = min(max_order, m - 3), 40, 0
    while q < limit:
        sigma, vectors = _leading_eigenpairs(hankel / top, min(wanted, limit + 1, m - 2))
        first = q + 1
        for q in range(first, min(limit, sigma.size - 1) + 1):
            if sigma[q - 1] <= 1e-13 * sigma[0]:
                limit = q - 1
                break
            if sigma[q - 1] < (1 + 1e-9) * sigma[q]:
                continue  # do not cut between equal singular values
            # balanced truncation of the FIR system (controllability gramian I):
            # the poles of W_q^T S W_q, S the shift and W_q the leading eigenvectors
            w = vectors[:, :q]
            poles = _modal_poles(w[:-1].T @ w[1:], step)
            if poles is None:
                continue
            coefficients = lstsq(
                passivity.basis(poles, lags), y, lapack_driver="gelsy", check_finite=False
            )[0]
            entry = _Entry(poles, coefficients)
            error = float(np.max(np.abs(entry.response(coarse_z) - coarse_target)) / scale)
            if error <= tolerance:
                error = float(np.max(np.abs(entry.response(z) - target)) / scale)
            if best is None or error < best[1]:
                best = (entry, error)
            if error <= tolerance:
                return best
        wanted *= 2
    if best is None:
        raise InputError("no stable state-space realisation of the kernel was found")
    error = float(np.max(np.abs(best[0].response(z) - target)) / scale)
    raise InputError(
        f"the kernel needs more than {max_order} states per entry for a tolerance of "
        f"{tolerance:g} (best {error:.3g}); raise the tolerance or max_order"
    )


def _peak(y: np.ndarray) -> float:
    """Largest ``|sum_k y_k e^{-i w k dt}|`` over frequency."""
    n_fft = 2 * (passivity.unit_circle(y.size).size - 1)
    return float(np.max(np.abs(np.fft.rfft(np.concatenate([[0.0], y]), n_fft))))


def fit_kernel(
    kernel: np.ndarray,
    dt: float,
    tolerance: float = DEFAULT_TOLERANCE,
    max_order: int = 200,
    passive: bool = True,
) -> StateSpace:
    """State-space realisation of ``kernel`` (n_lags, n, n) in N s/m per s (and so on),
    sampled at ``dt`` (s) from t = 0, reproducing the truncated trapezoid convolution's
    ``dt w_k K_k`` (k = 1 .. n_lags - 1) to the relative frequency-response
    ``tolerance``, with at most ``max_order`` states per entry (see the module's docstring).
    Identical entries (e.g. of identical modules) are fitted once. With ``passive``,
    the residues are then corrected so that the memory's damping is positive
    semi-definite at every frequency (:mod:`vlfs.hydro.passivity`): long records
    then cannot grow from it; ``error`` is the fit's error after that correction."""
    kernel = np.asarray(kernel, dtype=float)
    if kernel.ndim != 3 or kernel.shape[1] != kernel.shape[2] or kernel.shape[0] < 8:
        raise InputError(f"kernel must be (n_lags >= 8, n, n), got {kernel.shape}")
    if not np.all(np.isfinite(kernel)):
        raise InputError("kernel must be finite")
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be > 0, got {dt}")
    # One BLAS thread: the fit's products are small (a threaded BLAS beside another
    # busy process runs them 10x slower), and a fit is then the same in every run.
    with threadpool_limits(limits=1, user_api="blas"):
        return _realise(kernel, dt, tolerance, max_order, passive)


def _realise(
    kernel: np.ndarray, dt: float, tolerance: float, max_order: int, passive: bool
) -> StateSpace:
    """:func:`fit_kernel` on checked arguments."""
    n = kernel.shape[1]
    weights = np.full(kernel.shape[0] - 1, dt)
    weights[-1] *= 0.5
    markov = kernel[1:] * weights[:, None, None]  # y_k, k = 1 .. L
    peaks = np.array([_peak(markov[:, i, i]) for i in range(n)])
    symmetric = np.abs(kernel - kernel.transpose(0, 2, 1)) <= 1e-12 * (
        np.abs(kernel) + np.abs(kernel.transpose(0, 2, 1))
    )
    cache: dict[bytes, tuple[_Entry, float]] = {}
    slots, scales, errors = [], [], [0.0]
    for i in range(n):
        for j in range(n):
            together = j != i and bool(np.all(symmetric[:, i, j]))
            if together and j < i:
                continue  # fitted with (j, i)
            y = markov[:, i, j]
            scale = float(np.sqrt(peaks[i] * peaks[j])) or _peak(y)
            if scale == 0.0 or _peak(y) <= tolerance * scale:
                errors.append(_peak(y) / scale if scale else 0.0)
                continue  # negligible: leaving it out is within tolerance
            key = y.tobytes() + np.float64(scale).tobytes()
            if key not in cache:
                try:
                    cache[key] = _fit_entry(y, dt, scale, tolerance, max_order)
                except InputError as err:
                    raise InputError(f"kernel entry ({i}, {j}): {err}") from None
            entry = cache[key][0]
            positions = ((i, j), (j, i)) if together else ((i, j),)
            slots.append(passivity.Slot(entry.poles, entry.coefficients, positions))
            scales.append(scale)
    z = passivity.unit_circle(markov.shape[0])
    fits = slots
    if passive and slots:
        slots = passivity.enforce(slots, 0.5 * dt * kernel[0], markov.shape[0], z)
    parts, orders, blocks, changes = [], [], [], [0.0]
    fitted = np.zeros_like(markov)
    for slot, fit, scale in zip(slots, fits, scales, strict=True):
        entry = _Entry(slot.poles, slot.coefficients)
        change = passivity.responses(slot.poles, z) @ (slot.coefficients - fit.coefficients)
        changes.append(float(np.max(np.abs(change))) / scale)
        i, j = slot.positions[0]
        target = np.fft.rfft(np.concatenate([[0.0], markov[:, i, j]]), 2 * (z.size - 1))
        errors.append(float(np.max(np.abs(entry.response(z) - target)) / scale))
        a, b, c = entry.blocks()
        sequence = entry.markov(markov.shape[0])
        for out, into in slot.positions:
            fitted[:, out, into] = sequence
            full_b = np.zeros((a.shape[0], n))
            full_c = np.zeros((n, a.shape[0]))
            full_b[:, into], full_c[out] = b, c
            parts.append((a, full_b, full_c))
            orders.append(a.shape[0])
            blocks.append((out, into))
    if not parts:
        return StateSpace(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)), max(errors), ())
    return StateSpace(
        np.ascontiguousarray(block_diag(*[p[0] for p in parts])),
        np.ascontiguousarray(np.vstack([p[1] for p in parts])),
        np.ascontiguousarray(np.hstack([p[2] for p in parts])),
        max(errors),
        tuple(orders),
        tuple(blocks),
        _kernel_error(fitted / weights[:, None, None], kernel),
        max(changes),
    )


def _kernel_error(fitted: np.ndarray, kernel: np.ndarray) -> float:
    """Largest ``|fitted_k - K_k|`` (k >= 1) relative to ``sqrt(|K_ii(0) K_jj(0)|)``."""
    diagonal = np.sqrt(np.abs(np.diagonal(kernel[0])))
    scale = np.outer(diagonal, diagonal)
    scale = np.where(scale > 0, scale, np.max(np.abs(kernel), axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    return float(np.max(np.abs(fitted - kernel[1:]) / scale))


class ContinuousFit(NamedTuple):
    """A continuous-time radiation state-space model ``x' = a x + b v``, ``F = c x``
    (v in m/s, rad/s; F in N, N m), as an SS_Fitting ``.ss`` file holds it, with
    the states of each input DOF (``states_per_dof``)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    states_per_dof: tuple[int, ...]

    def kernel(self, t: np.ndarray) -> np.ndarray:
        """``c exp(a t) b`` at the times ``t`` (s), shape (n_t, n, n)."""
        values, vectors = np.linalg.eig(self.a)
        left = self.c @ vectors
        right = np.linalg.solve(vectors, self.b)
        growth = np.exp(np.outer(np.asarray(t, dtype=float), values))
        return np.einsum("iq,tq,qj->tij", left, growth, right).real

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``c (i omega - a)^-1 b`` at ``omega`` (rad/s), shape (n_omega, n, n)."""
        eye = np.eye(self.a.shape[0])
        return np.array([self.c @ np.linalg.solve(1j * w * eye - self.a, self.b) for w in omega])


def read_ss(path: str | Path) -> ContinuousFit:
    """Reads an SS_Fitting (OpenFAST/WAMIT2FAST) ``.ss`` radiation state-space file:
    a header line, the enabled-DOF flags (6), the number of states ``q``, the states
    per DOF, then ``A`` (q lines of q), ``B`` (q lines of 6) and ``C`` (6 lines of q),
    text after ``%`` a comment. Its units are SI and dimensional; its output is the
    radiation *force* on the body, ``-int K(t - tau) v(tau) dtau`` (its ``c exp(a t) b``
    is ``-K(t)``). Errors name the file and the line."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as err:
        raise InputError(f"{path}: cannot be read: {err}") from None

    def numbers(k: int, count: int | None, kind: type = float) -> list:
        if k >= len(lines):
            raise InputError(f"{path}: ends at line {len(lines)}; line {k + 1} is missing")
        fields = lines[k].split("%")[0].split()
        try:
            values = [kind(f) for f in fields]
        except ValueError:
            raise InputError(
                f"{path}, line {k + 1}: expected {kind.__name__} values, got {lines[k].strip()!r}"
            ) from None
        if count is not None and len(values) != count:
            raise InputError(f"{path}, line {k + 1}: expected {count} values, got {len(values)}")
        if kind is float and not np.all(np.isfinite(values)):
            raise InputError(f"{path}, line {k + 1}: non-finite value")
        return values

    enabled = numbers(1, 6, int)
    (states,) = numbers(2, 1, int)
    per_dof = numbers(3, sum(1 for e in enabled if e), int)
    if sum(per_dof) != states:
        raise InputError(
            f"{path}, line 4: states per DOF {per_dof} do not add up to {states} (line 3)"
        )
    first = 4
    a = np.array([numbers(first + r, states) for r in range(states)]).reshape(states, states)
    b = np.array([numbers(first + states + r, 6) for r in range(states)]).reshape(states, 6)
    c = np.array([numbers(first + 2 * states + r, states) for r in range(6)]).reshape(6, states)
    extra = [k + 1 for k in range(first + 2 * states + 6, len(lines)) if lines[k].strip()]
    if extra:
        raise InputError(f"{path}, line {extra[0]}: unexpected text after the C matrix")
    return ContinuousFit(a, b, c, tuple(per_dof))
