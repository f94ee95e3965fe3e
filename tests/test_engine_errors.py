"""Bad input is refused with a message naming the argument; divergence keeps what was computed."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import vlfs
from vlfs.errors import DivergenceError, InputError, SingularMatrixError
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

GOOD = dict(mass=np.eye(2), stiffness=np.eye(2), force=np.zeros((10, 2)), dt=0.1)


def call(**changes):
    args = {**GOOD, **changes}
    return vlfs.solve_cummins(
        args.pop("mass"), args.pop("stiffness"), args.pop("force"), args.pop("dt"), **args
    )


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (dict(mass=np.eye(3)), "`stiffness` must have shape (3, 3)"),
        (dict(force=np.zeros((10, 3))), "`force` must have shape (n_steps, 2)"),
        (dict(force=np.zeros((0, 2))), "`force` must have shape (n_steps, 2) with n_steps >= 1"),
        (
            dict(kernel=np.zeros((1, 2, 2))),
            "`kernel` must have shape (n_lags, 2, 2) with n_lags >= 2",
        ),
        (dict(kernel=np.zeros((5, 2, 3))), "`kernel` must have shape (n_lags, 2, 2)"),
        (dict(x0=np.zeros(3)), "`x0` must have shape (2,), got shape (3,)"),
        (
            dict(damping=np.array([[1.0, np.nan], [0.0, 1.0]])),
            "`damping` must be finite, but element [0, 1] is NaN",
        ),
        (dict(force=np.full((10, 2), np.inf)), "`force` must be finite"),
        (dict(dt=0.0), "`dt` must be finite and > 0"),
        (dict(dt=-1.0), "`dt` must be finite and > 0"),
        (
            dict(mass=np.array([[1.0, 0.5], [0.0, 1.0]])),
            "`mass` must be symmetric positive definite: mass[1, 0]",
        ),
        (dict(mass=np.diag([1.0, -1.0])), "`mass` must be symmetric positive definite"),
        (
            dict(mass=np.eye(2, dtype=np.float32)),
            "`mass` must be a float64 numpy array, got float32",
        ),
        (dict(mass=np.eye(2, dtype=np.int64)), "`mass` must be a float64 numpy array, got int64"),
        (dict(force=np.zeros((2, 10)).T), "`force` must be C-contiguous"),
        (dict(scheme="euler"), '`scheme` must be "newmark" or "generalized-alpha"'),
        (dict(gamma=0.4), "`gamma` must be finite and >= 0.5"),
        (dict(beta=0.0), "`beta` must be finite and > 0"),
        (dict(scheme="generalized-alpha", rho_inf=1.5), "`rho_inf` must be in [0, 1]"),
        (dict(rho_inf=0.5), '`rho_inf` applies to scheme="generalized-alpha"'),
        (dict(scheme="generalized-alpha", beta=0.3), '`beta` applies to scheme="newmark"'),
        (dict(scheme="rk4", gamma=0.6), '`gamma` applies to scheme="newmark", not "rk4"'),
        (
            dict(output_displacement=np.zeros((3, 2)), output_velocity=np.zeros((4, 2))),
            "`output_velocity` must have shape (n_outputs, 2)",
        ),
        (dict(x0="abc"), "`x0` must be convertible to a float64 array"),
    ],
)
def test_bad_input_names_the_argument(changes, message):
    with pytest.raises(InputError, match=re.escape(message)):
        call(**changes)


def test_input_error_is_a_value_error():
    with pytest.raises(ValueError):
        call(dt=0.0)


def test_singular_effective_matrix():
    # beta dt^2 C cancels M exactly: S = M + C dt^2 / 4 = 0.
    with pytest.raises(SingularMatrixError, match="effective matrix"):
        call(mass=np.eye(2), stiffness=-np.eye(2) / (0.25 * 0.1**2))


def test_divergence_names_step_and_time_and_keeps_the_finite_part():
    with pytest.raises(DivergenceError) as info:
        vlfs.solve_cummins(np.eye(1), -100 * np.eye(1), np.zeros((10_000, 1)), 0.1, x0=[1.0])
    err = info.value
    assert f"step {err.step} (t = {err.step * 0.1:.1f}" in str(err)
    assert err.partial.displacement.shape == (err.step, 1)
    assert np.all(np.isfinite(err.partial.displacement))
    np.testing.assert_allclose(err.partial.time, np.arange(err.step) * 0.1)


def test_lists_are_accepted_as_float_arrays():
    r = vlfs.solve_cummins([[1.0]], [[4.0]], [[0.0]] * 3, 0.1, x0=[1.0])
    assert r.displacement.shape == (3, 1)


def test_conditionally_stable_newmark_is_warned_about():
    with pytest.warns(UserWarning, match="only conditionally stable"):
        call(beta=1 / 6)


def test_conditionally_stable_newmark_in_a_scenario_is_warned_about():
    chain = Path(__file__).parent / "scenarios" / "sphere_chain.toml"
    scenario = Scenario.from_toml(chain).with_keys(
        time={"duration": 2.0, "ramp": 1.0}, solver={"scheme": "newmark", "beta": 1 / 6}
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(scenario)
    messages = [str(w.message) for w in caught]
    assert any("only conditionally stable" in m for m in messages), messages
