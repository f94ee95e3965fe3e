"""Sea states: spectra, the Longuet-Higgins random-phase model, regular waves.

A sea is a sum of regular components (exp(+i w t) convention, heading = direction
of travel counter-clockwise from +x):

    eta(x, y, t) = sum_j a_j cos(w_j t - k_j (x cos b_j + y sin b_j) + phi_j)

with ``a_j = sqrt(2 S(w_j) dw_j)``, phases uniform in [0, 2 pi) and, in the
paper's Monte Carlo choice, frequencies drawn at random inside equal bins of
[omega_min, omega_max], so the record never repeats. A seed fixes the
realisation bit for bit (numpy's PCG64).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError


def pierson_moskowitz(omega: np.ndarray, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectrum, DNV-RP-C205 (2021) eq. 3.5.5.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s).
    hs : float
        Significant wave height (m).
    tp : float
        Peak period (s).

    Returns
    -------
    numpy.ndarray
        Spectral density (m^2 s/rad) at ``omega``, 0 where ``omega <= 0``.
    """
    omega = np.asarray(omega, dtype=float)
    wp = 2 * np.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = 5 / 16 * hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (omega / wp) ** -4.0)
    return np.where(omega > 0, s, 0.0)


def jonswap(omega: np.ndarray, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectrum, DNV-RP-C205 (2021) eq. 3.5.7.

    Pierson-Moskowitz times ``gamma`` to the peak-enhancement power, normalised
    by ``1 - 0.287 ln gamma``; sigma = 0.07 below the peak, 0.09 above.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s).
    hs : float
        Significant wave height (m).
    tp : float
        Peak period (s).
    gamma : float
        Peak-enhancement factor.

    Returns
    -------
    numpy.ndarray
        Spectral density (m^2 s/rad) at ``omega``.
    """
    omega = np.asarray(omega, dtype=float)
    wp = 2 * np.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)
    return (1 - 0.287 * np.log(gamma)) * pierson_moskowitz(omega, hs, tp) * peak


def wavenumber(omega: np.ndarray, g: float, depth: float) -> np.ndarray:
    """Wavenumber ``k`` (rad/m): the solution of ``omega^2 = g k tanh(k h)``.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s).
    g : float
        Gravity (m/s^2).
    depth : float
        Water depth ``h`` (m); ``numpy.inf`` for deep water.
    """
    omega = np.asarray(omega, dtype=float)
    k = omega**2 / g
    if np.isinf(depth):
        return k
    k = np.maximum(k, omega / np.sqrt(g * depth))  # Newton from below the root converges
    for _ in range(50):  # Newton on f(k) = g k tanh(k h) - omega^2, convex in k
        t = np.tanh(k * depth)
        f = g * k * t - omega**2
        df = g * t + g * k * depth * (1 - t**2)
        step = np.divide(f, df, out=np.zeros_like(k), where=df > 0)
        k = k - step
        if np.all(np.abs(step) <= 1e-14 * np.maximum(k, 1e-300)):
            break
    return k


@dataclass(frozen=True)
class WaveComponents:
    """Regular components of a sea: ``omega`` (rad/s), ``amplitude`` (m), ``phase``
    (rad) and ``heading`` (deg), one entry each per component."""

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    heading: np.ndarray

    def complex_amplitude(self) -> np.ndarray:
        """``a_j exp(i phi_j)`` (m)."""
        return self.amplitude * np.exp(1j * self.phase)

    def elevation(
        self, x: float, y: float, t: np.ndarray, g: float = 9.81, depth: float = np.inf
    ) -> np.ndarray:
        """Wave elevation (m) at the point (x, y) (m) at times ``t`` (s)."""
        k = wavenumber(self.omega, g, depth)
        b = np.deg2rad(self.heading)
        phase = self.phase - k * (x * np.cos(b) + y * np.sin(b))
        t = np.asarray(t, dtype=float)
        return np.cos(np.outer(t, self.omega) + phase) @ self.amplitude

    def variance(self) -> float:
        """``sum a_j^2 / 2`` (m^2): the realisation's ensemble variance."""
        return float(np.sum(self.amplitude**2) / 2)


def regular_wave(
    amplitude: float, omega: float, heading: float, phase: float = 0.0
) -> WaveComponents:
    """One component: ``eta = amplitude cos(omega t + phase)`` at the origin."""
    return WaveComponents(
        np.array([omega], dtype=float),
        np.array([amplitude], dtype=float),
        np.array([phase], dtype=float),
        np.array([heading], dtype=float),
    )


def spreading_directions(rng: np.random.Generator, n: int, mean: float, s: float) -> np.ndarray:
    """``n`` headings (deg) drawn from the cos-2s law ``D(b) ~ cos^(2s)((b - mean) / 2)``."""
    grid = np.linspace(-np.pi, np.pi, 4001)
    density = np.cos(grid / 2) ** (2 * s)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))])
    cdf /= cdf[-1]
    return mean + np.rad2deg(np.interp(rng.random(n), cdf, grid))


FREQUENCY_CHOICES = ("random", "centres", "equal-energy")


def irregular_sea(
    spectrum: str,
    hs: float,
    tp: float,
    *,
    heading: float,
    omega_min: float,
    omega_max: float,
    components: int,
    seed: int | np.random.SeedSequence,
    gamma: float = 3.3,
    frequencies: str = "random",
    spreading: float | None = None,
) -> WaveComponents:
    """A Longuet-Higgins realisation of a JONSWAP or Pierson-Moskowitz sea.

    Parameters
    ----------
    spectrum : {"jonswap", "pm"}
        The spectrum: JONSWAP or Pierson-Moskowitz.
    hs : float
        Significant wave height (m).
    tp : float
        Peak period (s).
    heading : float
        Direction the waves travel to (deg, counter-clockwise from +x); the mean
        direction with ``spreading``.
    omega_min, omega_max : float
        Frequency range of the components (rad/s).
    components : int
        Number of components.
    seed : int or numpy.random.SeedSequence
        Seed of numpy's PCG64, which fixes the realisation bit for bit.
    gamma : float
        JONSWAP peak-enhancement factor.
    frequencies : {"random", "centres", "equal-energy"}
        ``"random"``: one frequency uniformly inside each of ``components`` equal
        bins, its amplitude from the spectrum there and the bin width;
        ``"centres"``: the bin centres (the record repeats after 2 pi / dw);
        ``"equal-energy"``: bins of equal spectral energy, each component at the
        bin's energy median, all with amplitude ``sqrt(2 m0 / N)``.
    spreading : float, optional
        The ``s`` of a cos-2s short-crested sea (each component gets its own
        direction drawn from the law); ``None`` for long-crested waves.

    Returns
    -------
    WaveComponents
        The components' frequencies, amplitudes, phases and headings.

    Raises
    ------
    InputError
        An unknown ``spectrum`` or ``frequencies``, a non-positive ``hs``, ``tp``,
        ``omega_min`` or ``gamma``, ``omega_max <= omega_min``, or a
        ``components`` that is not a positive integer.
    """
    if spectrum not in ("jonswap", "pm"):
        raise InputError(f'spectrum must be "jonswap" or "pm", got {spectrum!r}')
    if frequencies not in FREQUENCY_CHOICES:
        raise InputError(f"frequencies must be one of {FREQUENCY_CHOICES}, got {frequencies!r}")
    for name, value in (("hs", hs), ("tp", tp), ("omega_min", omega_min), ("gamma", gamma)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{name} must be finite and > 0, got {value!r}")
    if not omega_max > omega_min:
        raise InputError(f"omega_max ({omega_max}) must exceed omega_min ({omega_min})")
    if not (isinstance(components, (int, np.integer)) and components >= 1):
        raise InputError(f"components must be a positive integer, got {components!r}")

    def density(w: np.ndarray) -> np.ndarray:
        return jonswap(w, hs, tp, gamma) if spectrum == "jonswap" else pierson_moskowitz(w, hs, tp)

    rng = np.random.default_rng(seed)
    edges = np.linspace(omega_min, omega_max, components + 1)
    width = np.diff(edges)
    if frequencies == "equal-energy":
        fine = np.linspace(omega_min, omega_max, 200 * components + 1)
        s = density(fine)
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(fine))])
        m0 = cumulative[-1]
        omega = np.interp((np.arange(components) + 0.5) / components * m0, cumulative, fine)
        amplitude = np.full(components, np.sqrt(2 * m0 / components))
    else:
        if frequencies == "random":
            omega = edges[:-1] + rng.random(components) * width
        else:
            omega = edges[:-1] + 0.5 * width
        amplitude = np.sqrt(2 * density(omega) * width)
    phase = rng.random(components) * 2 * np.pi
    headings = (
        np.full(components, float(heading))
        if spreading is None
        else spreading_directions(rng, components, float(heading), float(spreading))
    )
    return WaveComponents(omega, amplitude, phase, headings)
