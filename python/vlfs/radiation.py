"""A scenario's radiation model: the truncated convolution, or its state-space fit
(made once per kernel and options in a process, and kept on disk, :mod:`vlfs.cache`),
and the checks that say when either can mislead over a long record."""

from __future__ import annotations

import functools
import hashlib
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import cache
from .errors import InputError
from .hydro import statespace
from .hydro.passivity import PassivityError
from .hydro.statespace import StateSpace, fit_kernel
from .scenario import Scenario

#: A fit whose passivity correction moves an entry by more than this fraction of
#: its peak is warned about (:func:`radiation_fit`).
CORRECTION_WARNING = 1e-2
#: Records from this long (s) get the convolution's passivity checked, and a warning
#: when its damping goes below this fraction of the largest of B (:func:`check_passivity`).
LONG_RECORD = 1800.0
PASSIVITY_WARNING = -1e-3


@dataclass(frozen=True, eq=False)
class KernelSamples:
    """A sampled kernel (n_lags, n, n) at ``dt`` (s) and the fit options, keyed by the
    SHA-256 ``digest`` of them all (equal digests, equal fits)."""

    kernel: np.ndarray
    dt: float
    tolerance: float
    passive: bool
    digest: bytes

    @classmethod
    def of(cls, kernel: np.ndarray, dt: float, tolerance: float, passive: bool) -> KernelSamples:
        digest = hashlib.sha256(
            kernel.tobytes() + np.array([dt, tolerance, passive, *kernel.shape]).tobytes()
        ).digest()
        return cls(kernel, dt, tolerance, passive, digest)

    def __hash__(self) -> int:
        return hash(self.digest)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, KernelSamples) and other.digest == self.digest


@functools.lru_cache(maxsize=4)
def fitted(samples: KernelSamples, source: str) -> StateSpace:
    """The state-space fit of ``samples``, from the disk cache or made and stored there;
    the last few are kept in memory, so the cases of a campaign fit once. ``source``
    names the scenario in errors."""

    def make() -> StateSpace:
        try:
            return fit_kernel(
                samples.kernel, samples.dt, tolerance=samples.tolerance, passive=samples.passive
            )
        except PassivityError as err:
            raise InputError(
                f"{source}: [solver] state_space_passive: {err}. The database's "
                "damping may be cut off or negative at some frequency (see "
                "HydroDB.kernel_report); state_space_passive = false keeps the fit as it is"
            ) from None
        except InputError as err:
            raise InputError(f"{source}: [solver] state_space_tolerance: {err}") from None

    name = f"statespace-{hashlib.sha256(samples.digest + statespace.FITTING).hexdigest()}.npz"
    return cache.cached(name, make, StateSpace.save, StateSpace.load)


def radiation_fit(scenario: Scenario, kernel: np.ndarray) -> StateSpace | None:
    """The state-space fit of ``kernel`` (the engine's, on the free DOFs) when
    ``[solver] radiation = "state-space"``, to ``state_space_tolerance``, made passive
    unless ``state_space_passive = false``; else ``None``. Warns when the passivity
    correction exceeds ``CORRECTION_WARNING``."""
    solver, dt = scenario.solver, scenario.time.dt
    if solver.radiation != "state-space":
        return None
    if kernel.shape[0] < 8:
        raise InputError(
            f"{scenario.source}: [solver] memory: a state-space fit needs at least 7 steps "
            f"of memory ({7 * dt:g} s), got {(kernel.shape[0] - 1) * dt:g} s"
        )
    fit = fitted(KernelSamples.of(kernel, dt, solver.tolerance, solver.passive), scenario.source)
    if fit.correction > CORRECTION_WARNING:
        warnings.warn(
            f'{scenario.source}: [solver] radiation = "state-space": the passivity '
            f"correction moved the fit by {fit.correction:.1%} of an entry's peak, so its "
            "loads may be several times that off the convolution's (on the paper's example "
            "at 60 s of memory, 1.3% left them 8.7% RMS off; at its 120 s, 0.3% and 0.8%). "
            "The kernel may be cut where it is far from passive (lengthen [solver] memory; "
            "HydroDB.kernel_report) or state_space_tolerance coarse",
            stacklevel=3,
        )
    return fit


def radiation_attributes(scenario: Scenario, fit: StateSpace | None) -> dict[str, Any]:
    """Result attributes naming the radiation model and, for a fit, its size and errors."""
    if fit is None:
        return {"radiation": "convolution"}
    return {
        "radiation": "state-space",
        "state_space_tolerance": scenario.solver.tolerance,
        "state_space_states": fit.states,
        "state_space_passive": int(scenario.solver.passive),
        "state_space_error": fit.error,
        "state_space_correction": fit.correction,
        "state_space_kernel_error": fit.kernel_error,
    }


def check_passivity(scenario: Scenario, duration: float) -> None:
    """Warns when a record of ``duration`` (s) is long and the truncated memory's
    damping negative enough for slow modes to grow over it (see
    ``HydroDB.kernel_report``); a passive state-space fit cannot, and is not checked."""
    solver = scenario.solver
    if duration < LONG_RECORD or (solver.radiation == "state-space" and solver.passive):
        return
    memory = float(solver.memory_lags(scenario.time.dt)[-1])
    report = scenario.load_hydro().kernel_report(memory, dt=scenario.time.dt)
    if report.passivity < PASSIVITY_WARNING:
        warnings.warn(
            f"{scenario.source}: the {memory:g}-s memory is not passive: its damping goes "
            f"down to {report.passivity:.2g} of the largest B (at "
            f"{report.passivity_omega:.2g} rad/s), so slow modes can grow over a "
            f"{duration:g}-s record; lengthen [solver] memory (HydroDB.kernel_report "
            'measures it), use radiation = "state-space" (made passive) or check the '
            "loads for drift",
            stacklevel=3,
        )
