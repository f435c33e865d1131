"""Compiled (numba) tick of the RSG-IPGN phase source: feature push, forward pass, label, dwell.

The NumPy path (:class:`~srlvic.learn.features.FeatureExtractor` and
:class:`~srlvic.learn.network.MLP`) is the reference; :func:`network_tick` computes the same
features (bit for bit: the same copies and the same rate arithmetic) and the same logits (to
rounding: the dot products are summed in another order) in one call, without allocating (issue 7).

Everything the kernel reads or writes sits in two preallocated vectors made by :func:`pack`, so
that a tick passes few arrays (each array argument costs the dispatcher some 0.1 µs):

- ``buf`` (float64): the folded weights of every layer, *transposed* to (in, out) so that the
  forward pass runs as ``h += x[i] · W[i, :]`` over contiguous rows (vectorisable without
  reassociating a sum); the biases; the force ring buffer; the feature vector; each layer's output
  (the last one: the logits).
- ``meta`` (int64): sizes, offsets into ``buf``, the lags and the mutable state (ring position,
  current label, dwell candidate and count); see the ``M_*`` indices.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)

Array = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

N_BASE = 6
"""Features of the current tick before the force history (``f, df, e_hip, ed_hip, e_knee,
ed_knee``; :data:`~srlvic.learn.features.BASE_FEATURES`)."""

# -- meta vector ------------------------------------------------------------------------------------
M_LAYERS = 0
"""Number of dense layers."""
M_RELU = 1
"""1: hidden activation ReLU, 0: tanh."""
M_RING_N = 2
"""Length of the force ring buffer [ticks]."""
M_RATE_K = 3
"""Window of the force rate [ticks]."""
M_N_LAGS = 4
"""Number of force-history lags."""
M_MIN_DWELL = 5
"""Minimum dwell [ticks] (0: off)."""
M_POS = 6
"""State: ring index of the newest force sample (−1 before the first tick)."""
M_CUR = 7
"""State: current (dwell-filtered) label."""
M_CAND = 8
"""State: candidate label of the dwell filter (−1: none)."""
M_COUNT = 9
"""State: ticks the candidate has been answered."""
M_OFF_RING = 10
"""Offset of the ring buffer in ``buf``."""
M_OFF_X = 11
"""Offset of the feature vector in ``buf``."""
M_OFF_RATE = 12
"""Offset of ``1 / (rate_ticks · dt)`` in ``buf``."""
M_PERIOD = 13
"""Classify every this many ticks (1: every tick); the label is held in between."""
M_TICK = 14
"""State: ticks since the last classification (0: classify at this tick)."""
M_LAYER0 = 16
"""First layer record: ``n_in, n_out, offset of W (in, out), offset of b, offset of h``."""
LAYER_REC = 5


def pack(
    layers: list[tuple[Array, Array]],
    relu: bool,
    lags: tuple[int, ...],
    rate_ticks: int,
    dt: float,
    min_dwell: int,
    period: int = 1,
) -> tuple[Array, IntArray]:
    """``buf`` and ``meta`` for :func:`network_tick` from the folded layers ``(W (out, in), b)``
    of :class:`~srlvic.learn.network.MLP`, the feature layout and the classification ``period``
    [ticks]; state as after :func:`reset`."""
    n_ring = max(max(lags), rate_ticks) + 1
    n_x = N_BASE + len(lags)
    n_layers = len(layers)
    off_lags = M_LAYER0 + LAYER_REC * n_layers
    meta = np.zeros(off_lags + len(lags), dtype=np.int64)
    meta[M_LAYERS] = n_layers
    meta[M_RELU] = 1 if relu else 0
    meta[M_RING_N] = n_ring
    meta[M_RATE_K] = rate_ticks
    meta[M_N_LAGS] = len(lags)
    meta[M_MIN_DWELL] = max(0, int(min_dwell))
    meta[M_PERIOD] = max(1, int(period))
    meta[off_lags:] = np.asarray(lags, dtype=np.int64)
    size = 1 + n_ring + n_x + sum(W.size + 2 * W.shape[0] for W, _ in layers)
    buf = np.zeros(size)
    off = 0
    meta[M_OFF_RATE] = off
    buf[off] = 1.0 / (rate_ticks * dt)
    off += 1
    meta[M_OFF_RING] = off
    off += n_ring
    meta[M_OFF_X] = off
    off += n_x
    width = n_x
    for i, (W, b) in enumerate(layers):
        n_out, n_in = W.shape
        if n_in != width or b.shape != (n_out,):
            raise ValueError(f"layer {i}: W {W.shape}, b {b.shape} do not chain from {width}")
        rec = M_LAYER0 + LAYER_REC * i
        meta[rec] = n_in
        meta[rec + 1] = n_out
        meta[rec + 2] = off
        buf[off : off + W.size] = np.ascontiguousarray(np.asarray(W, dtype=np.float64).T).ravel()
        off += W.size
        meta[rec + 3] = off
        buf[off : off + n_out] = b
        off += n_out
        meta[rec + 4] = off
        off += n_out
        width = n_out
    reset(buf, meta)
    return buf, meta


def reset(buf: Array, meta: IntArray) -> None:
    """Start of a run: empty history (0 N), zero features and outputs, swing, no dwell candidate."""
    o = int(meta[M_OFF_RING])
    buf[o : o + int(meta[M_RING_N])] = 0.0
    ox = int(meta[M_OFF_X])
    buf[ox : ox + N_BASE + int(meta[M_N_LAGS])] = 0.0
    for i in range(int(meta[M_LAYERS])):
        rec = M_LAYER0 + LAYER_REC * i
        oh = int(meta[rec + 4])
        buf[oh : oh + int(meta[rec + 1])] = 0.0
    meta[M_POS] = -1
    meta[M_CUR] = 0
    meta[M_CAND] = -1
    meta[M_COUNT] = 0
    meta[M_TICK] = 0


def views(buf: Array, meta: IntArray) -> tuple[Array, Array]:
    """The feature vector and the logits inside ``buf`` (views, valid after each tick)."""
    ox = int(meta[M_OFF_X])
    x = buf[ox : ox + N_BASE + int(meta[M_N_LAGS])]
    rec = M_LAYER0 + LAYER_REC * (int(meta[M_LAYERS]) - 1)
    oh = int(meta[rec + 4])
    return x, buf[oh : oh + int(meta[rec + 1])]


@numba.njit(cache=True, inline="always")  # type: ignore[misc]
def _dense(W: Array, b: Array, x: Array, h: Array, activation: int) -> None:
    """``h = act(b + xᵀ W)`` for ``W`` of shape (in, out): row by row, each an ``axpy`` over
    contiguous memory (vectorised); ``activation`` 0 none, 1 ReLU, 2 tanh."""
    n_in, n_out = W.shape
    for j in range(n_out):
        h[j] = 0.0
    for i in range(n_in):
        xi = x[i]
        for j in range(n_out):
            h[j] += xi * W[i, j]
    for j in range(n_out):
        h[j] += b[j]
    if activation == 1:
        for j in range(n_out):
            if h[j] < 0.0:
                h[j] = 0.0
    elif activation == 2:
        for j in range(n_out):
            h[j] = math.tanh(h[j])


@numba.njit(cache=True, inline="always")  # type: ignore[misc]
def network_tick(
    buf: Array, meta: IntArray, q_d: Array, v_d: Array, q_s: Array, v_s: Array, f: float
) -> int:
    """One tick: push the measurements into the ring buffer and the feature vector; on a
    classification tick (every ``meta[M_PERIOD]`` ticks from the reset) run the layers, pick the
    label (ties to the lower class, as the NumPy path) and apply the dwell filter (which counts
    classifications); returns the label (0 SW, 1 CM, 2 ST), held between classifications."""
    # features (FeatureExtractor.push)
    n = meta[M_RING_N]
    p = meta[M_POS] + 1
    if p == n:
        p = 0
    meta[M_POS] = p
    o_r = meta[M_OFF_RING]
    buf[o_r + p] = f
    ox = meta[M_OFF_X]
    buf[ox] = f
    q = p - meta[M_RATE_K]
    if q < 0:
        q += n
    buf[ox + 1] = (f - buf[o_r + q]) * buf[meta[M_OFF_RATE]]
    buf[ox + 2] = q_d[0] - q_s[0]
    buf[ox + 3] = v_d[0] - v_s[0]
    buf[ox + 4] = q_d[1] - q_s[1]
    buf[ox + 5] = v_d[1] - v_s[1]
    n_lags = meta[M_N_LAGS]
    off_lags = M_LAYER0 + LAYER_REC * meta[M_LAYERS]
    for j in range(n_lags):
        k = p - meta[off_lags + j]
        if k < 0:
            k += n
        buf[ox + N_BASE + j] = buf[o_r + k]
    # classification period: hold the label in between
    per = meta[M_PERIOD]
    if per > 1:
        t = meta[M_TICK]
        meta[M_TICK] = t + 1 if t + 1 < per else 0
        if t != 0:
            return meta[M_CUR]
    # forward pass (MLP.logits_into), one layer after the other
    n_layers = meta[M_LAYERS]
    relu = meta[M_RELU] == 1
    x = buf[ox : ox + N_BASE + n_lags]
    for layer in range(n_layers):
        rec = M_LAYER0 + LAYER_REC * layer
        n_in = meta[rec]
        n_out = meta[rec + 1]
        o_w = meta[rec + 2]
        o_b = meta[rec + 3]
        o_h = meta[rec + 4]
        h = buf[o_h : o_h + n_out]
        _dense(
            buf[o_w : o_w + n_in * n_out].reshape((n_in, n_out)),
            buf[o_b : o_b + n_out],
            x,
            h,
            0 if layer == n_layers - 1 else (1 if relu else 2),
        )
        x = h
    # label (NetworkPhaseSource.update) and dwell (_dwell_step)
    z0 = x[0]
    z1 = x[1]
    z2 = x[2]
    lab = 0 if (z0 >= z1 and z0 >= z2) else (1 if z1 >= z2 else 2)
    md = meta[M_MIN_DWELL]
    if md > 0:
        cur = meta[M_CUR]
        if lab == cur:
            meta[M_CAND] = -1
            meta[M_COUNT] = 0
        else:
            if lab != meta[M_CAND]:
                meta[M_CAND] = lab
                meta[M_COUNT] = 0
            meta[M_COUNT] += 1
            if meta[M_COUNT] > md:
                meta[M_CUR] = lab
                meta[M_CAND] = -1
                meta[M_COUNT] = 0
        lab = meta[M_CUR]
    else:
        meta[M_CUR] = lab
    return lab


__all__ = ["network_tick", "pack", "reset", "views"]
