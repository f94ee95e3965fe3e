"""The Cummins-equation stepper in plain numpy: the readable baseline.

Same equations, same discretisation and same arguments as
:func:`vlfs.solve_cummins`; the tests check that the Rust core agrees with it
to round-off and the benchmarks measure the core against it. Inputs are
assumed valid (use :func:`vlfs.solve_cummins` for checked input).

Per step, with ``q_{n+1-a} = (1 - a) q_{n+1} + a q_n``:

    M a_{n+1-am} + B v_{n+1-af} + R_{n+1-af} + C x_{n+1-af} = F_{n+1-af}
    x_{n+1} = x_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1})
    v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1})
    R_{n+1} = dt [K_0 v_{n+1} / 2 + sum_{k=1}^{m-1} K_k v_{n+1-k} + K_m v_{n+1-m} / 2],
    m = min(n + 1, n_lags - 1)

Newmark is ``am = af = 0``. ``scheme="rk4"`` is WEC-Sim's explicit scheme
(classical Runge-Kutta on ``x' = v, M v' = F - R_n - B v - C x`` with the
memory force ``R_n`` of the step's start held through the stages).
"""

from __future__ import annotations

import numpy as np

from .engine import GeneralizedAlpha, scheme_from_name
from .solver import CumminsResult, FloatArray


def scheme_parameters(
    scheme: str, beta: float, gamma: float, rho_inf: float | None
) -> tuple[float, float, float, float]:
    """``(alpha_m, alpha_f, beta, gamma)`` of Newmark or Chung-Hulbert generalized-alpha."""
    if scheme == "newmark":
        return 0.0, 0.0, beta, gamma
    generalized_alpha = scheme_from_name(scheme, rho_inf=rho_inf)
    assert isinstance(generalized_alpha, GeneralizedAlpha)
    rho = generalized_alpha.rho_inf
    alpha_m = (2 * rho - 1) / (rho + 1)
    alpha_f = rho / (rho + 1)
    return alpha_m, alpha_f, 0.25 * (1 - alpha_m + alpha_f) ** 2, 0.5 - alpha_m + alpha_f


def memory_history(kernel: FloatArray, past_velocities: FloatArray, dt: float) -> FloatArray:
    """The known part of ``R_{n+1}``: lags ``k = 1..m`` of the trapezoid sum,
    ``past_velocities[k - 1] = v_{n+1-k}``, half weight on the last lag."""
    m = len(past_velocities)
    full = np.einsum("kij,kj->i", kernel[1 : m + 1], past_velocities)
    return dt * (full - 0.5 * kernel[m] @ past_velocities[-1])


def solve_cummins(
    mass: FloatArray,
    stiffness: FloatArray,
    force: FloatArray,
    dt: float,
    *,
    kernel: FloatArray | None = None,
    damping: FloatArray | None = None,
    scheme: str = "newmark",
    beta: float = 0.25,
    gamma: float = 0.5,
    rho_inf: float | None = None,
    x0: FloatArray | None = None,
    v0: FloatArray | None = None,
    output_displacement: FloatArray | None = None,
    output_velocity: FloatArray | None = None,
    store_states: bool = True,
    force_midpoint: FloatArray | None = None,
) -> CumminsResult:
    """Integrates the Cummins equation; see :func:`vlfs.solve_cummins`."""
    n_steps, n = force.shape
    B = np.zeros((n, n)) if damping is None else damping
    x = np.zeros((n_steps, n))
    v = np.zeros((n_steps, n))
    a = np.zeros((n_steps, n))
    x[0] = 0.0 if x0 is None else x0
    v[0] = 0.0 if v0 is None else v0
    a[0] = np.linalg.solve(mass, force[0] - B @ v[0] - stiffness @ x[0])
    if scheme == "rk4":
        _runge_kutta(mass, stiffness, B, kernel, force, force_midpoint, dt, x, v, a)
    else:
        _newmark(mass, stiffness, B, kernel, force, dt, (scheme, beta, gamma, rho_inf), x, v, a)
    output = None
    maps = [m for m in (output_displacement, output_velocity) if m is not None]
    if maps:
        output = np.zeros((n_steps, maps[0].shape[0]))
        if output_displacement is not None:
            output += x @ output_displacement.T
        if output_velocity is not None:
            output += v @ output_velocity.T
    return CumminsResult(
        time=np.arange(n_steps, dtype=np.float64) * dt,
        displacement=x if store_states else None,
        velocity=v if store_states else None,
        acceleration=a if store_states else None,
        output=output,
    )


def _newmark(mass, stiffness, B, kernel, force, dt, scheme, x, v, a) -> None:
    """Fills ``x``, ``v``, ``a`` from row 1 on by the generalized-alpha step."""
    n_steps, n = force.shape
    alpha_m, alpha_f, beta, gamma = scheme_parameters(*scheme)
    lags = 0 if kernel is None else kernel.shape[0] - 1
    half_k0 = np.zeros((n, n)) if kernel is None else 0.5 * dt * kernel[0]
    B_eff = B + half_k0
    memory_force = np.zeros(n)  # R at the current step; zero at t = 0
    keep = 1.0 - alpha_f
    S = (1 - alpha_m) * mass + keep * (gamma * dt * B_eff + beta * dt**2 * stiffness)
    S_inv = np.linalg.inv(S)

    for s in range(n_steps - 1):
        m = min(s + 1, lags)
        history = memory_history(kernel, v[s::-1][:m], dt) if m > 0 else np.zeros(n)
        x_pred = x[s] + dt * v[s] + dt**2 * (0.5 - beta) * a[s]
        v_pred = v[s] + dt * (1 - gamma) * a[s]
        rhs = (
            keep * (force[s + 1] - history - B_eff @ v_pred - stiffness @ x_pred)
            + alpha_f * (force[s] - B @ v[s] - memory_force - stiffness @ x[s])
            - alpha_m * mass @ a[s]
        )
        a[s + 1] = S_inv @ rhs
        x[s + 1] = x_pred + beta * dt**2 * a[s + 1]
        v[s + 1] = v_pred + gamma * dt * a[s + 1]
        memory_force = half_k0 @ v[s + 1] + history


def _runge_kutta(mass, stiffness, B, kernel, force, force_midpoint, dt, x, v, a) -> None:
    """Fills ``x``, ``v``, ``a`` from row 1 on by RK4, the memory force held over a step."""
    n_steps, n = force.shape
    lags = 0 if kernel is None else kernel.shape[0] - 1
    inverse = np.linalg.inv(mass)
    memory_force = np.zeros(n)  # R_0: the integral over [0, 0]

    def rate(f, x, v):
        return v, inverse @ (f - memory_force - B @ v - stiffness @ x)

    for s in range(n_steps - 1):
        f_mid = force_midpoint[s]
        k1 = rate(force[s], x[s], v[s])
        k2 = rate(f_mid, x[s] + dt / 2 * k1[0], v[s] + dt / 2 * k1[1])
        k3 = rate(f_mid, x[s] + dt / 2 * k2[0], v[s] + dt / 2 * k2[1])
        k4 = rate(force[s + 1], x[s] + dt * k3[0], v[s] + dt * k3[1])
        x[s + 1] = x[s] + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v[s + 1] = v[s] + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        m = min(s + 1, lags)
        if m > 0:
            history = memory_history(kernel, v[s::-1][:m], dt)
            memory_force = 0.5 * dt * kernel[0] @ v[s + 1] + history
        a[s + 1] = rate(force[s + 1], x[s + 1], v[s + 1])[1]
