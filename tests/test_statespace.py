"""State-space radiation: realisations of known kernels, in the stepper."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import vlfs
from scipy.linalg import expm
from vlfs.errors import InputError
from vlfs.hydro.passivity import PassivityError
from vlfs.hydro.retardation import kernel_from_damping
from vlfs.hydro.statespace import DEFAULT_TOLERANCE, fit_kernel, read_ss
from vlfs.hydro.wamit import read_wamit_1
from vlfs.montecarlo import montecarlo
from vlfs.radiation import fitted, radiation_fit
from vlfs.scenario import Scenario
from vlfs.scenario_model import model_arrays
from vlfs.simulate import simulate


def test_an_exponential_kernel_is_found_to_be_one_state():
    dt, lags = 0.05, 801
    t = np.arange(lags) * dt
    kernel = (1.5 * np.exp(-0.8 * t))[:, None, None]
    fit = fit_kernel(kernel, dt, tolerance=1e-6)
    assert fit.orders == (1,) and fit.error <= 1e-6
    assert fit.a[0, 0] == pytest.approx(np.exp(-0.8 * dt), rel=1e-9)


def test_a_damped_oscillating_two_dof_kernel_is_fitted_to_tolerance():
    dt, lags = 0.05, 1201
    t = np.arange(lags) * dt
    shape = np.array([[2.0, 0.5], [0.5, 1.0]])
    kernel = (np.exp(-0.3 * t) * np.cos(1.1 * t))[:, None, None] * shape
    fit = fit_kernel(kernel, dt, tolerance=1e-3)
    # one 2-state block per entry, the symmetric K_01 = K_10 fitted once and used twice
    assert fit.error <= 1e-3 and fit.orders == (2, 2, 2, 2)
    assert fit.blocks == ((0, 0), (0, 1), (1, 0), (1, 1))
    markov = fit.markov(lags - 1)
    assert np.max(np.abs(markov - dt * kernel[1:])) <= 1e-3 * dt * 2.0


def test_a_fit_is_the_same_in_every_run():
    # A campaign's fingerprint (checkpoint resume) and its seeds' bitwise results
    # hold the fit: refitting the same kernel must give the same arrays. (The
    # Lanczos iteration of the Hankel eigenpairs starts from a random vector
    # unless given one.)
    dt, lags = 0.05, 1201
    t = np.arange(lags) * dt
    shape = np.array([[2.0, 0.5], [0.5, 1.0]])
    kernel = sum(
        np.exp(-r * t)[:, None, None] * np.cos(w * t)[:, None, None] * shape**p
        for r, w, p in ((0.3, 1.1, 1), (0.15, 0.4, 2), (0.8, 2.5, 3))
    )
    first, second = (fit_kernel(kernel, dt, tolerance=1e-3) for _ in range(2))
    assert first.states > 4
    for name in ("a", "b", "c"):
        assert getattr(first, name).tobytes() == getattr(second, name).tobytes(), name


def test_a_memory_no_residue_correction_makes_passive_is_refused_naming_the_key(monkeypatch):
    # K_0 < 0 and one real pole p: raising the damping at w = 0 (response
    # 1 / (1 - p) > 0) lowers it at pi / dt (-1 / (1 + p)), and both are negative.
    dt = 0.05
    kernel = np.exp(-np.arange(401) * dt)
    kernel[0] = -1.0
    with pytest.raises(PassivityError, match="no correction of the residues"):
        fit_kernel(kernel[:, None, None], dt)
    assert fit_kernel(kernel[:, None, None], dt, passive=False).states == 1

    def unfixable(*args, **kwargs):
        raise PassivityError("no correction of the residues makes the memory passive")

    monkeypatch.setattr(sys.modules["vlfs.radiation"], "fit_kernel", unfixable)
    fitted.cache_clear()
    monkeypatch.setenv("VLFS_CACHE_DIR", "off")  # an earlier test's fit is not read back
    scenario = paper(0.0, "state-space")
    kernel = model_arrays(scenario.structure(), scenario)["kernel"]
    with pytest.raises(InputError, match=r"paper.toml: \[solver\] state_space_passive: no corr"):
        radiation_fit(scenario, kernel)


def test_state_space_run_matches_the_augmented_state_solution():
    m, k, c, a, dt = 1.0, 4.0, 1.5, 0.8, 2e-3
    steps, lags = 5001, int(40.0 / dt) + 1
    kernel = (c * np.exp(-a * np.arange(lags) * dt))[:, None, None]
    fit = fit_kernel(kernel, dt, tolerance=1e-8)
    r = vlfs.solve_cummins(
        np.array([[m]]),
        np.array([[k]]),
        np.zeros((steps, 1)),
        dt,
        kernel=kernel,
        x0=np.ones(1),
        state_space=fit,
    )
    system = np.array([[0.0, 1.0, 0.0], [-k / m, 0.0, -1.0 / m], [0.0, c, -a]])
    exact = np.array([(expm(system * t) @ [1.0, 0.0, 0.0])[0] for t in r.time[::50]])
    assert np.max(np.abs(r.displacement[::50, 0] - exact)) < 1e-4


def test_bad_state_space_input():
    with pytest.raises(InputError, match=r"kernel must be \(n_lags >= 8, n, n\)"):
        fit_kernel(np.zeros((3, 2, 2)), 0.1)
    fit = fit_kernel((np.exp(-np.arange(50) * 0.1))[:, None, None], 0.1, tolerance=1e-2)
    with pytest.raises(InputError, match="state_space_b"):
        vlfs.solve_cummins(
            np.eye(2), np.eye(2), np.zeros((5, 2)), 0.1, kernel=np.ones((3, 2, 2)), state_space=fit
        )


def test_a_starting_velocity_takes_the_trapezoid_half_weight_as_in_the_convolution():
    dt, lags = 0.01, 4001
    kernel = (1.5 * np.exp(-0.8 * np.arange(lags) * dt))[:, None, None]
    fit = fit_kernel(kernel, dt, tolerance=1e-8)
    args = (np.array([[1.0]]), np.array([[4.0]]), np.zeros((3000, 1)), dt)
    exact = vlfs.solve_cummins(*args, kernel=kernel, v0=np.ones(1))
    fitted = vlfs.solve_cummins(*args, kernel=kernel, v0=np.ones(1), state_space=fit)
    scale = np.max(np.abs(exact.displacement))
    assert np.max(np.abs(fitted.displacement - exact.displacement)) < 1e-6 * scale


# --- the paper's example: state-space radiation against the exact convolution -------------

PAPER = Path(__file__).parents[1] / "examples" / "paper.toml"


def paper(heading: float, radiation: str, impacts: bool = True) -> Scenario:
    text = PAPER.read_text().replace("[solver]\n", f'[solver]\nradiation = "{radiation}"\n', 1)
    scenario = Scenario.from_text(text, folder=PAPER.parent, source=str(PAPER))
    scenario = scenario.with_heading(heading)
    return scenario if impacts else scenario.without_impacts()


def rms_difference(exact: np.ndarray, fitted: np.ndarray, negligible: float = 1e-3) -> np.ndarray:
    """Per connector and direction: RMS over the record of ``fitted - exact`` over the
    RMS of ``exact``; NaN where the exact load's RMS is below ``negligible`` times the
    largest RMS of all connectors and directions (e.g. y at 0 deg without impacts,
    round-off only)."""
    rms = np.sqrt(np.mean(exact**2, axis=0))
    difference = np.sqrt(np.mean((fitted - exact) ** 2, axis=0))
    return np.where(rms > negligible * rms.max(), difference / np.where(rms > 0, rms, 1.0), np.nan)


@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
@pytest.mark.parametrize("impacts", [True, False])
@pytest.mark.parametrize("heading", [0.0, 75.0])
def test_paper_connector_loads_with_state_space_radiation_are_within_one_percent(heading, impacts):
    exact = simulate(paper(heading, "convolution", impacts))
    fitted = simulate(paper(heading, "state-space", impacts))
    assert exact.attrs["radiation"] == "convolution"
    assert fitted.attrs["radiation"] == "state-space"
    # the fit's own error (to the tolerance) is checked with the fit below; the
    # passivity correction then adds to it what the attributes report
    assert 0.0 < fitted.attrs["state_space_correction"] < 0.01
    relative = rms_difference(exact.connector_force.values, fitted.connector_force.values)
    assert np.count_nonzero(np.isfinite(relative)) >= (24 if impacts or heading else 16)
    assert np.nanmax(relative) < 0.01, relative
    # the restored motions (heave, roll, pitch) too; surge, sway and yaw, held only by
    # the connectors, drift slowly (the unmoored chain) and differ more: 1.3% at 75 deg
    motion = rms_difference(exact.motion.values, fitted.motion.values)[:, 2:5]
    assert np.nanmax(motion) < 0.01


@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_the_paper_module_fit_is_modal_with_its_orders_per_entry():
    scenario = paper(0.0, "state-space")
    kernel = model_arrays(scenario.structure(), scenario)["kernel"]
    fit = radiation_fit(scenario, kernel)
    assert fit is not None and fit.states > 0
    assert sum(fit.orders) == fit.states and len(fit.blocks) == len(fit.orders)
    # five identical uncoupled modules: the same blocks for each, none across modules
    per_module = fit.states // 5
    assert fit.states == 5 * per_module
    assert all(out // 6 == into // 6 for out, into in fit.blocks)
    # a is block diagonal with 1 x 1 and 2 x 2 blocks, every pole inside the unit circle
    off = fit.a.copy()
    k, modes = 0, 0
    while k < fit.states:
        size = 2 if k + 1 < fit.states and fit.a[k + 1, k] != 0.0 else 1
        block = fit.a[k : k + size, k : k + size]
        assert np.max(np.abs(np.linalg.eigvals(block))) < 1.0
        off[k : k + size, k : k + size] = 0.0
        k, modes = k + size, modes + 1
    assert not off.any()
    # each mode is driven by one input DOF (b: a single 1 per mode) and read by one output
    assert np.count_nonzero(fit.b) == modes and np.all(np.count_nonzero(fit.b, axis=1) <= 1)
    assert np.all(np.count_nonzero(fit.c, axis=0) <= 1)
    # the Markov parameters reproduce the kernel to about the frequency tolerance
    assert fit.kernel_error < 5 * DEFAULT_TOLERANCE


def memory_damping(fit, kernel: np.ndarray, dt: float, states: int, points: int) -> np.ndarray:
    """The engine's memory damping ``dt/2 K_0 + Re c (zI - a)^-1 b`` of the first
    ``states`` states (one module, its DOFs the first 6) on ``points`` frequencies
    from 0 to pi / dt, each DOF scaled by its largest damping: from ``a``, ``b``,
    ``c`` alone, through the eigenvalues of ``a``."""
    a, b, c = fit.a[:states, :states], fit.b[:states, :6], fit.c[:6, :states]
    mu, v = np.linalg.eig(a)
    left, right = c @ v, np.linalg.solve(v, b)
    z = np.exp(1j * np.linspace(0.0, np.pi, points))
    g = np.einsum("im,tm,mj->tij", left, 1.0 / (z[:, None] - mu[None, :]), right).real
    p = 0.5 * dt * kernel[0, :6, :6] + g
    p = 0.5 * (p + p.transpose(0, 2, 1))
    size = np.sqrt(np.einsum("tii->ti", p).max(axis=0))
    return p / np.outer(size, size)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_the_paper_module_fit_is_made_passive_by_a_small_correction():
    # The per-entry fit within its tolerance of each entry's peak leaves the memory's damping
    # negative at some frequencies (as is the truncated kernel's); the correction
    # makes it positive semi-definite everywhere (checked on a grid 4x finer than
    # the one it was enforced on) while moving no entry by more than 1% of its peak.
    scenario = paper(0.0, "state-space")
    kernel = model_arrays(scenario.structure(), scenario)["kernel"][:, :6, :6]
    dt = scenario.time.dt
    points = 4 * 16 * kernel.shape[0]
    raw = fit_kernel(kernel, dt, passive=False)
    passive = fit_kernel(kernel, dt)
    assert raw.correction == 0.0 and 0.0 < passive.correction < 0.01
    assert raw.error <= DEFAULT_TOLERANCE  # the order selection's promise
    assert passive.states == raw.states
    lowest_raw = np.linalg.eigvalsh(memory_damping(raw, kernel, dt, raw.states, points))[:, 0]
    lowest = np.linalg.eigvalsh(memory_damping(passive, kernel, dt, passive.states, points))[:, 0]
    assert lowest_raw.min() < -1e-4
    assert lowest.min() > -1e-9, lowest.min()


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_a_three_hour_oblique_storm_with_state_space_radiation_stays_stationary():
    # Without the passivity correction a slow mode of the unmoored chain (0.08
    # rad/s) grows in a 3-hour storm at 75 deg and, with a fit to 5e-3, C1's x load
    # ends 25% up on its first hour; with it the loads keep their level.
    scenario = paper(75.0, "state-space", impacts=False)
    # the default's closer fit grows less
    scenario = scenario.with_keys(solver={"state_space_tolerance": 5e-3})
    hour = round(3600.0 / scenario.time.dt)
    growth = {}
    for passive in (True, False):
        case = scenario.with_keys(solver={"state_space_passive": passive})
        data = montecarlo(case, [0], duration=3 * 3600.0, histories=[0], progress=False)
        load = data.connector_force.sel(history_seed=0, connector="C1").values
        growth[passive] = load[-hour:].std(axis=0) / load[400:hour].std(axis=0) - 1
    assert np.all(np.abs(growth[True]) < 0.03), growth[True]
    assert np.max(growth[False]) > 0.1, growth[False]


@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_ten_minutes_of_head_seas_keep_the_x_loads_within_one_percent():
    # The x loads at 0 deg follow the chain's slow surge, which the low-frequency
    # memory sets: a tolerance of 5e-3 leaves them 4.5% off over 600 s; the
    # default keeps them within 1%.
    exact = montecarlo(
        paper(0.0, "convolution", False), [0], duration=600.0, histories=[0], progress=False
    )
    loads = {}
    for tolerance in (DEFAULT_TOLERANCE, 5e-3):
        scenario = paper(0.0, "state-space", False).with_keys(
            solver={"state_space_tolerance": tolerance}
        )
        fitted = montecarlo(scenario, [0], duration=600.0, histories=[0], progress=False)
        loads[tolerance] = fitted.connector_force.sel(history_seed=0).values
    reference = exact.connector_force.sel(history_seed=0).values
    worst = {k: np.nanmax(rms_difference(reference, v)[:, 0]) for k, v in loads.items()}
    assert worst[DEFAULT_TOLERANCE] < 0.01, worst
    assert worst[5e-3] > 0.02, worst


@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_a_campaign_with_state_space_radiation_agrees_with_the_convolution():
    exact = montecarlo(paper(75.0, "convolution", impacts=False), 2, threads=1, progress=False)
    fitted = montecarlo(paper(75.0, "state-space", impacts=False), 2, threads=1, progress=False)
    assert fitted.attrs["radiation"] == "state-space"
    assert fitted.attrs["state_space_states"] > 0
    std = exact["std"].values
    assert np.max(np.abs(fitted["std"].values - std) / std) < 0.01
    peak = np.maximum(np.abs(exact["max"].values), np.abs(exact["min"].values))
    assert np.max(np.abs(fitted["max"].values - exact["max"].values) / peak) < 0.02


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*above the database's last frequency:UserWarning")
def test_a_tolerance_the_fit_cannot_reach_is_reported_naming_the_key():
    scenario = paper(0.0, "state-space").with_keys(solver={"state_space_tolerance": 1e-9})
    with pytest.raises(InputError, match=r"\[solver\] state_space_tolerance: kernel entry"):
        simulate(scenario)


# --- VolturnUS-S: SS_Fitting's continuous FDI fit (OpenFAST) against vlfs ----------------

VOLTURNUS = Path(__file__).parent / "data" / "volturnus-s" / "IEA-15-240-RWT-UMaineSemi"


def relative_l2(value: np.ndarray, reference: np.ndarray) -> float:
    """``||value - reference||_2 / ||reference||_2`` over the samples."""
    return float(np.linalg.norm(value - reference) / np.linalg.norm(reference))


@pytest.fixture(scope="module")
def volturnus():
    data = read_wamit_1(VOLTURNUS.with_suffix(".1"), rho=1025.0)
    dt = 0.05
    t = np.arange(round(60.0 / dt) + 1) * dt
    kernel = kernel_from_damping(data["omega"], data["damping"], t)
    return dict(data=data, dt=dt, t=t, kernel=kernel, ss=read_ss(VOLTURNUS.with_suffix(".ss")))


def test_the_volturnus_ss_file_is_read_with_its_structure(volturnus):
    ss = volturnus["ss"]
    assert ss.a.shape == (60, 60) and ss.b.shape == (60, 6) and ss.c.shape == (6, 60)
    assert ss.states_per_dof == (14, 14, 6, 10, 10, 6)
    assert np.max(np.linalg.eigvals(ss.a).real) < 0.0
    # each DOF's states are driven by that DOF's velocity only
    ends = np.cumsum((0,) + ss.states_per_dof)
    for j in range(6):
        rows = np.flatnonzero(ss.b[:, j])
        assert rows.min() >= ends[j] and rows.max() < ends[j + 1]


@pytest.mark.parametrize(
    ("line", "replacement", "message"),
    [
        (2, "60 states", r"\.ss, line 3: expected int values"),
        (3, "14 14 6 10 10 7", r"line 4: states per DOF .* do not add up to 60"),
        (10, "1.0 2.0", r"\.ss, line 11: expected 60 values, got 2"),
        (4 + 60 + 2, "nan 0 0 0 0 0", r"line 67: non-finite value"),
    ],
)
def test_a_bad_ss_file_is_refused_naming_the_file_and_line(tmp_path, line, replacement, message):
    lines = VOLTURNUS.with_suffix(".ss").read_text().splitlines()
    good = list(lines)
    lines[line] = replacement
    path = tmp_path / "bad.ss"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=message):
        read_ss(path)
    path.write_text("\n".join(good[:70]) + "\n")
    with pytest.raises(InputError, match=r"bad\.ss: ends at line 70; line 71 is missing"):
        read_ss(path)


def test_the_volturnus_ss_fit_agrees_with_the_wamit_kernel_to_its_fitting_error(volturnus):
    # SS_Fitting's output is the radiation force: its c exp(a t) b is -K(t). The .ss
    # (FDI, 6 to 14 states per DOF) is reported to differ from the WAMIT coefficients by
    # 10-20% at single frequencies, and it predates the 2021/2022 revisions of the .1
    # file: 20% in the L2 sense, over the memory and over the WAMIT frequencies, is
    # what such a fit can be held to; the wrong sign would give about 200%.
    ss, kernel, t, data = volturnus["ss"], volturnus["kernel"], volturnus["t"], volturnus["data"]
    theirs = -ss.kernel(t)
    omega = data["omega"]
    wamit = data["damping"] + 1j * omega[:, None, None] * (
        data["added_mass"] - data["added_mass_inf"]
    )
    response = -ss.response(omega)
    for i in range(6):
        assert relative_l2(theirs[:, i, i], kernel[:, i, i]) < 0.2
        assert relative_l2(response[:, i, i], wamit[:, i, i]) < 0.2
    for i, j in ((0, 4), (1, 3)):
        scale = np.sqrt(np.max(np.abs(kernel[:, i, i])) * np.max(np.abs(kernel[:, j, j])))
        assert np.max(np.abs(theirs[:, i, j] - kernel[:, i, j])) < 0.2 * scale


def test_vlfs_fits_the_volturnus_kernel_closer_than_the_ss_and_as_compactly(volturnus):
    kernel, dt, ss = volturnus["kernel"], volturnus["dt"], volturnus["ss"]
    theirs = -ss.kernel(volturnus["t"])[1:]
    lags = kernel.shape[0] - 1
    weights = np.full(lags, dt)
    weights[-1] *= 0.5
    # the fit itself (the .ss is not made passive either): the correction would
    # move it by up to 1.8% here, where the 60-s kernel is itself not passive
    fit = fit_kernel(kernel, dt, tolerance=1e-2, passive=False)
    assert fit.error <= 1e-2
    ours = fit.markov(lags) / weights[:, None, None]
    for i in range(6):
        # the fit follows vlfs's kernel 10x closer than the .ss does, so the .ss's
        # distance from vlfs's kernel is the .ss's own fitting error
        own = relative_l2(ours[:, i, i], kernel[1:, i, i])
        assert own < 0.1 * relative_l2(theirs[:, i, i], kernel[1:, i, i])
        assert (
            abs(
                relative_l2(ours[:, i, i], theirs[:, i, i])
                - relative_l2(kernel[1:, i, i], theirs[:, i, i])
            )
            <= own
        )
    # at a tolerance of 10% (the .ss is 10-16% off the WAMIT response, see above),
    # vlfs's fit needs no more states than the .ss's 60
    coarse = fit_kernel(kernel, dt, tolerance=0.1, passive=False)
    assert coarse.error <= 0.1 and coarse.states <= ss.a.shape[0]
