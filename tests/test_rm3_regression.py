"""WEC-Sim's regression case regularCIC (RM3, two bodies, regular waves), reproduced.

The stored result is WEC-Sim's own (tests/data/wecsim-rm3-regularCIC, Apache 2.0);
the case is written as tests/scenarios/rm3_regular_cic.toml, with WEC-Sim's solver
(ode4: vlfs's scheme "rk4").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from vlfs.frequency import rao
from vlfs.scenario import Scenario
from vlfs.simulate import simulate

HERE = Path(__file__).parent
SCENARIO = HERE / "scenarios" / "rm3_regular_cic.toml"
OMEGA = 2 * np.pi / 8.0
# Steady amplitudes of WEC-Sim's stored heave (data README: fit over t >= 150 s).
WECSIM_AMPLITUDE = {"float": 0.97825, "spar": 0.12518}


def heave(scheme: str, dt: float) -> np.ndarray:
    """Both bodies' heave (time, body) with ``scheme`` at ``dt``."""
    scenario = Scenario.from_toml(SCENARIO).with_keys(solver={"scheme": scheme}, time={"dt": dt})
    return simulate(scenario).motion.sel(dof="heave").values


@pytest.fixture(scope="module")
def run():
    """The case as written: WEC-Sim's scheme, rk4."""
    scenario = Scenario.from_toml(SCENARIO)
    return scenario, simulate(scenario)


@pytest.fixture(scope="module")
def implicit():
    """The case with vlfs's default scheme, Newmark."""
    scenario = Scenario.from_toml(SCENARIO).with_keys(solver={"scheme": "newmark"})
    return scenario, simulate(scenario)


def wecsim_heave(body: str) -> tuple[np.ndarray, np.ndarray]:
    name = {"float": "body1_float", "spar": "body2_spar"}[body]
    table = np.loadtxt(
        HERE / "data" / "wecsim-rm3-regularCIC" / f"{name}.csv", delimiter=",", skiprows=1
    )
    return table[:, 0], table[:, 3] - table[0, 3]


def worst_difference(run, body: str) -> float:
    _, data = run
    t, z = wecsim_heave(body)
    ours = data.motion.sel(module=body, dof="heave").values
    np.testing.assert_allclose(data.time.values, t, atol=1e-9)
    return float(np.max(np.abs(ours - z)))


@pytest.mark.parametrize("body", ["float", "spar"])
def test_heave_stays_within_1_percent_of_wecsim_over_the_whole_record(run, body):
    assert worst_difference(run, body) < 0.01 * WECSIM_AMPLITUDE[body]


def test_the_implicit_scheme_keeps_the_float_within_1_percent_of_wecsim(implicit):
    # The spar departs by up to 1.3% of its amplitude: WEC-Sim's O(dt) error at
    # dt = 0.1 s, as the convergence test below shows.
    assert worst_difference(implicit, "float") < 0.01 * WECSIM_AMPLITUDE["float"]


def test_steady_state_matches_the_frequency_domain_solution_of_the_same_case(implicit):
    scenario, data = implicit
    t = data.time.values
    keep = t >= 150.0
    basis = np.column_stack([np.cos(OMEGA * t[keep]), np.sin(OMEGA * t[keep]), np.ones(keep.sum())])
    response = rao(scenario, [OMEGA]).motion.sel(dof="heave").values[0] * 1.25  # H / 2
    for k, body in enumerate(("float", "spar")):
        coef, *_ = np.linalg.lstsq(
            basis, data.motion.sel(module=body, dof="heave").values[keep], rcond=None
        )
        assert np.hypot(coef[0], coef[1]) == pytest.approx(abs(response[k]), rel=0.002)


def test_wecsims_scheme_converges_at_first_order_to_the_implicit_solution(run, implicit):
    # Newmark at dt = 0.0125 s is the converged solution (at 0.1 s it is within
    # 0.25% of it); rk4 with the held convolution approaches it at first order,
    # so the gap between vlfs's default and WEC-Sim is WEC-Sim's discretisation
    # error at dt = 0.1 s.
    converged = heave("newmark", 0.0125)[::8]
    ours = implicit[1].motion.sel(dof="heave").values
    for k, body in enumerate(("float", "spar")):
        assert np.max(np.abs(ours[:, k] - converged[:, k])) < 0.0025 * WECSIM_AMPLITUDE[body]
    coarse = run[1].motion.sel(dof="heave").values
    gaps = [np.max(np.abs(coarse - converged))]
    for dt in (0.05, 0.025):
        gaps.append(np.max(np.abs(heave("rk4", dt)[:: round(0.1 / dt)] - converged)))
    orders = np.log2(np.array(gaps[:-1]) / np.array(gaps[1:]))
    assert np.all(np.abs(orders - 1.0) < 0.15), (gaps, orders)
