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

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)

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


# -- the whole reference of a recording ------------------------------------------------------------
P_DT, P_KP, P_KI, P_F0, P_C0, P_A0, P_PSI0, P_STEP, P_ADAPT, P_DELAY = range(10)
"""Indices of the estimator's constants in ``par`` (:func:`reference`); ``P_DELAY``: 1 in
``"delay"`` mode, 0 in ``"cycle"`` mode."""
P_SIZE = 10


@numba.njit(cache=True)  # type: ignore[misc]
def _measured_phase(hip: float, rate: float, c: float, a: float, f: float, psi0: float,
                    table: Array) -> float:  # fmt: skip
    """:meth:`PhaseEstimator.measured_phase`."""
    z = (hip - c) / a
    w = -rate / (a * TWO_PI * f)
    rel = (math.atan2(w, z) - psi0) % TWO_PI
    n_tab = table.shape[0] - 1
    x = rel * (n_tab / TWO_PI)
    j = int(x)
    if j >= n_tab:
        j = n_tab - 1
    fr = x - j
    return (table[j] + fr * (table[j + 1] - table[j])) % 1.0


@numba.njit(cache=True)  # type: ignore[misc]
def reference(
    x_h: Array, par: Array, ch: Array, ck: Array, ah: Array, ak: Array, table: Array, k: int,
    n_buf: int, asym: bool, a_diff: float, lag_rate: float, blend_s: float,
    q: Array, v: Array, acc: Array,
) -> None:  # fmt: skip
    """:func:`srlvic.gait.reference.estimators.reference_trajectory` with a
    :class:`~srlvic.gait.reference.phase.PhaseEstimator` fresh from ``reset()``: every sample of
    the healthy leg's state ``x_h`` (N, 4) through ``update`` (same operations, same order), the
    desired ``q``, ``v`` (N, 2) and ``acc`` (N, 2) by the causal differentiator (pole
    ``a_diff``). ``table`` is the portrait table (its length ``TABLE_SIZE + 1``)."""
    dt, kp, ki = par[P_DT], par[P_KP], par[P_KI]
    adapt = par[P_ADAPT] != 0.0
    delay_mode = par[P_DELAY] != 0.0
    step, psi0 = par[P_STEP], par[P_PSI0]
    c, a, f = par[P_C0], par[P_A0], par[P_F0]
    c0, a0 = par[P_C0], par[P_A0]
    phi = 0.0
    started = False
    hmax, hmin = -math.inf, math.inf
    head, count, ticks, wraps = -1, 0, 0, 0
    period = 1.0 / par[P_F0]
    lag, blend = -1.0, 0.0
    buf = np.zeros(4 * n_buf)
    prev0 = prev1 = s10 = s11 = s20 = s21 = 0.0
    b_diff = 1.0 - a_diff
    inv_dt = 1.0 / dt
    for n in range(x_h.shape[0]):
        hip, rate = x_h[n, 0], x_h[n, 2]
        # -- _track
        pm = _measured_phase(hip, rate, c, a, f, psi0, table)
        if not started:
            phi = pm
            started = True
        else:
            e = pm - phi
            e -= math.floor(e + 0.5)
            f += dt * ki * e
            if f < 0.3:
                f = 0.3
            elif f > 2.0:
                f = 2.0
            ph = phi + dt * (f + kp * e)
            ticks += 1
            if ph >= 1.0 or ph < 0.0:
                ph %= 1.0
                if ph < 0.5:
                    if wraps >= 1:
                        p = ticks * dt
                        plausible = wraps < 2 or abs(p - period) < 0.3 * period
                        if 0.5 / 2.0 < p < 1.0 / 0.3 and plausible:
                            period = p
                    wraps += 1
                    ticks = 0
                if adapt and hmax > hmin and ph < 0.5:
                    half = 0.5 * (hmax - hmin)
                    if half > 0.05:
                        c += 0.5 * (0.5 * (hmax + hmin) - c)
                        a += 0.5 * (half - a)
                    hmax = -math.inf
                    hmin = math.inf
            phi = ph
        if hip > hmax:
            hmax = hip
        if hip < hmin:
            hmin = hip
        # -- update
        use_cycle = not delay_mode
        blending = False
        w = 1.0
        d0 = d1 = d2 = d3 = 0.0
        if delay_mode:
            head = (head + 1) % n_buf
            bi = 4 * head
            buf[bi] = hip
            buf[bi + 1] = x_h[n, 1]
            buf[bi + 2] = x_h[n, 2]
            buf[bi + 3] = x_h[n, 3]
            if count < n_buf:
                count += 1
            per = period if wraps >= 2 else 1.0 / f
            target = step * per / dt
            if lag < 0.0:
                lag = target
            else:
                dl = target - lag
                if dl > lag_rate:
                    dl = lag_rate
                elif dl < -lag_rate:
                    dl = -lag_rate
                lag += dl
            if lag > count - 1:
                use_cycle = True
            else:
                j = int(lag)
                fr = lag - j
                i0 = 4 * ((head - j) % n_buf)
                i1 = 4 * ((head - j - 1) % n_buf)
                g = 1.0 - fr
                if asym:
                    h, kk, dh, dk = series(phi, ah, ak, k)
                else:
                    h, kk, dh, dk = 0.0, 0.0, 0.0, 0.0
                d0 = g * buf[i0] + fr * buf[i1] + h
                d1 = g * buf[i0 + 1] + fr * buf[i1 + 1] + kk
                d2 = g * buf[i0 + 2] + fr * buf[i1 + 2] + dh * f
                d3 = g * buf[i0 + 3] + fr * buf[i1 + 3] + dk * f
                w = blend
                if w < 1.0:
                    w = min(1.0, w + dt / blend_s)
                    blend = w
                    use_cycle = True
                    blending = True
        if use_cycle:
            h, kk, dh, dk = series(phi, ch, ck, k)
            if adapt:
                scale = a / a0
                mean = ch[0]
                o0 = mean + (h - mean) * scale + (c - c0)
                o2 = dh * f * scale
            else:
                o0 = h
                o2 = dh * f
            o1 = kk
            o3 = dk * f
            if blending:
                o0 += w * (d0 - o0)
                o1 += w * (d1 - o1)
                o2 += w * (d2 - o2)
                o3 += w * (d3 - o3)
        else:
            o0, o1, o2, o3 = d0, d1, d2, d3
        q[n, 0], q[n, 1], v[n, 0], v[n, 1] = o0, o1, o2, o3
        # -- CausalDifferentiator.update on v
        if n == 0:
            prev0, prev1 = o2, o3
        dd = (o2 - prev0) * inv_dt
        prev0 = o2
        s10 = a_diff * s10 + b_diff * dd
        s20 = a_diff * s20 + b_diff * s10
        dd = (o3 - prev1) * inv_dt
        prev1 = o3
        s11 = a_diff * s11 + b_diff * dd
        s21 = a_diff * s21 + b_diff * s11
        acc[n, 0], acc[n, 1] = s20, s21


@numba.njit(cache=True)  # type: ignore[misc]
def fourier_all(coef: Array, phase: Array, out: Array) -> None:
    """A Fourier series (``2k + 1`` coefficients) and its first two φ-derivatives [per cycle,
    per cycle²] at every ``phase``, into the rows of ``out`` (3 × n), all three in one pass by
    the angle-addition recurrence (what :func:`srlvic.gait.reference.phase.fourier_eval`
    returns a row of)."""
    k = (coef.shape[0] - 1) // 2
    for i in range(phase.shape[0]):
        ang = TWO_PI * phase[i]
        c1 = math.cos(ang)
        s1 = math.sin(ang)
        ck, sk = 1.0, 0.0
        x = coef[0]
        d1 = 0.0
        d2 = 0.0
        for m in range(1, k + 1):
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            a, b = coef[2 * m - 1], coef[2 * m]
            w = TWO_PI * m
            v = a * ck + b * sk
            x += v
            d1 += w * (b * ck - a * sk)
            d2 -= w * w * v
        out[0, i] = x
        out[1, i] = d1
        out[2, i] = d2
