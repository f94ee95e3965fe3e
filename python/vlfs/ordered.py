"""Products summed in a fixed order, bitwise the same on every processor.

A BLAS matrix product (numpy's ``@``) sums in the order of the kernel the
library picks for the processor it runs on (OpenBLAS has one a processor
family, with or without fused multiply-adds), so its last bits change from
one machine to another. What fixes a realisation (the radiation kernel, the
wave force, the connectors' stretch) is summed here instead, by the compiled
core: one term at a time in order, each a correctly rounded product and sum.
"""

from __future__ import annotations

import numpy as np

from . import _core


def weighted_sum(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``weights @ values`` for ``(m, k)`` and ``(k, n)`` arrays, summed over
    ``k`` in order: ``sum_k weights[:, k] values[k]``.

    Raises
    ------
    vlfs.errors.InputError
        Not 2-D, shapes that do not meet, or a non-finite entry.
    """
    weights = np.ascontiguousarray(weights, dtype=float)
    values = np.ascontiguousarray(values, dtype=float)
    return _core.weighted_sum(weights, values)
