"""Small compiled helpers of the control tick (numba; no allocation)."""

from __future__ import annotations

import math

import numba
import numpy as np

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)


@numba.njit(cache=True, inline="always")  # type: ignore[misc]
def all_finite(
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    e: np.ndarray,
    f: np.ndarray,
    g: np.ndarray,
    h: np.ndarray,
    x: float,
    y: float,
) -> bool:
    """True when every element of the eight arrays and both scalars is finite (a NaN or an
    infinity anywhere makes the sum non-finite)."""
    s = x + y
    for arr in (a, b, c, d, e, f, g, h):
        for i in range(arr.shape[0]):
            s += arr[i]
    return math.isfinite(s)


__all__ = ["all_finite"]
