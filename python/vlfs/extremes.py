"""Extreme-value statistics of per-seed maxima: Gumbel and GEV fits (scipy.stats),
the most probable maximum, exceedance probabilities, return levels with
bootstrap confidence intervals, and probability-paper plots."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from .errors import InputError

LAWS = {"gumbel": stats.gumbel_r, "gev": stats.genextreme}


@dataclass(frozen=True)
class ExtremeFit:
    """A fitted law of the maximum of one record (one storm), in the data's units.

    Attributes
    ----------
    law : {"gumbel", "gev"}
        The law fitted.
    parameters : tuple of float
        Its parameters as :mod:`scipy.stats` orders them (shape first for GEV,
        then location and scale).
    sample_size : int
        The number of maxima it was fitted to.
    """

    law: str
    parameters: tuple[float, ...]
    sample_size: int

    @property
    def distribution(self) -> stats.rv_continuous:
        """The fitted law as a frozen :mod:`scipy.stats` distribution."""
        return LAWS[self.law](*self.parameters)

    def most_probable_maximum(self) -> float:
        """The mode of the maximum's law (for Gumbel, its location)."""
        if self.law == "gumbel":
            return float(self.parameters[-2])
        grid = self.distribution.ppf(np.linspace(1e-4, 1 - 1e-4, 20001))
        return float(grid[np.argmax(self.distribution.pdf(grid))])

    def exceedance(self, level: float | np.ndarray) -> np.ndarray:
        """Probability that one record's maximum exceeds ``level``."""
        return self.distribution.sf(level)

    def return_level(self, records: float | np.ndarray) -> np.ndarray:
        """The level exceeded once in ``records`` records on average."""
        return self.distribution.isf(1.0 / np.asarray(records, dtype=float))


def fit_maxima(maxima: np.ndarray, law: str = "gumbel") -> ExtremeFit:
    """Maximum-likelihood fit of a Gumbel or GEV law to per-seed maxima.

    Parameters
    ----------
    maxima : array_like
        One maximum per record (seed), at least 5, all finite.
    law : {"gumbel", "gev"}
        The law to fit.

    Returns
    -------
    ExtremeFit
        The fitted law.

    Raises
    ------
    InputError
        An unknown ``law``, or fewer than 5 finite maxima.
    """
    maxima = np.asarray(maxima, dtype=float).ravel()
    if law not in LAWS:
        raise InputError(f"law must be one of {sorted(LAWS)}, got {law!r}")
    if maxima.size < 5 or not np.all(np.isfinite(maxima)):
        raise InputError(f"an extreme-value fit needs >= 5 finite maxima, got {maxima.size}")
    return ExtremeFit(law, tuple(float(p) for p in LAWS[law].fit(maxima)), maxima.size)


def return_level_interval(
    maxima: np.ndarray,
    records: float,
    law: str = "gumbel",
    confidence: float = 0.9,
    resamples: int = 500,
    seed: int = 0,
) -> tuple[float, float, float]:
    """Return level and its confidence interval from a parametric bootstrap.

    Parameters
    ----------
    maxima : array_like
        One maximum per record (seed).
    records : float
        Return period, in records: the level exceeded once in ``records``
        records on average.
    law : {"gumbel", "gev"}
        The law to fit.
    confidence : float
        Probability covered by the interval.
    resamples : int
        Bootstrap samples, each drawn from the fit and refitted.
    seed : int
        Seed of the bootstrap's random draws.

    Returns
    -------
    level, low, high : float
        The return level of the fit and the interval's bounds.
    """
    fit = fit_maxima(maxima, law)
    rng = np.random.default_rng(seed)
    draws = fit.distribution.rvs(size=(resamples, fit.sample_size), random_state=rng)
    levels = np.array([fit_maxima(d, law).return_level(records) for d in draws])
    tail = (1 - confidence) / 2
    low, high = np.quantile(levels, [tail, 1 - tail])
    return float(fit.return_level(records)), float(low), float(high)


def plot_fit(maxima: np.ndarray, fit: ExtremeFit, path: str | Path, label: str = "maximum") -> Path:
    """Gumbel probability paper beside a histogram with the fitted density.

    The probability paper plots the reduced variate against the sorted maxima
    (Gringorten plotting positions), with the fit's line.

    Parameters
    ----------
    maxima : array_like
        One maximum per record (seed).
    fit : ExtremeFit
        The law fitted to them.
    path : path
        The PNG to write.
    label : str
        The maxima's axis label.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.sort(np.asarray(maxima, dtype=float))
    n = x.size
    position = (np.arange(1, n + 1) - 0.44) / (n + 0.12)
    fig, (paper, histogram) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    paper.plot(x, -np.log(-np.log(position)), "o", ms=3, label="seeds")
    grid = np.linspace(x[0], x[-1], 200)
    paper.plot(grid, -np.log(-np.log(fit.distribution.cdf(grid))), label=f"{fit.law} fit")
    paper.set(xlabel=label, ylabel="Gumbel reduced variate -ln(-ln F)", title="probability paper")
    paper.legend()
    histogram.hist(x, bins="auto", density=True, alpha=0.5)
    histogram.plot(grid, fit.distribution.pdf(grid))
    histogram.set(xlabel=label, ylabel="density", title=f"{n} maxima")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
