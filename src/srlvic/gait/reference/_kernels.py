"""Compiled (numba) helper of the phase estimator: the two Fourier series of one tick.

:meth:`srlvic.gait.reference.phase.PhaseEstimator._series` is called every control tick (the
mean cycle in warm-up, the asymmetry correction after it); in Python its loop over the
harmonics costs ≈ 17 µs a tick (2 s of the 5 s that building a 120 s reference takes). This is
the same loop, the same operations in the same order, compiled."""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)  # type: ignore[misc]
def series(phi: float, sh: Array, sq: Array, k: int) -> tuple[float, float, float, float]:
    """Values and φ-derivatives [per cycle] of the hip and knee series ``sh``, ``sq`` (each
    ``2k + 1`` coefficients: mean, then cosine and sine of each harmonic) at phase ``phi``."""
    ang = TWO_PI * phi
    c1 = math.cos(ang)
    s1 = math.sin(ang)
    ck, sk = 1.0, 0.0
    h = sh[0]
    q = sq[0]
    dh = 0.0
    dq = 0.0
    for m in range(1, k + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        ah, bh = sh[2 * m - 1], sh[2 * m]
        ak, bk = sq[2 * m - 1], sq[2 * m]
        h += ah * ck + bh * sk
        q += ak * ck + bk * sk
        w = TWO_PI * m
        dh += w * (bh * ck - ah * sk)
        dq += w * (bk * ck - ak * sk)
    return h, q, dh, dq
