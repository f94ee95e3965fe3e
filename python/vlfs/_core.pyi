"""Compiled core of vlfs (Rust). Use :mod:`vlfs.engine`, which documents it."""

from collections.abc import Callable, Sequence
from typing import Any, TypedDict

import numpy as np
import numpy.typing as npt
from typing_extensions import NotRequired

_Array = npt.NDArray[np.float64]

__version__: str

class Newmark:
    def __init__(self, beta: float = 0.25, gamma: float = 0.5) -> None: ...
    @property
    def beta(self) -> float: ...
    @property
    def gamma(self) -> float: ...

class GeneralizedAlpha:
    def __init__(self, rho_inf: float = 0.8) -> None: ...
    @property
    def rho_inf(self) -> float: ...

class Rk4:
    def __init__(self) -> None: ...

class Convolution:
    def __init__(self, kernel: _Array, memory_block: int | None = None) -> None: ...

class StateSpaceMemory:
    def __init__(
        self,
        kernel: _Array,
        dofs: int,
        pole: npt.NDArray[np.complex128],
        residue: _Array,
        input: npt.NDArray[np.int64],
        output: npt.NDArray[np.int64],
    ) -> None: ...

class Spring:
    def __init__(
        self,
        map: _Array,
        displacement: _Array,
        force: _Array,
        damping: float = 0.0,
        breaking_load: float | None = None,
        release_time: float | None = None,
        joint: int | None = None,
        unloading_stiffness: float | None = None,
        friction: tuple[int, float, float, int | None] | None = None,
    ) -> None: ...

class _Record(TypedDict):
    steps: int
    displacement: _Array | None
    velocity: _Array | None
    acceleration: _Array | None
    output: _Array | None
    spring_force: _Array | None
    spring_displacement: _Array | None
    # (n_springs,): the step from which each spring carried nothing, -1 if none.
    stopped_at: npt.NDArray[np.int64]

class _Campaign(TypedDict):
    # (n_cases, n_seeds, n_outputs): case 1, with the schedule's offset, has it added.
    max: _Array
    min: _Array
    mean: _Array
    std: _Array
    histories: dict[int, _Array]
    # (n_seeds, n_springs): the step from which each spring carried nothing, -1 if none.
    stopped_at: npt.NDArray[np.int64]
    peaks: NotRequired[_Array]
    cycles: NotRequired[npt.NDArray[np.int64]]

class Schedule:
    def __init__(
        self,
        n_steps: int,
        *,
        ramp: float = 0.0,
        discard: int = 0,
        offset_start: int = 0,
        offset: _Array | None = None,
        peaks: int = 0,
        extra_start: int = 0,
        extra: _Array | None = None,
        impact_start: int = 0,
        impact: _Array | None = None,
        start_velocity: _Array | None = None,
        left_out: Sequence[int] = (),
        contacts: Sequence[tuple[int, int]] = (),
        reversals: float | None = None,
    ) -> None: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def ramp(self) -> float: ...
    @property
    def discard(self) -> int: ...
    @property
    def offset_start(self) -> int: ...
    @property
    def offset(self) -> _Array | None: ...
    @property
    def peaks(self) -> int: ...
    @property
    def extra_start(self) -> int: ...
    @property
    def extra(self) -> _Array | None: ...
    @property
    def impact_start(self) -> int: ...
    @property
    def impact(self) -> _Array | None: ...
    @property
    def start_velocity(self) -> _Array | None: ...
    @property
    def left_out(self) -> list[int]: ...
    @property
    def contacts(self) -> list[tuple[int, int]]: ...
    @property
    def reversals(self) -> float | None: ...

class SeedWaves:
    def __init__(self, omega: _Array, amplitude: npt.NDArray[np.complex128]) -> None: ...
    @property
    def n_seeds(self) -> int: ...
    @property
    def n_components(self) -> int: ...
    @property
    def n(self) -> int: ...

class Model:
    def __init__(
        self,
        mass: _Array,
        stiffness: _Array,
        dt: float,
        scheme: Newmark | GeneralizedAlpha | Rk4,
        damping: _Array | None = None,
        memory: Convolution | StateSpaceMemory | None = None,
        outputs: tuple[_Array | None, _Array | None, _Array | None] | None = None,
        springs: list[Spring] = ...,
    ) -> None: ...
    @property
    def n(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def n_springs(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def scheme(self) -> Newmark | GeneralizedAlpha | Rk4: ...
    def simulate(
        self,
        force: _Array,
        x0: _Array | None = None,
        v0: _Array | None = None,
        store_states: bool = True,
        force_midpoint: _Array | None = None,
        progress: Callable[[int], object] | None = None,
    ) -> _Record: ...
    def run_seeds(
        self,
        seeds: SeedWaves,
        schedule: Schedule,
        threads: int = 1,
        record: list[bool] = ...,
        progress: Callable[[int], Any] | None = None,
    ) -> _Campaign: ...

def _panicking_campaign(threads: int = 2) -> None: ...
def weighted_sum(weights: _Array, values: _Array) -> _Array: ...
def simd_path() -> str: ...
def simd_paths() -> list[str]: ...
def reversals(series: _Array, hysteresis: float = 0.0) -> _Array: ...
