"""Impact loads (ship collision and the like) as time histories of generalized force.

An impact is a force vector (N) at a global point of one module, scaled in time
by a shape: ``rectangular`` (the paper: 1e8 N for 3 s), ``half-sine``,
``triangular`` (peak at mid-duration), or ``series``, a user table of
(time from the start in s, factor) pairs interpolated linearly. The structure
turns it into force plus moment about the module's reference point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

SHAPES = ("rectangular", "half-sine", "triangular", "series")


@dataclass(frozen=True)
class Impact:
    """A load on ``module`` (index) at ``position`` (global, m) of ``force`` (N, 3),
    from ``start`` (s) for ``duration`` (s), scaled by ``shape``."""

    module: int
    position: np.ndarray
    force: np.ndarray
    start: float
    duration: float
    shape: str = "rectangular"
    series: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise InputError(f"impact shape must be one of {SHAPES}, got {self.shape!r}")
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise InputError(f"impact duration must be > 0 s, got {self.duration!r}")
        if self.shape == "series":
            table = np.asarray(self.series, dtype=float)
            if (
                table.ndim != 2
                or table.shape[1] != 2
                or len(table) < 2
                or np.any(np.diff(table[:, 0]) <= 0)
            ):
                raise InputError(
                    "impact series must be >= 2 rows of [time from start (s), factor] "
                    "with increasing times"
                )

    def factor(self, t: np.ndarray) -> np.ndarray:
        """The shape's factor (0 to 1 for the built-in shapes) at times ``t`` (s)."""
        tau = (np.asarray(t, dtype=float) - self.start) / self.duration
        inside = (tau >= 0) & (tau < 1)
        if self.shape == "rectangular":
            value = np.ones_like(tau)
        elif self.shape == "half-sine":
            value = np.sin(np.pi * tau)
        elif self.shape == "triangular":
            value = 1 - np.abs(2 * tau - 1)
        else:
            table = np.asarray(self.series, dtype=float)
            value = np.interp(tau * self.duration, table[:, 0], table[:, 1], left=0.0, right=0.0)
        return np.where(inside, value, 0.0)
