"""Extreme-value statistics of per-seed maxima: Gumbel and GEV fits (scipy.stats),
the most probable maximum, exceedance probabilities, return levels with
bootstrap confidence intervals, and probability-paper plots."""

from __future__ import annotations

from collections.abc import Callable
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
        """The level exceeded once in ``records`` records on average (``records >= 1``)."""
        return self.distribution.isf(1.0 / _records(records))


def _records(records: float | np.ndarray) -> np.ndarray:
    """A return period, in records, checked: at least one record, finite."""
    value = np.asarray(records, dtype=float)
    if not np.all(np.isfinite(value) & (value >= 1.0)):
        raise InputError(
            f"a return period must be at least 1 record (the level exceeded once in that "
            f"many records), got {records!r}"
        )
    return value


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


def gev_log_likelihood(theta: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Log-likelihood of GEV laws at rows of ``theta`` = (c, location, log scale), c
    the shape as :data:`scipy.stats.genextreme` takes it, of the rows of ``x``
    (``-inf`` where a maximum is outside a law's support); the Gumbel law at c = 0."""
    c, location, log_scale = theta[:, :1], theta[:, 1:2], theta[:, 2:3]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        z = (x - location) / np.exp(log_scale)
        small = np.abs(c) < 1e-10
        t = np.where(small, -z, np.log1p(-c * z) / np.where(small, 1.0, c))
        each = -log_scale + (1.0 - c) * t - np.exp(t)
        total = np.where(np.isfinite(each), each, -np.inf).sum(axis=1)
    return np.where(np.isnan(total), -np.inf, total)


def gev_fits(x: np.ndarray, start: tuple[float, float, float]) -> np.ndarray:
    """Maximum-likelihood GEV parameters (c, location, scale) of every row of ``x`` at
    once, from ``start`` (:func:`gev_newton`): the refits of a bootstrap, whose
    samples are drawn from the law ``start`` is."""
    return gev_newton(x, np.tile(start, (len(x), 1)), start[2])


def _log_scale(parameters: np.ndarray) -> np.ndarray:
    """(c, location, scale) rows as (c, location, log scale)."""
    return np.column_stack([parameters[:, 0], parameters[:, 1], np.log(parameters[:, 2])])


def gev_newton(x: np.ndarray, start: np.ndarray, typical_scale: float) -> np.ndarray:
    """Maximum-likelihood GEV parameters (c, location, scale) of every row of ``x``
    from the rows of ``start``, by Newton's method with derivatives by central
    differences (steps of 1e-5, in location 1e-5 ``typical_scale``) and a step halved
    until the likelihood grows; rows that do not converge in 100 iterations are
    fitted by :mod:`scipy.stats` instead."""
    rows = x.shape[0]
    theta = _log_scale(start)
    h = np.array([1e-5, 1e-5 * max(typical_scale, 1e-300), 1e-5])
    done = np.zeros(rows, dtype=bool)
    best = gev_log_likelihood(theta, x)
    with np.errstate(invalid="ignore", over="ignore"):  # -inf outside a law's support
        _newton_steps(x, theta, best, done, h)
    fits = np.column_stack([theta[:, 0], theta[:, 1], np.exp(theta[:, 2])])
    for k in np.flatnonzero(~done | ~np.isfinite(best)):
        fits[k] = stats.genextreme.fit(x[k])
    return fits


def _newton_steps(
    x: np.ndarray, theta: np.ndarray, best: np.ndarray, done: np.ndarray, h: np.ndarray
) -> None:
    """Up to 100 damped Newton steps of the rows of ``theta`` (updated in place with
    their log-likelihoods ``best``) that are not ``done``; ``done`` marks those that
    converged or can climb no further."""
    for _ in range(100):
        active = ~done
        if not active.any():
            break
        t, xs = theta[active], x[active]
        gradient = np.empty((t.shape[0], 3))
        hessian = np.empty((t.shape[0], 3, 3))
        f0 = best[active]
        shifted = {}
        for i in range(3):
            for sign in (1, -1):
                step = t.copy()
                step[:, i] += sign * h[i]
                shifted[i, sign] = gev_log_likelihood(step, xs)
            gradient[:, i] = (shifted[i, 1] - shifted[i, -1]) / (2 * h[i])
            hessian[:, i, i] = (shifted[i, 1] - 2 * f0 + shifted[i, -1]) / h[i] ** 2
        for i in range(3):
            for j in range(i + 1, 3):
                corners = []
                for si, sj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                    step = t.copy()
                    step[:, i] += si * h[i]
                    step[:, j] += sj * h[j]
                    corners.append(gev_log_likelihood(step, xs))
                mixed = (corners[0] - corners[1] - corners[2] + corners[3]) / (4 * h[i] * h[j])
                hessian[:, i, j] = hessian[:, j, i] = mixed
        with np.errstate(all="ignore"):
            newton = -np.linalg.solve(hessian, gradient[:, :, None])[:, :, 0]

        ascent = np.all(np.isfinite(newton), axis=1) & (np.sum(newton * gradient, axis=1) > 0)
        direction = np.where(ascent[:, None], newton, gradient * 1e-3)
        accepted = np.zeros(t.shape[0], dtype=bool)
        trial_value = f0.copy()
        trial = t.copy()
        for halving in range(40):
            waiting = np.flatnonzero(~accepted)
            if waiting.size == 0:
                break
            candidate = t[waiting] + 0.5**halving * direction[waiting]
            value = gev_log_likelihood(candidate, xs[waiting])
            better = (value >= f0[waiting]) & np.isfinite(value)
            trial[waiting[better]], trial_value[waiting[better]] = candidate[better], value[better]
            accepted[waiting[better]] = True
        moved = np.max(np.abs(trial - t) / (1.0 + np.abs(t)), axis=1)
        index = np.flatnonzero(active)
        theta[index], best[index] = trial, trial_value
        done[index] = (moved < 1e-11) | ~accepted


def return_level_interval(
    maxima: np.ndarray,
    records: float,
    law: str = "gumbel",
    confidence: float = 0.9,
    resamples: int = 500,
    seed: int = 0,
    progress: Callable[[int], object] | None = None,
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
        Bootstrap samples, each drawn from the fit and refitted (a GEV's all at
        once, :func:`gev_fits`), at least 10.
    seed : int
        Seed of the bootstrap's random draws.
    progress : callable, optional
        Called with the number of refits when they are done.

    Returns
    -------
    level, low, high : float
        The return level of the fit and the interval's bounds.
    """
    period = _records(records)
    if (
        isinstance(resamples, bool)
        or not isinstance(resamples, (int, np.integer))
        or resamples < 10
    ):
        raise InputError(f"resamples must be an integer >= 10, got {resamples!r}")
    fit = fit_maxima(maxima, law)
    rng = np.random.default_rng(seed)
    draws = fit.distribution.rvs(size=(resamples, fit.sample_size), random_state=rng)
    if law == "gev":
        (c, location, scale) = fit.parameters
        parameters = gev_fits(draws, (c, location, scale))
    else:
        parameters = np.array([LAWS[law].fit(d) for d in draws])
    levels = LAWS[law](*parameters.T).isf(1.0 / period)
    if progress is not None:
        progress(resamples)
    tail = (1 - confidence) / 2
    low, high = np.quantile(levels, [tail, 1 - tail])
    return float(fit.return_level(period)), float(low), float(high)


def plot_fit(
    maxima: np.ndarray,
    fit: ExtremeFit,
    path: str | Path,
    label: str = "maximum",
    title: str | None = None,
) -> Path:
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
    title : str, optional
        The figure's title (e.g. the heading and case).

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
    if title is not None:
        fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
