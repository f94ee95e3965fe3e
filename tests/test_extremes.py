"""Extreme-value fits recover known laws."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from vlfs.errors import InputError
from vlfs.extremes import fit_maxima, gev_fits, plot_fit, return_level_interval


def test_gumbel_fit_recovers_a_known_law():
    loc, scale = 60e6, 4e6
    maxima = stats.gumbel_r(loc, scale).rvs(size=4000, random_state=np.random.default_rng(1))
    fit = fit_maxima(maxima)
    assert fit.parameters[0] == pytest.approx(loc, rel=0.005)
    assert fit.parameters[1] == pytest.approx(scale, rel=0.03)
    assert fit.most_probable_maximum() == pytest.approx(loc, rel=0.005)
    # Return level of 100 records: loc - scale ln(-ln(1 - 1/100)).
    assert fit.return_level(100) == pytest.approx(loc - scale * np.log(-np.log(0.99)), rel=0.005)
    assert fit.exceedance(fit.return_level(100)) == pytest.approx(0.01, rel=1e-9)


def test_gev_fit_and_its_mode_on_gumbel_data_is_close_to_gumbel():
    maxima = stats.gumbel_r(10.0, 2.0).rvs(size=3000, random_state=np.random.default_rng(2))
    fit = fit_maxima(maxima, "gev")
    assert abs(fit.parameters[0]) < 0.05  # shape ~ 0 for Gumbel data
    assert fit.most_probable_maximum() == pytest.approx(10.0, rel=0.02)


def test_return_level_interval_covers_the_truth():
    truth = stats.gumbel_r(5.0, 1.0)
    maxima = truth.rvs(size=200, random_state=np.random.default_rng(3))
    level, low, high = return_level_interval(maxima, 50, resamples=300)
    assert low < truth.isf(1 / 50) < high and low < level < high


def test_plot_and_bad_input(tmp_path):
    maxima = stats.gumbel_r(5.0, 1.0).rvs(size=50, random_state=np.random.default_rng(4))
    path = plot_fit(maxima, fit_maxima(maxima), tmp_path / "fit.png")
    assert path.stat().st_size > 10_000
    with pytest.raises(InputError, match=">= 5 finite maxima"):
        fit_maxima([1.0, 2.0])
    with pytest.raises(InputError, match="law must be one of"):
        fit_maxima(maxima, "weibull")


def test_the_vectorised_gev_refits_are_maximum_likelihood_fits():
    # Samples of 64 from a GEV: each refit's likelihood is scipy's own fit's or
    # better (to 1e-9 of a unit), and its parameters scipy's to 1e-4.
    law = stats.genextreme(0.1, 60.0, 5.0)
    draws = law.rvs(size=(40, 64), random_state=np.random.default_rng(5))
    mine = gev_fits(draws, (0.1, 60.0, 5.0))
    theirs = np.array([stats.genextreme.fit(d) for d in draws])
    for m, t, d in zip(mine, theirs, draws, strict=True):
        assert stats.genextreme.nnlf(m, d) <= stats.genextreme.nnlf(t, d) + 1e-9
        assert np.allclose(m, t, rtol=1e-4, atol=1e-4)


def test_a_gev_return_level_interval_covers_the_truth():
    truth = stats.genextreme(0.1, 60.0, 5.0)
    maxima = truth.rvs(size=200, random_state=np.random.default_rng(6))
    level, low, high = return_level_interval(maxima, 50, "gev", resamples=200)
    assert low < truth.isf(1 / 50) < high and low < level < high


def test_return_periods_under_one_record_and_too_few_refits_are_refused():
    maxima = stats.gumbel_r(5.0, 1.0).rvs(size=50, random_state=np.random.default_rng(4))
    for records in (0.0, -3.0, 0.5, np.nan):
        with pytest.raises(InputError, match="at least 1 record"):
            return_level_interval(maxima, records)
    with pytest.raises(InputError, match="resamples must be an integer >= 10"):
        return_level_interval(maxima, 100, resamples=3)
