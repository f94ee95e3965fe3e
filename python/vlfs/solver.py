"""The Cummins-equation time stepper, run by the compiled core.

Solves, for an ``n``-DOF linear floating system,

    (M + A_inf) x'' + int_0^t K(t - tau) x'(tau) dtau + B x' + C x = F(t)

with an implicit Newmark or generalized-alpha scheme; the memory integral is
the trapezoid rule on the step grid, its current-step term implicit.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import DivergenceError, InputError

FloatArray = npt.NDArray[np.float64]

#: rho_inf used by ``scheme="generalized-alpha"`` when none is given.
DEFAULT_RHO_INF = 0.8


@dataclass(frozen=True)
class CumminsResult:
    """Histories of a run, sampled at ``time`` (s).

    ``displacement``, ``velocity`` and ``acceleration`` are ``(n_steps, n)``
    in the units of the DOFs (m, rad and their rates), or ``None`` with
    ``store_states=False``; ``output`` is ``(n_steps, n_outputs)``, the linear
    output ``y = D x + E v``, or ``None`` when no output matrix was given.
    """

    time: FloatArray
    displacement: FloatArray | None
    velocity: FloatArray | None
    acceleration: FloatArray | None
    output: FloatArray | None


def as_float_array(name: str, value: Any) -> Any:
    """``value`` itself if it is a numpy array (the core checks its dtype and
    layout), else its float64 array conversion; ``None`` stays ``None``."""
    if value is None or isinstance(value, np.ndarray):
        return value
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"`{name}` must be convertible to a float64 array: {err}") from None


def resolve_rho_inf(scheme: str, rho_inf: float | None) -> float:
    """The generalized-alpha parameter to use, refusing it for the other schemes."""
    if scheme in ("newmark", "rk4"):
        if rho_inf is not None:
            raise InputError(f'`rho_inf` applies to scheme="generalized-alpha", not "{scheme}"')
        return 1.0
    return DEFAULT_RHO_INF if rho_inf is None else float(rho_inf)


def resolve_newmark(scheme: str, beta: float | None, gamma: float | None) -> tuple[float, float]:
    """Newmark's ``(beta, gamma)`` to use (default 1/4, 1/2), refusing them for the
    other schemes, which do not use them."""
    if scheme != "newmark":
        for name, value in (("beta", beta), ("gamma", gamma)):
            if value is not None:
                raise InputError(f'`{name}` applies to scheme="newmark", not "{scheme}"')
    return (0.25 if beta is None else float(beta), 0.5 if gamma is None else float(gamma))


def result_from_record(record: dict[str, Any], dt: float) -> CumminsResult:
    """Wraps the core's dict of arrays with its time axis."""
    return CumminsResult(
        time=np.arange(record["steps"]) * dt,
        displacement=record["displacement"],
        velocity=record["velocity"],
        acceleration=record["acceleration"],
        output=record["output"],
    )


def solve_cummins(
    mass: FloatArray,
    stiffness: FloatArray,
    force: FloatArray,
    dt: float,
    *,
    kernel: FloatArray | None = None,
    damping: FloatArray | None = None,
    scheme: str = "newmark",
    beta: float | None = None,
    gamma: float | None = None,
    rho_inf: float | None = None,
    x0: FloatArray | None = None,
    v0: FloatArray | None = None,
    output_displacement: FloatArray | None = None,
    output_velocity: FloatArray | None = None,
    store_states: bool = True,
    state_space: Any = None,
    memory_block: int = 0,
    force_midpoint: FloatArray | None = None,
) -> CumminsResult:
    """Integrates the Cummins equation in time (Rust core, GIL released).

    Parameters
    ----------
    mass : (n, n)
        ``M + A_inf`` (kg, kg m, kg m^2), symmetric positive definite.
    stiffness : (n, n)
        Restoring matrix ``C`` (N/m, N m/rad, ...).
    force : (n_steps, n)
        External force (N, N m) at ``t_k = k dt``; its rows set the run length.
    dt : float
        Time step (s).
    kernel : (n_lags, n, n), optional
        Retardation kernel ``K(t_k)`` sampled at ``dt`` from t = 0 (N s/m per s);
        memory length ``(n_lags - 1) dt``; ``n_lags >= 2``.
    damping : (n, n), optional
        Linear damping ``B`` (N s/m, ...), e.g. connector and mooring dashpots.
    scheme : "newmark" or "generalized-alpha"
        Newmark with ``beta``, ``gamma`` (default 1/4, 1/2: average acceleration,
        no numerical dissipation; refused for the other schemes), or
        Chung-Hulbert generalized-alpha with high-frequency spectral radius
        ``rho_inf`` (default 0.8), which damps the spurious oscillation of stiff
        connectors above ``1/dt``; or
        ``"rk4"``, WEC-Sim's scheme for cross-checks with it: explicit
        fourth-order Runge-Kutta with the memory force held over each step
        (first order in ``dt`` with a kernel), which needs ``force_midpoint``
        and refuses a ``dt`` above its stability limit.
    x0, v0 : (n,), optional
        Initial displacement and velocity (zero by default).
    output_displacement, output_velocity : (n_outputs, n), optional
        ``D`` and ``E`` of a linear output ``y = D x + E v`` (connector forces
        are one), returned as ``output``.
    store_states : bool
        Keep displacement, velocity and acceleration histories; ``False``
        keeps only ``output``, for long runs.
    state_space : vlfs.hydro.statespace.StateSpace, optional
        A state-space fit of ``kernel`` (:func:`vlfs.hydro.statespace.fit_kernel`)
        that replaces the convolution's history; ``kernel[0]`` still gives the
        implicit current-step term.
    memory_block : int
        How the exact memory sum is evaluated: 0 (default) chooses from the
        memory length (FFT over the far lags of long memories); ``b >= 1`` is the
        direct sum blocked over ``b`` steps, 1 one kernel pass per step. All give
        the same sum to round-off; only the cost differs. Not used with
        ``state_space``.
    force_midpoint : (n_steps - 1, n), optional
        For ``scheme="rk4"`` only: the force at the step midpoints ``t_k + dt/2``.

    Raises
    ------
    InputError
        A bad shape, dtype, layout or non-finite value (the message names the
        argument), ``dt <= 0``, a mass that is not symmetric positive definite,
        a ``dt`` above the stability limit of ``scheme="rk4"``.
    SingularMatrixError
        The effective matrix cannot be factorised.
    DivergenceError
        The state became non-finite; ``.step``, ``.time`` and ``.partial``
        (a :class:`CumminsResult` up to the last finite step) tell where.
    """
    arrays = {
        name: as_float_array(name, value)
        for name, value in dict(
            mass=mass,
            stiffness=stiffness,
            force=force,
            damping=damping,
            kernel=kernel,
            x0=x0,
            v0=v0,
            output_displacement=output_displacement,
            output_velocity=output_velocity,
            force_midpoint=force_midpoint,
        ).items()
    }
    if isinstance(memory_block, bool) or not isinstance(memory_block, int) or memory_block < 0:
        raise InputError(f"memory_block must be an int >= 0 (0: automatic), got {memory_block!r}")
    beta, gamma = resolve_newmark(scheme, beta, gamma)
    if scheme == "newmark" and gamma >= 0.5 and 0 < beta < (gamma + 0.5) ** 2 / 4:
        warnings.warn(
            f"Newmark with beta = {beta} and gamma = {gamma} is only conditionally stable "
            f"(unconditional needs beta >= (gamma + 1/2)^2 / 4 = {(gamma + 0.5) ** 2 / 4:g}): "
            "stiff connectors will make it diverge unless dt resolves them",
            stacklevel=2,
        )
    try:
        record = _core.solve_cummins(
            dt=float(dt),
            scheme=scheme,
            beta=beta,
            gamma=gamma,
            rho_inf=resolve_rho_inf(scheme, rho_inf),
            store_states=bool(store_states),
            memory_block=int(memory_block),
            **arrays,
            **(
                {}
                if state_space is None
                else dict(
                    state_space_a=state_space.a,
                    state_space_b=state_space.b,
                    state_space_c=state_space.c,
                )
            ),
        )
    except DivergenceError as err:
        if isinstance(err.partial, dict):
            err.partial = result_from_record(err.partial, float(dt))
        raise
    return result_from_record(dict(record), float(dt))
