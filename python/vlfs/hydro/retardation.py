"""Retardation (memory) functions and their Fourier pair, by exact integration.

    K(t) = 2/pi int_0^inf B(w) cos(w t) dw                       (radiation kernel)
    B(w) = int_0^inf K(t) cos(w t) dt
    A(w) = A_inf - 1/w int_0^inf K(t) sin(w t) dt                 (Ogilvie, 1964)

Both integrals are taken *exactly* for the piecewise-linear interpolant of the
sampled function (a Filon-type rule), so K(t) stays right for any t however
coarse the frequency grid is compared with 1/t, and no frequency resampling is
needed. Treatment of the ends of the frequency range:

- below the first frequency, B is taken to fall linearly to B(0) = 0 (the
  damping of a floating body vanishes at zero frequency);
- above the last frequency, B is taken as zero. The jump that leaves gives K a
  ripple of period 2 pi / w_max decaying like 1/t; :func:`report` measures it
  (``tail``: B(w_max) relative to the peak of B, per DOF), so a user can see
  when the database stops too early;
- truncation at a finite memory ``T_m`` drops the kernel's tail, whose integral
  is what makes ``int_0^inf K dt = B(0) = 0``; the truncated kernel's
  zero-frequency damping is then slightly off zero, and negative values make
  modes without restoring (an unmoored structure's drift) grow exponentially.
  :func:`fold_tail` adds the dropped integral back as a smooth bump over the
  memory's second half;
- isolated spikes at irregular frequencies can be found with
  :func:`find_spikes` and dropped before integration (``HydroDB.retardation``
  does so when asked).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..ordered import weighted_sum


def _sinc(x: np.ndarray) -> np.ndarray:
    """sin(x) / x, 1 at 0."""
    return np.sinc(x / np.pi)


def fourier_integrals(x: np.ndarray, f: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``int f(x) cos(x y) dx`` and ``int f(x) sin(x y) dx`` over ``[x[0], x[-1]]``
    for the piecewise-linear interpolant of ``f`` (samples along axis 0), for each ``y``.

    Returns two arrays of shape ``(len(y),) + f.shape[1:]``; their sums are
    taken in a fixed order (:func:`vlfs.ordered.weighted_sum`), not by BLAS.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    flat = np.asarray(f, dtype=float).reshape(len(x), -1)
    rise = np.diff(flat, axis=0)  # Delta f over each interval
    middle = 0.5 * (x[1:] + x[:-1])
    half = 0.5 * np.diff(x)
    my, hy = np.outer(y, middle), np.outer(y, half)
    shape = (len(y),) + np.shape(f)[1:]
    sinc_hy = _sinc(hy)
    # cos part: f_N x_N S(x_N y) - f_0 x_0 S(x_0 y) - sum Delta f_k m_k S(m_k y) S(h_k y)
    ends = np.outer(x[-1] * _sinc(x[-1] * y), flat[-1]) - np.outer(x[0] * _sinc(x[0] * y), flat[0])
    cos_part = ends - weighted_sum(middle * _sinc(my) * sinc_hy, rise)
    # sin part: -[f_N cos(x_N y) - f_0 cos(x_0 y) - sum Delta f_k cos(m_k y) S(h_k y)] / y
    with np.errstate(divide="ignore", invalid="ignore"):
        bracket = (
            np.outer(np.cos(x[-1] * y), flat[-1])
            - np.outer(np.cos(x[0] * y), flat[0])
            - weighted_sum(np.cos(my) * sinc_hy, rise)
        )
        sin_part = np.where(y[:, None] == 0.0, 0.0, -bracket / y[:, None])
    return cos_part.reshape(shape), sin_part.reshape(shape)


def fold_tail(kernel: np.ndarray, dt: float) -> np.ndarray:
    """``kernel`` (n_lags, ...) sampled at ``dt`` from t = 0, corrected so that its
    trapezoid integral over the memory, the memory's zero-frequency damping
    (N s/m), is exactly B(0) = 0 for every entry.

    The part of ``int K dt`` the truncation drops is added back as
    ``-I phi(t)``, ``I`` the truncated kernel's integral and ``phi`` a
    ``sin^2`` bump of unit integral over the memory's second half (zero with
    zero slope at ``T_m / 2`` and at ``T_m``): the first half of the kernel is
    untouched and the change to the damping lies below about ``4 pi / T_m``
    rad/s. Entries that are zero stay zero.
    """
    n = kernel.shape[0]
    if n < 5:
        raise InputError(f"folding the memory's tail needs 5 or more kernel samples, got {n}")
    weights = np.full(n, dt)
    weights[[0, -1]] = 0.5 * dt
    # An elementwise sum, not BLAS: identical entries (identical modules) stay
    # bitwise identical, which the engine's block detection relies on.
    shape = (n,) + (1,) * (kernel.ndim - 1)
    integral = (weights.reshape(shape) * kernel).sum(axis=0)
    t = np.arange(n) * dt
    half = 0.5 * t[-1]
    bump = np.where(t > half, np.sin(np.pi * (t - half) / half) ** 2, 0.0)
    bump[-1] = 0.0
    bump /= math.fsum(weights * bump)
    return kernel - bump.reshape(shape) * integral


def kernel_from_damping(omega: np.ndarray, damping: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``K(t)`` (N s/m per s, shape ``(len(t),) + damping.shape[1:]``) from ``B(omega)``
    (shape ``(len(omega), ...)``), with ``B(0) = 0`` and ``B = 0`` above ``omega[-1]``."""
    omega = np.asarray(omega, dtype=float)
    damping = np.asarray(damping, dtype=float)
    if omega[0] > 0:
        omega = np.concatenate([[0.0], omega])
        damping = np.concatenate([np.zeros((1,) + damping.shape[1:]), damping])
    cos_part, _ = fourier_integrals(omega, damping, np.asarray(t, dtype=float))
    return 2.0 / np.pi * cos_part


def damping_and_added_mass_from_kernel(
    t: np.ndarray, kernel: np.ndarray, omega: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``B(omega)`` and ``A(omega) - A_inf`` from ``K`` sampled at ``t`` (from 0,
    zero beyond ``t[-1]``): the Fourier pair and Ogilvie's relation."""
    omega = np.asarray(omega, dtype=float)
    cos_part, sin_part = fourier_integrals(t, kernel, omega)
    extra = (slice(None),) + (None,) * (np.ndim(kernel) - 1)
    return cos_part, -sin_part / omega[extra]


def added_mass_inf_from_ogilvie(
    omega: np.ndarray,
    added_mass: np.ndarray,
    damping: np.ndarray,
    memory: float = 200.0,
    dt: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Infinite-frequency added mass fitted with Ogilvie's relation.

    Each frequency gives an estimate ``A(w) + 1/w int_0^T K(t) sin(w t) dt``;
    the fit is their median over frequencies (robust to the ends of the range,
    where truncation errors concentrate). Returns ``(A_inf, spread)``, the
    spread being the interquartile range of the estimates per entry, in the
    units of A, to judge the fit by.
    """
    omega = np.asarray(omega, dtype=float)
    step = dt if dt is not None else min(0.05, np.pi / omega[-1] / 8)
    t = np.arange(0.0, memory + step / 2, step)
    kernel = kernel_from_damping(omega, damping, t)
    _, sin_part = fourier_integrals(t, kernel, omega)
    estimates = np.asarray(added_mass, dtype=float) + sin_part / omega[:, None, None]
    q1, median, q3 = np.percentile(estimates, [25, 50, 75], axis=0)
    return median, q3 - q1


def find_spikes(omega: np.ndarray, values: np.ndarray, threshold: float = 8.0) -> np.ndarray:
    """Indices of isolated spikes (irregular frequencies) in a curve sampled at ``omega``.

    A sample is a spike when it departs from the line through its two
    neighbours more than they do, by more than ``threshold`` times the median
    such departure of the whole curve, and by more than 1% of the curve's peak.
    """
    omega = np.asarray(omega, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.size < 5:
        return np.array([], dtype=int)
    weight = (omega[1:-1] - omega[:-2]) / (omega[2:] - omega[:-2])
    line = values[:-2] + weight * (values[2:] - values[:-2])
    departure = np.abs(values[1:-1] - line)
    typical = np.median(departure)
    peak = np.max(np.abs(values))
    # A spike also bends the lines through its neighbours: keep local maxima only.
    padded = np.concatenate([[0.0], departure, [0.0]])
    local_max = (departure > padded[:-2]) & (departure >= padded[2:])
    spikes = local_max & (departure > threshold * typical) & (departure > 0.01 * peak)
    return np.flatnonzero(spikes) + 1


@dataclass(frozen=True)
class KernelReport:
    """How trustworthy a sampled kernel is, per DOF (diagonal entries).

    ``truncation``: ``max |K_ii(t)|`` for t > memory, relative to ``|K_ii(0)|``.
    ``tail``: B_ii(omega_max) relative to max B_ii (what the frequency range leaves out).
    ``suggested_memory``: shortest memory (s) after which every ``|K_ii|`` stays below
    ``tolerance`` times its K_ii(0).
    ``passivity``: the most negative eigenvalue of the damping the engine's memory
    gives (the trapezoid sum of the folded kernel, ``Re G(w)``, symmetric part)
    over the database's frequencies, relative to the largest eigenvalue of B; 0
    when the memory is passive. Negative values let slow modes grow over long
    records; a longer memory brings it towards 0. ``passivity_omega`` (rad/s) is
    where it is worst.
    """

    memory: float
    truncation: np.ndarray
    tail: np.ndarray
    suggested_memory: float
    tolerance: float
    passivity: float
    passivity_omega: float

    def __str__(self) -> str:
        worst = int(np.argmax(self.truncation))
        return (
            f"memory {self.memory:g} s: max |K(t > memory)| / |K(0)| = "
            f"{self.truncation[worst]:.2e} (DOF {worst}); B(omega_max) / max B up to "
            f"{np.max(self.tail):.2e}; K settles below {self.tolerance:g} K(0) after "
            f"{self.suggested_memory:g} s; memory damping down to "
            f"{self.passivity:.2e} of max B (at {self.passivity_omega:.3g} rad/s)"
        )


def report(
    omega: np.ndarray,
    damping: np.ndarray,
    memory: float,
    horizon: float | None = None,
    dt: float = 0.05,
    tolerance: float = 1e-2,
) -> KernelReport:
    """Checks a memory length against the kernel's decay up to ``horizon``
    (s, default 3 x memory)."""
    horizon = 3.0 * memory if horizon is None else horizon
    t = np.arange(0.0, horizon + dt / 2, dt)
    diagonal = np.einsum("wii->wi", np.asarray(damping, dtype=float))
    kernel = kernel_from_damping(omega, diagonal, t)
    scale = np.abs(kernel[0])
    scale = np.where(scale > 0, scale, 1.0)
    relative = np.abs(kernel) / scale
    past = t > memory
    truncation = relative[past].max(axis=0) if past.any() else np.zeros(diagonal.shape[1])
    above = np.flatnonzero((relative > tolerance).any(axis=1))
    settle = (
        float(t[above[-1] + 1])
        if above.size and above[-1] + 1 < t.size
        else (float(horizon) if above.size else 0.0)
    )
    peak = np.abs(diagonal).max(axis=0)
    tail = np.abs(diagonal[-1]) / np.where(peak > 0, peak, 1.0)
    passivity, where = _passivity(omega, damping, memory, dt)
    return KernelReport(float(memory), truncation, tail, settle, tolerance, passivity, where)


def _passivity(
    omega: np.ndarray, damping: np.ndarray, memory: float, dt: float
) -> tuple[float, float]:
    """Most negative eigenvalue of the engine's memory damping from 0 to the last
    frequency of ``omega`` (on a grid fine enough for the truncation's ripple, 8
    points per 2 pi / memory), relative to the largest of B, and where it is."""
    damping = np.asarray(damping, dtype=float)
    t = np.arange(round(memory / dt) + 1) * dt
    kernel = kernel_from_damping(omega, damping, t)
    if t.size >= 5:
        kernel = fold_tail(kernel, dt)
    weights = np.full(t.size, dt)
    weights[[0, -1]] = 0.5 * dt
    grid = np.linspace(0.0, omega[-1], int(np.ceil(8 * omega[-1] * memory / (2 * np.pi))) + 2)
    memory_damping = np.einsum("k,wk,kij->wij", weights, np.cos(np.outer(grid, t)), kernel)
    lowest = np.linalg.eigvalsh(0.5 * (memory_damping + memory_damping.transpose(0, 2, 1)))[:, 0]
    largest = np.linalg.eigvalsh(0.5 * (damping + damping.transpose(0, 2, 1)))[:, -1].max()
    worst = int(np.argmin(lowest))
    relative = min(float(lowest[worst]) / largest, 0.0) if largest > 0 else 0.0
    return relative, float(grid[worst])
