"""Phase-based reference: an online gait-phase estimate of the healthy leg drives the SRL side's
calibrated mean cycle.

A static map of the healthy leg's current state cannot represent the half-cycle shift between
the legs (the knee especially has two peaks per stride); a phase can. The estimator
(:class:`PhaseEstimator`) does, each control tick, with plain float math:

1. **Phase portrait of the thigh.** ``z = (θ_hip − c)/A`` and ``w = −θ̇_hip/(A·2π f̂)``, with the
   hip's running centre ``c`` and half-range ``A`` and the current stride frequency ``f̂``; the
   portrait angle ``ψ = atan2(w, z)`` goes once round per stride (Quintero, Villarreal & Gregg
   2016/2018 use the same thigh portrait for prosthesis control).
2. **Calibrated phase map.** The portrait of the calibration's mean cycle is not a circle, so ψ is
   mapped to the gait phase φ ∈ [0, 1) (0 = healthy heel strike) through the monotone table
   φ(ψ) computed from that mean cycle.
3. **Phase-locked loop.** ``φ̂ ← φ̂ + dt·(f̂ + k_p e)``, ``f̂ ← f̂ + dt·k_i e`` with
   ``e = wrap(φ_m − φ̂)``: a type-2 loop (critically damped, natural frequency 0.5 Hz by default)
   that follows a constant cadence without lag and smooths the portrait's ripple. ``f̂`` is kept
   within 0.3–2 Hz.
4. **Adaptation.** Once per stride (when φ̂ wraps), ``c`` and ``A`` move half-way to the last
   stride's hip centre and half-range. The SRL hip's output is shifted by ``c − c₀`` (the
   healthy hip's offset from the calibration's; a symmetric walker's other hip shares it) and
   scaled about its mean by ``A/A₀``.
5. **Output.** ``x̂_s = [F_hip(φ̂), F_knee(φ̂), F'_hip(φ̂)·f̂, F'_knee(φ̂)·f̂]`` from the Fourier
   series ``F`` of the SRL side's mean cycle on the healthy leg's phase: the half-cycle shift is
   in the calibration itself.

The calibration (:class:`PhaseCalibration`, fitted by :func:`fit_phase`) holds the mean cycles of
both legs on the healthy leg's phase as Fourier coefficients (12 harmonics), the mean stride time
and the portrait table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from srlvic.gait.reference.metrics import Score

Array = npt.NDArray[np.float64]

N_HARMONICS = 12
"""Fourier harmonics of the mean cycles."""
TABLE_SIZE = 360
"""Points of the portrait-angle → phase table."""
TWO_PI = 2.0 * math.pi


def fourier_coefficients(cycle: Array, k: int = N_HARMONICS) -> Array:
    """Coefficients ``[a0, a1, b1, …, ak, bk]`` of one period sampled at φ = j/n, j = 0…n−1.

    ``x(φ) = a0 + Σ a_m cos(2πmφ) + b_m sin(2πmφ)``.
    """
    x = np.asarray(cycle, dtype=float)
    n = x.shape[0]
    if n < 2 * k + 1:
        raise ValueError(f"a cycle of {n} samples cannot hold {k} harmonics")
    spec = np.fft.rfft(x) / n
    out = np.zeros(2 * k + 1)
    out[0] = spec[0].real
    for m in range(1, k + 1):
        out[2 * m - 1] = 2.0 * spec[m].real
        out[2 * m] = -2.0 * spec[m].imag
    return out


def fourier_eval(coef: Array, phase: Array, deriv: int = 0) -> Array:
    """Fourier series (or its ``deriv``-th derivative with respect to φ, per cycle) at ``phase``.

    The harmonics ``cos 2πmφ, sin 2πmφ`` come from the first by the angle-addition recurrence
    (one cosine and one sine per sample, not one per harmonic; the same values to ~1e-15·m), in
    :func:`srlvic.gait.reference._kernels.fourier_all`, which gives all three at once."""
    if deriv not in (0, 1, 2):
        raise ValueError("deriv must be 0, 1 or 2")
    from srlvic.gait.reference._kernels import fourier_all  # numba only once a series is used

    coef = np.ascontiguousarray(coef, dtype=float)
    phase = np.asarray(phase, dtype=float)
    flat = np.ascontiguousarray(phase.ravel())
    out = np.empty((3, flat.shape[0]))
    fourier_all(coef, flat, out)
    return out[deriv].reshape(phase.shape)


@dataclass(frozen=True)
class PhaseCalibration:
    """Mean cycles on the healthy leg's phase, stride time and portrait table."""

    healthy_hip: Array
    """Fourier coefficients of the healthy hip's mean cycle [rad]."""
    healthy_knee: Array
    """… healthy knee [rad]."""
    srl_hip: Array
    """… SRL-side hip on the healthy phase [rad]."""
    srl_knee: Array
    """… SRL-side knee on the healthy phase [rad]."""
    stride_time: float
    """Mean stride time of the calibration recordings [s]."""
    hip_centre: float
    """Centre of the healthy hip's mean cycle, (max + min)/2 [rad]."""
    hip_half_range: float
    """Half-range of the healthy hip's mean cycle [rad]."""
    psi0: float
    """Portrait angle at the heel strike [rad]."""
    table: Array
    """Phase φ at portrait angles ψ − ψ0 = 2π j / TABLE_SIZE, j = 0 … TABLE_SIZE (monotone)."""
    step_phase: float = 0.5
    """Phase of the SRL-side heel strike in the healthy leg's cycle [cycles]."""
    asym_hip: Array = field(default_factory=lambda: np.zeros(2 * N_HARMONICS + 1))
    """Fourier coefficients of the mean hip asymmetry srl(φ) − healthy(φ − step_phase) [rad]."""
    asym_knee: Array = field(default_factory=lambda: np.zeros(2 * N_HARMONICS + 1))
    """… of the knee [rad]."""
    healthy_side: str = "left"
    report: Score | None = None
    sources: tuple[dict[str, str], ...] = ()
    info: dict[str, Any] = field(default_factory=dict)
    kind: str = "phase"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "kind": "phase",
            "version": 1,
            "units": "angles rad; phase in cycles (0 = healthy heel strike); Fourier "
            "x(φ) = a0 + Σ a_m cos 2πmφ + b_m sin 2πmφ stored as [a0, a1, b1, …]",
            "harmonics": (self.srl_hip.shape[0] - 1) // 2,
            "healthy_hip": self.healthy_hip.tolist(),
            "healthy_knee": self.healthy_knee.tolist(),
            "srl_hip": self.srl_hip.tolist(),
            "srl_knee": self.srl_knee.tolist(),
            "stride_time_s": self.stride_time,
            "hip_centre": self.hip_centre,
            "hip_half_range": self.hip_half_range,
            "psi0": self.psi0,
            "table": self.table.tolist(),
            "step_phase": self.step_phase,
            "asym_hip": self.asym_hip.tolist(),
            "asym_knee": self.asym_knee.tolist(),
            "healthy_side": self.healthy_side,
            "report": None if self.report is None else self.report.to_dict(),
            "sources": list(self.sources),
            "info": self.info,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PhaseCalibration:
        """Inverse of :meth:`to_dict` (validates)."""
        keys = (
            "healthy_hip",
            "healthy_knee",
            "srl_hip",
            "srl_knee",
            "asym_hip",
            "asym_knee",
            "table",
        )
        arrs = {k: np.asarray(d[k], dtype=float) for k in keys}
        n = arrs["srl_hip"].shape[0]
        for k in ("healthy_hip", "healthy_knee", "srl_hip", "srl_knee", "asym_hip", "asym_knee"):
            if (
                arrs[k].ndim != 1
                or arrs[k].shape[0] != n
                or n % 2 != 1
                or not np.all(np.isfinite(arrs[k]))
            ):
                raise ValueError(
                    f"phase calibration: {k} must hold 2K+1 finite Fourier coefficients like srl_hip"
                )
        tab = arrs["table"]
        if tab.shape != (TABLE_SIZE + 1,) or np.any(np.diff(tab) < -1e-12):
            raise ValueError(
                f"phase calibration: table must be {TABLE_SIZE + 1} non-decreasing phases"
            )
        st = float(d["stride_time_s"])
        if not (0.3 < st < 5.0):
            raise ValueError(f"phase calibration: stride_time_s = {st}: must lie in 0.3 … 5 s")
        sp = float(d["step_phase"])
        if not (0.2 < sp < 0.8):
            raise ValueError(f"phase calibration: step_phase = {sp}: must lie in 0.2 … 0.8 cycles")
        rep = d.get("report")
        return cls(
            healthy_hip=arrs["healthy_hip"],
            healthy_knee=arrs["healthy_knee"],
            srl_hip=arrs["srl_hip"],
            srl_knee=arrs["srl_knee"],
            asym_hip=arrs["asym_hip"],
            asym_knee=arrs["asym_knee"],
            table=arrs["table"],
            step_phase=sp,
            stride_time=st,
            hip_centre=float(d["hip_centre"]),
            hip_half_range=float(d["hip_half_range"]),
            psi0=float(d["psi0"]),
            healthy_side=str(d.get("healthy_side", "left")),
            report=None if rep is None else Score.from_dict(rep),
            sources=tuple(d.get("sources", ())),
            info=dict(d.get("info", {})),
        )


def portrait_table(hip_coef: Array) -> tuple[float, float, float, Array]:
    """``(centre, half_range, ψ0, table)`` of a hip mean cycle (see the module docstring)."""
    from srlvic.gait.reference._kernels import fourier_all

    phi = np.arange(4000) / 4000
    series = np.empty((3, phi.shape[0]))
    fourier_all(np.ascontiguousarray(hip_coef, dtype=float), phi, series)  # one pass for both
    th, dth = series[0], series[1]  # [rad], [rad per cycle]
    c = 0.5 * (th.max() + th.min())
    a = 0.5 * (th.max() - th.min())
    if a <= 1e-3:
        raise ValueError("phase calibration: the healthy hip does not move (range below 0.1°)")
    z = (th - c) / a
    w = -dth / (a * TWO_PI)
    psi = np.unwrap(np.arctan2(w, z))
    psi0 = float(psi[0])
    rel = psi - psi0
    if rel[-1] < 0:
        raise ValueError("phase calibration: the hip's phase portrait turns the wrong way")
    total = rel[-1] + (rel[1] - rel[0])
    if abs(total - TWO_PI) > 0.5:
        raise ValueError(
            f"phase calibration: the hip's phase portrait does not go once round the centre per stride "
            f"({math.degrees(total):.0f}°)"
        )
    rel = np.maximum.accumulate(rel)
    phi_ext = np.concatenate([phi, [1.0]])
    rel_ext = np.concatenate([rel, [TWO_PI]])
    grid = np.linspace(0.0, TWO_PI, TABLE_SIZE + 1)
    # np.interp needs strictly increasing x: nudge flat parts
    rel_ext = rel_ext + np.arange(rel_ext.shape[0]) * 1e-12
    table = np.interp(grid, rel_ext, phi_ext)
    return float(c), float(a), psi0, table


def shift_series(coef: Array, s: float) -> Array:
    """Coefficients of ``x(φ − s)`` from those of ``x(φ)``."""
    out = np.array(coef, dtype=float)
    k = (out.shape[0] - 1) // 2
    for m in range(1, k + 1):
        a, b = coef[2 * m - 1], coef[2 * m]
        c, sn = math.cos(TWO_PI * m * s), math.sin(TWO_PI * m * s)
        out[2 * m - 1] = a * c - b * sn
        out[2 * m] = a * sn + b * c
    return out


def fit_phase_from_cycles(
    healthy: Array, srl: Array, stride_time: float, step_phase: float = 0.5, k: int = N_HARMONICS
) -> PhaseCalibration:
    """Calibration from normalised cycles (n_strides, n, 2) of hip and knee [rad] on the healthy phase.

    ``step_phase`` [cycles] is where the SRL-side heel strike falls in the healthy cycle.
    """
    mh = np.mean(np.asarray(healthy), axis=0)
    ms = np.mean(np.asarray(srl), axis=0)
    coefs = [fourier_coefficients(m, k) for m in (mh[:, 0], mh[:, 1], ms[:, 0], ms[:, 1])]
    c, a, psi0, table = portrait_table(coefs[0])
    asym_hip = coefs[2] - shift_series(coefs[0], step_phase)
    asym_knee = coefs[3] - shift_series(coefs[1], step_phase)
    return PhaseCalibration(
        step_phase=float(step_phase),
        asym_hip=asym_hip,
        asym_knee=asym_knee,
        healthy_hip=coefs[0],
        healthy_knee=coefs[1],
        srl_hip=coefs[2],
        srl_knee=coefs[3],
        stride_time=float(stride_time),
        hip_centre=c,
        hip_half_range=a,
        psi0=psi0,
        table=table,
    )


LAG_RATE = 0.1
"""Largest change of the delay-mode lag per tick [ticks/tick]: a ±10 % time warp of the replay."""
BLEND_S = 0.2
"""Cross-fade from the warm-up's mean cycle to the delayed replay [s]."""


class PhaseEstimator:
    """Online phase-based reference (see the module docstring).

    Args:
        calibration: the mean cycles and table.
        dt: control period [s].
        mode: ``"delay"`` — the healthy leg's own recent motion, delayed by the step phase times
            the last stride's duration (timed by the estimated phase's wraps), plus the
            calibrated mean asymmetry at the current phase (the mean cycle until half a stride of
            history has been seen);
            ``"cycle"`` — the SRL side's calibrated mean cycle at the current phase.
        asymmetry: weight of the calibrated asymmetry in ``"delay"`` mode (0: none, 1: full).
        bandwidth: natural frequency of the phase-locked loop [Hz].
        adapt: adapt the hip centre and range once per stride (and, in ``"cycle"`` mode,
            shift/scale the SRL hip).
    """

    kind = "phase"

    def __init__(
        self,
        calibration: PhaseCalibration,
        dt: float = 0.001,
        mode: str = "delay",
        asymmetry: float = 1.0,
        bandwidth: float = 0.5,
        adapt: bool = True,
    ) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: must be a positive control period [s]")
        if not (bandwidth > 0 and math.isfinite(bandwidth)):
            raise ValueError(f"bandwidth = {bandwidth!r}: must be positive [Hz]")
        if mode not in ("delay", "cycle"):
            raise ValueError(f"mode = {mode!r}: must be 'delay' or 'cycle'")
        self.calibration = calibration
        self.dt = float(dt)
        self.mode = mode
        self.asymmetry = float(asymmetry)
        self.adapt = bool(adapt)
        wn = TWO_PI * bandwidth
        self._kp = 2.0 * wn
        self._ki = wn * wn
        cal = calibration
        self._k = (cal.srl_hip.shape[0] - 1) // 2
        self._ch = [float(v) for v in cal.srl_hip]
        self._ck = [float(v) for v in cal.srl_knee]
        self._ah = [float(v) * self.asymmetry for v in cal.asym_hip]
        self._ak = [float(v) * self.asymmetry for v in cal.asym_knee]
        self._ch_a, self._ck_a, self._ah_a, self._ak_a = (
            np.array(x, dtype=float) for x in (self._ch, self._ck, self._ah, self._ak)
        )
        from srlvic.gait.reference._kernels import series  # numba only once an estimator runs

        self._series_kernel = series
        self._table = [float(v) for v in cal.table]
        self._f0 = 1.0 / cal.stride_time
        self._c0 = cal.hip_centre
        self._a0 = cal.hip_half_range
        self._psi0 = cal.psi0
        self._step = cal.step_phase
        # history of x_h for the delay: long enough for half of the slowest stride (0.3 Hz)
        self._nbuf = math.ceil(self._step / 0.3 / self.dt) + 3
        self._buf = [0.0] * (4 * self._nbuf)
        self._out = np.zeros(4)
        self.reset()

    def set_dt(self, dt: float) -> None:
        """Change the control period [s] (re-sizes the history; resets the estimator)."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: must be a positive control period [s]")
        self.dt = float(dt)
        self._nbuf = math.ceil(self._step / 0.3 / self.dt) + 3
        self._buf = [0.0] * (4 * self._nbuf)
        self.reset()

    def reset(self) -> None:
        """Start over: calibration centre, range and cadence; the phase is taken from the next sample."""
        self._c = self._c0
        self._a = self._a0
        self._f = self._f0
        self._phi = 0.0
        self._started = False
        self._max = -math.inf
        self._min = math.inf
        self._head = -1
        self._count = 0
        self._ticks = 0
        self._period = 1.0 / self._f0
        self._wraps = 0
        self._lag = -1.0
        self._blend = 0.0

    def trajectory(self, x_h: Array, accel_cutoff: float) -> tuple[Array, Array, Array]:
        """``q_d, q̇_d, q̈_d`` (each (N, 2)) of the healthy leg's states ``x_h`` (N, 4) fed one by
        one from :meth:`reset` through :meth:`update`, with ``q̈_d`` from ``q̇_d`` by a
        :class:`~srlvic.gait.signal.filters.CausalDifferentiator` of cutoff ``accel_cutoff``
        [Hz]: the same operations in the same order, compiled
        (:func:`srlvic.gait.reference._kernels.reference`; 120 s of walk in milliseconds, not
        seconds). The estimator is left reset."""
        from srlvic.gait.reference import _kernels as kn

        if not (accel_cutoff > 0.0 and math.isfinite(accel_cutoff)):
            raise ValueError(f"accel_cutoff = {accel_cutoff!r}: must be positive [Hz]")
        x = np.ascontiguousarray(x_h, dtype=float)
        if x.ndim != 2 or x.shape[1] != 4:
            raise ValueError(f"x_h has shape {x.shape}: expected (N, 4)")
        self.reset()
        par = np.zeros(kn.P_SIZE)
        par[kn.P_DT], par[kn.P_KP], par[kn.P_KI] = self.dt, self._kp, self._ki
        par[kn.P_F0], par[kn.P_C0], par[kn.P_A0] = self._f0, self._c0, self._a0
        par[kn.P_PSI0], par[kn.P_STEP] = self._psi0, self._step
        par[kn.P_ADAPT] = 1.0 if self.adapt else 0.0
        par[kn.P_DELAY] = 1.0 if self.mode == "delay" else 0.0
        n = x.shape[0]
        q, v, a = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
        kn.reference(
            x, par, self._ch_a, self._ck_a, self._ah_a, self._ak_a, np.array(self._table),
            self._k, self._nbuf, self.asymmetry != 0.0,
            math.exp(-2.0 * math.pi * accel_cutoff * self.dt), LAG_RATE, BLEND_S, q, v, a,
        )  # fmt: skip
        return q, v, a

    @property
    def phase(self) -> float:
        """Current phase estimate [cycles, 0 … 1)."""
        return self._phi

    @property
    def frequency(self) -> float:
        """Current stride frequency estimate [Hz]."""
        return self._f

    def measured_phase(self, hip: float, hip_rate: float) -> float:
        """Phase [cycles] read from the portrait of one hip sample (no filtering)."""
        z = (hip - self._c) / self._a
        w = -hip_rate / (self._a * TWO_PI * self._f)
        rel = (math.atan2(w, z) - self._psi0) % TWO_PI
        x = rel * (TABLE_SIZE / TWO_PI)
        j = int(x)
        if j >= TABLE_SIZE:
            j = TABLE_SIZE - 1
        fr = x - j
        tab = self._table
        return (tab[j] + fr * (tab[j + 1] - tab[j])) % 1.0

    def _track(self, hip: float, hip_rate: float) -> None:
        pm = self.measured_phase(hip, hip_rate)
        if not self._started:
            self._phi = pm
            self._started = True
        else:
            e = pm - self._phi
            e -= math.floor(e + 0.5)
            self._f += self.dt * self._ki * e
            if self._f < 0.3:
                self._f = 0.3
            elif self._f > 2.0:
                self._f = 2.0
            phi = self._phi + self.dt * (self._f + self._kp * e)
            self._ticks += 1
            if phi >= 1.0 or phi < 0.0:
                phi %= 1.0
                if phi < 0.5:
                    # a new stride: its predecessor lasted self._ticks ticks
                    if self._wraps >= 1:
                        p = self._ticks * self.dt
                        # a stride of implausible length (a spurious or missed wrap) is ignored
                        plausible = self._wraps < 2 or abs(p - self._period) < 0.3 * self._period
                        if 0.5 / 2.0 < p < 1.0 / 0.3 and plausible:
                            self._period = p
                    self._wraps += 1
                    self._ticks = 0
                if self.adapt and self._max > self._min and phi < 0.5:
                    half = 0.5 * (self._max - self._min)
                    if half > 0.05:
                        self._c += 0.5 * (0.5 * (self._max + self._min) - self._c)
                        self._a += 0.5 * (half - self._a)
                    self._max = -math.inf
                    self._min = math.inf
            self._phi = phi
        if hip > self._max:
            self._max = hip
        if hip < self._min:
            self._min = hip

    def _series(self, phi: float, sh: Array, sq: Array) -> tuple[float, float, float, float]:
        """Values and φ-derivatives of two Fourier series (hip, knee) at ``phi`` (compiled:
        :func:`srlvic.gait.reference._kernels.series`)."""
        return self._series_kernel(phi, sh, sq, self._k)  # type: ignore[no-any-return]

    def _cycle(self, out: Array, f: float) -> Array:
        """The SRL side's calibrated mean cycle at the current phase (hip adapted)."""
        h, k, dh, dk = self._series(self._phi, self._ch_a, self._ck_a)
        if self.adapt:
            scale = self._a / self._a0
            mean = self._ch[0]
            out[0] = mean + (h - mean) * scale + (self._c - self._c0)
            out[2] = dh * f * scale
        else:
            out[0] = h
            out[2] = dh * f
        out[1] = k
        out[3] = dk * f
        return out

    def update(self, x_h: Array) -> Array:
        """x̂_s (4,) [rad, rad, rad/s, rad/s] from the healthy leg's x_h (4,). Output array reused."""
        hip = float(x_h[0])
        self._track(hip, float(x_h[2]))
        out = self._out
        f = self._f
        if self.mode == "cycle":
            return self._cycle(out, f)
        # delay mode: store x_h in the ring buffer (flat list), read it back step·T earlier
        buf = self._buf
        head = (self._head + 1) % self._nbuf
        self._head = head
        b = 4 * head
        buf[b] = hip
        buf[b + 1] = float(x_h[1])
        buf[b + 2] = float(x_h[2])
        buf[b + 3] = float(x_h[3])
        if self._count < self._nbuf:
            self._count += 1
        period = self._period if self._wraps >= 2 else 1.0 / f
        target = self._step * period / self.dt
        if self._lag < 0.0:
            self._lag = target
        else:
            # the delay follows a new stride time gradually (at most LAG_RATE ticks per tick, a
            # ±LAG_RATE time warp of the replay) so that the reference never jumps
            d = target - self._lag
            if d > LAG_RATE:
                d = LAG_RATE
            elif d < -LAG_RATE:
                d = -LAG_RATE
            self._lag += d
        lag = self._lag
        if lag > self._count - 1:
            # warm-up: less than half a stride of history yet — the calibrated mean cycle
            return self._cycle(out, f)
        j = int(lag)
        fr = lag - j
        i0 = 4 * ((head - j) % self._nbuf)
        i1 = 4 * ((head - j - 1) % self._nbuf)
        g = 1.0 - fr
        if self.asymmetry != 0.0:
            h, k, dh, dk = self._series(self._phi, self._ah_a, self._ak_a)
        else:
            h, k, dh, dk = 0.0, 0.0, 0.0, 0.0
        d0 = g * buf[i0] + fr * buf[i1] + h
        d1 = g * buf[i0 + 1] + fr * buf[i1 + 1] + k
        d2 = g * buf[i0 + 2] + fr * buf[i1 + 2] + dh * f
        d3 = g * buf[i0 + 3] + fr * buf[i1 + 3] + dk * f
        w = self._blend
        if w < 1.0:
            # hand over from the warm-up's mean cycle to the delayed replay without a jump
            w = min(1.0, w + self.dt / BLEND_S)
            self._blend = w
            self._cycle(out, f)
            out[0] += w * (d0 - out[0])
            out[1] += w * (d1 - out[1])
            out[2] += w * (d2 - out[2])
            out[3] += w * (d3 - out[3])
            return out
        out[0] = d0
        out[1] = d1
        out[2] = d2
        out[3] = d3
        return out


__all__ = [
    "N_HARMONICS",
    "PhaseCalibration",
    "PhaseEstimator",
    "fit_phase_from_cycles",
    "fourier_coefficients",
    "fourier_eval",
    "portrait_table",
    "shift_series",
]
