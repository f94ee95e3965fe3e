"""Compiled core of vlfs (Rust). Use :func:`vlfs.solve_cummins`, which documents the arguments."""

from collections.abc import Callable
from typing import NotRequired, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

class _Record(TypedDict):
    steps: int
    displacement: npt.NDArray[np.float64] | None
    velocity: npt.NDArray[np.float64] | None
    acceleration: npt.NDArray[np.float64] | None
    output: npt.NDArray[np.float64] | None

def solve_cummins(
    mass: npt.NDArray[np.float64],
    stiffness: npt.NDArray[np.float64],
    force: npt.NDArray[np.float64],
    dt: float,
    *,
    damping: npt.NDArray[np.float64] | None = None,
    kernel: npt.NDArray[np.float64] | None = None,
    x0: npt.NDArray[np.float64] | None = None,
    v0: npt.NDArray[np.float64] | None = None,
    output_displacement: npt.NDArray[np.float64] | None = None,
    output_velocity: npt.NDArray[np.float64] | None = None,
    scheme: str = "newmark",
    beta: float = 0.25,
    gamma: float = 0.5,
    rho_inf: float = 0.8,
    store_states: bool = True,
    state_space_a: npt.NDArray[np.float64] | None = None,
    state_space_b: npt.NDArray[np.float64] | None = None,
    state_space_c: npt.NDArray[np.float64] | None = None,
    memory_block: int = 0,
    force_midpoint: npt.NDArray[np.float64] | None = None,
) -> _Record: ...

class _Campaign(TypedDict):
    # (n_cases, n_seeds, n_outputs): case 1, with `offset_output`, has it added.
    max: npt.NDArray[np.float64]
    min: npt.NDArray[np.float64]
    mean: npt.NDArray[np.float64]
    std: npt.NDArray[np.float64]
    histories: dict[int, npt.NDArray[np.float64]]
    peaks: NotRequired[npt.NDArray[np.float64]]
    cycles: NotRequired[npt.NDArray[np.int64]]

def run_campaign(
    mass: npt.NDArray[np.float64],
    stiffness: npt.NDArray[np.float64],
    dt: float,
    omega: npt.NDArray[np.float64],
    amplitude_real: npt.NDArray[np.float64],
    amplitude_imag: npt.NDArray[np.float64],
    n_steps: int,
    *,
    damping: npt.NDArray[np.float64] | None = None,
    kernel: npt.NDArray[np.float64] | None = None,
    output_displacement: npt.NDArray[np.float64] | None = None,
    output_velocity: npt.NDArray[np.float64] | None = None,
    scheme: str = "newmark",
    beta: float = 0.25,
    gamma: float = 0.5,
    rho_inf: float = 0.8,
    ramp: float = 0.0,
    discard: int = 0,
    extra_start: int = 0,
    extra_force: npt.NDArray[np.float64] | None = None,
    offset_start: int = 0,
    offset_output: npt.NDArray[np.float64] | None = None,
    threads: int = 1,
    record: list[bool] = ...,
    progress: Callable[[int], object] | None = None,
    memory_block: int = 0,
    state_space_a: npt.NDArray[np.float64] | None = None,
    state_space_b: npt.NDArray[np.float64] | None = None,
    state_space_c: npt.NDArray[np.float64] | None = None,
    peaks: int = 0,
) -> _Campaign: ...
