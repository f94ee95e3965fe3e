"""The engine's model: the system on its free DOFs, the scheme, the radiation and
the outputs, made once and run for a single record or for many seeds.

This module is the one door to the compiled core (:mod:`vlfs._core`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import DivergenceError, InputError

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Newmark:
    """Newmark's method; ``beta = 1/4, gamma = 1/2`` is average acceleration."""

    beta: float = 0.25
    gamma: float = 0.5


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Chung and Hulbert's generalized-alpha with high-frequency spectral radius ``rho_inf``."""

    rho_inf: float = 0.8


@dataclass(frozen=True)
class Rk4:
    """WEC-Sim's explicit fourth-order Runge-Kutta, the memory force held over a step."""


Scheme = Newmark | GeneralizedAlpha | Rk4
#: Each scheme's name and the parameters it takes.
SCHEME_PARAMETERS: dict[str, tuple[str, ...]] = {
    "newmark": ("beta", "gamma"),
    "generalized-alpha": ("rho_inf",),
    "rk4": (),
}


def scheme_from_name(
    name: str,
    *,
    beta: float | None = None,
    gamma: float | None = None,
    rho_inf: float | None = None,
) -> Scheme:
    """The scheme ``name`` with the parameters given (defaults for the others),
    refusing a parameter the scheme does not use."""
    if name not in SCHEME_PARAMETERS:
        raise InputError(f"`scheme` must be one of {tuple(SCHEME_PARAMETERS)}, got {name!r}")
    given = {"beta": beta, "gamma": gamma, "rho_inf": rho_inf}
    for parameter, value in given.items():
        if value is not None and parameter not in SCHEME_PARAMETERS[name]:
            owner = next(s for s, p in SCHEME_PARAMETERS.items() if parameter in p)
            raise InputError(f'`{parameter}` applies to scheme="{owner}", not "{name}"')
    if name == "newmark":
        return Newmark(
            0.25 if beta is None else float(beta), 0.5 if gamma is None else float(gamma)
        )
    if name == "generalized-alpha":
        return GeneralizedAlpha(0.8 if rho_inf is None else float(rho_inf))
    return Rk4()


def _flat(scheme: Scheme) -> dict[str, Any]:
    if isinstance(scheme, Newmark):
        return {"scheme": "newmark", "beta": scheme.beta, "gamma": scheme.gamma}
    if isinstance(scheme, GeneralizedAlpha):
        return {"scheme": "generalized-alpha", "rho_inf": scheme.rho_inf}
    return {"scheme": "rk4"}


@dataclass(frozen=True)
class CumminsResult:
    """Histories of a run, sampled at ``time`` (s): ``displacement``, ``velocity``
    and ``acceleration`` (n_steps, n) or ``None`` without stored states; ``output``
    (n_steps, n_outputs), ``y = D x + E v``, or ``None`` without output matrices."""

    time: FloatArray
    displacement: FloatArray | None
    velocity: FloatArray | None
    acceleration: FloatArray | None
    output: FloatArray | None


def _result(record: dict[str, Any], dt: float) -> CumminsResult:
    return CumminsResult(
        time=np.arange(record["steps"]) * dt,
        displacement=record["displacement"],
        velocity=record["velocity"],
        acceleration=record["acceleration"],
        output=record["output"],
    )


@dataclass(frozen=True)
class Schedule:
    """What every seed of a campaign shares besides the model: ``n_steps`` samples
    (t = 0 included), a cosine ``ramp`` (s), ``discard`` samples left out of the
    statistics, ``offset`` outputs (m, n_out) added from sample ``offset_start`` on
    for a second set of statistics, and the ``peaks`` largest cycle peaks kept."""

    n_steps: int
    ramp: float = 0.0
    discard: int = 0
    offset_start: int = 0
    offset: FloatArray | None = None
    peaks: int = 0


@dataclass(frozen=True)
class SeedWaves:
    """Seeds' harmonic excitation: ``omega`` (n_seeds, n_c) rad/s and the complex
    force amplitudes ``amplitude`` (n_seeds, n_c, n) N on the model's DOFs."""

    omega: FloatArray
    amplitude: npt.NDArray[np.complex128]


@dataclass(frozen=True)
class Model:
    """The Cummins system ``mass x'' + int K v + damping v + stiffness x = F`` on
    ``n`` DOFs at the step ``dt`` (s), with its ``scheme``, its memory (``kernel``
    and, replacing its history, a ``state_space`` fit) and its outputs
    ``y = output_displacement x + output_velocity v``."""

    mass: FloatArray
    stiffness: FloatArray
    dt: float
    damping: FloatArray | None = None
    kernel: FloatArray | None = None
    state_space: Any = None
    output_displacement: FloatArray | None = None
    output_velocity: FloatArray | None = None
    scheme: Scheme = field(default_factory=Newmark)
    memory_block: int | None = None

    @property
    def n(self) -> int:
        return int(self.mass.shape[0])

    @property
    def n_outputs(self) -> int:
        for matrix in (self.output_displacement, self.output_velocity):
            if matrix is not None:
                return int(matrix.shape[0])
        return 0

    def _arrays(self) -> dict[str, Any]:
        """The model's arrays as the core takes them (C-contiguous, aligned float64)."""
        arrays: dict[str, Any] = dict(
            mass=self.mass,
            stiffness=self.stiffness,
            damping=self.damping,
            kernel=self.kernel,
            output_displacement=self.output_displacement,
            output_velocity=self.output_velocity,
            memory_block=0 if self.memory_block is None else self.memory_block,
        )
        if self.state_space is not None:
            arrays.update(
                state_space_a=self.state_space.a,
                state_space_b=self.state_space.b,
                state_space_c=self.state_space.c,
            )
        return {
            k: np.require(v, np.float64, "CA") if isinstance(v, np.ndarray) else v
            for k, v in arrays.items()
            if v is not None
        }

    def simulate(
        self,
        force: FloatArray,
        *,
        x0: FloatArray | None = None,
        v0: FloatArray | None = None,
        store_states: bool = True,
        force_midpoint: FloatArray | None = None,
    ) -> CumminsResult:
        """One run under ``force`` (n_steps, n) at ``t_k = k dt``."""
        scheme = _flat(self.scheme)
        if scheme["scheme"] == "rk4":
            scheme = {"scheme": "rk4"}
        try:
            record = _core.solve_cummins(
                force=force,
                dt=self.dt,
                x0=x0,
                v0=v0,
                store_states=store_states,
                force_midpoint=force_midpoint,
                **scheme,
                **self._arrays(),
            )
        except DivergenceError as err:
            if isinstance(err.partial, dict):
                err.partial = _result(err.partial, self.dt)
            raise
        return _result(dict(record), self.dt)

    def run_seeds(
        self,
        seeds: SeedWaves,
        schedule: Schedule,
        *,
        threads: int = 1,
        record: Sequence[bool] = (),
        progress: Callable[[int], object] | None = None,
    ) -> dict[str, Any]:
        """Steps every seed of ``seeds`` and returns the statistics of the outputs."""
        if isinstance(self.scheme, Rk4):
            raise InputError('scheme "rk4" is for single runs; campaigns use an implicit scheme')
        options = dict(
            ramp=schedule.ramp,
            discard=schedule.discard,
            offset_start=schedule.offset_start,
            offset_output=schedule.offset,
            peaks=schedule.peaks,
        )
        return dict(
            _core.run_campaign(
                dt=self.dt,
                omega=np.require(seeds.omega, np.float64, "CA"),
                amplitude_real=np.ascontiguousarray(seeds.amplitude.real),
                amplitude_imag=np.ascontiguousarray(seeds.amplitude.imag),
                n_steps=schedule.n_steps,
                threads=threads,
                record=list(record),
                progress=progress,
                **_flat(self.scheme),
                **{k: v for k, v in options.items() if v is not None},
                **self._arrays(),
            )
        )
