"""The key cross-check: time-domain steady state against the frequency-domain RAO."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from vlfs.frequency import rao
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

CHAIN = Path(__file__).parent / "scenarios" / "sphere_chain.toml"


def steady_amplitude(t: np.ndarray, signal: np.ndarray, omega: float, after: float) -> np.ndarray:
    """Amplitude of the omega-harmonic of ``signal`` (time on axis 0) by a least-squares
    fit of a cos + b sin + c over ``t > after``."""
    keep = t > after
    basis = np.column_stack([np.cos(omega * t[keep]), np.sin(omega * t[keep]), np.ones(keep.sum())])
    coef, *_ = np.linalg.lstsq(basis, signal[keep].reshape(keep.sum(), -1), rcond=None)
    return np.hypot(coef[0], coef[1]).reshape(signal.shape[1:])


def compare(omega: float, radiation: str = "database", dt: float | None = None):
    scenario = Scenario.from_toml(CHAIN).with_keys(sea={"omega": omega})
    if dt is not None:
        scenario = scenario.with_keys(time={"dt": dt})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the file's NaN low frequencies
        time_domain = simulate(scenario)
        frequency_domain = rao(scenario, [omega], radiation=radiation)
    t = time_domain.time.values
    motion = steady_amplitude(t, time_domain.motion.values, omega, after=250.0)
    loads = steady_amplitude(t, time_domain.connector_force.values, omega, after=250.0)
    return (
        motion / np.abs(frequency_domain.motion.values[0]) - 1,
        loads / np.abs(frequency_domain.connector_force.values[0]) - 1,
    )


@pytest.mark.parametrize("omega", [0.6, 0.9, 1.6])
def test_time_domain_steady_state_matches_the_rao_on_an_oblique_three_module_chain(omega):
    motion, loads = compare(omega)
    # Every DOF has restoring here (hydrostatics, connectors, moorings).
    assert np.max(np.abs(motion)) < 0.02, motion
    assert np.max(np.abs(loads)) < 0.02, loads


def test_near_a_resonance_the_stepper_converges_to_its_own_frequency_response():
    # At 1.2 rad/s a lightly damped mode amplifies the 0.1% by which the fitted
    # A_inf leaves the file's A(w) (heave) into ~1.4% on module C's yaw; against
    # the frequency response of the time domain's own kernel, the stepper's
    # error falls with dt (Newmark's frequency warping, (w dt)^2 / 12).
    errors = [
        np.max(np.abs(np.concatenate(compare(1.2, "kernel", dt)[0:2], axis=None)))
        for dt in (0.05, 0.025)
    ]
    assert errors[1] < 0.005
    assert errors[1] < errors[0] / 3
