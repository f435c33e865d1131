"""The bundled normative gait: speed-dependent mean walking, with optional stride-to-stride variability.

Package data ``srlvic/data/normative_gait.json`` (made by ``scripts/fit_normative.py``) holds, for
seven treadmill speeds 0.48–1.75 m/s, the Fourier coefficients (10 harmonics) of the mean cycles
of five WBDS subjects (Fukuchi et al. 2018, *PeerJ* 6:e4640, CC BY 4.0): left and right hip,
knee and ankle and the pelvis tilt, all on the left leg's phase (the right side shifted by the
measured step phase). :func:`normative_gait` interpolates the coefficients linearly in speed
(held at the end levels outside 0.48–1.75 m/s; speeds outside 0.3–2.0 m/s are refused) and
replays them:

- **Timing.** Stride time from the speed and leg length (:func:`srlvic.gait.io.wbds.stride_time_from_speed`,
  ŝ = v̂^0.42), phase ``φ(t) = ∫ f dt``.
- **Variability** (``variability = σ``, e.g. 0.02): per stride, independent normal draws (from
  ``numpy.random.default_rng(seed)``) of the stride frequency (relative SD σ), the joint angles'
  amplitude about their mean (relative SD σ) and an offset (SD 25σ degrees, i.e. 0.5° at σ = 0.02),
  joined smoothly by cubic splines through the strides' midpoints. All derivatives follow by the
  chain rule from the splines and the Fourier series, so they are exact.
- **Torso.** Pitch = the mean pelvis tilt (WBDS pelvis ``Z``, anterior +, ≈ 13° with the anatomical
  pelvis frame the hip angles are measured in, so the thigh's world angle ``hip − pitch`` is right);
  vertical = the hip height over level ground from both legs' kinematics with ankles
  (:mod:`srlvic.gait.signal.kinematics`, Winter ratios), through the common filter chain; forward fixed
  on a treadmill, ``x = v·t`` overground.
"""

from __future__ import annotations

import functools
import importlib.resources
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from srlvic.gait.io.wbds import stride_time_from_speed
from srlvic.gait.recording import GaitRecording, LegAngles, Provenance, TorsoMotion
from srlvic.gait.reference._kernels import fourier_all
from srlvic.gait.reference.phase import fourier_eval
from srlvic.gait.signal.filters import DEFAULT_CUTOFF_HZ, smooth
from srlvic.gait.signal.kinematics import LegGeometry, hip_height, orientation_from_euler

Array = npt.NDArray[np.float64]
Series = tuple[Array, Array, Array]
"""A signal and its first two time derivatives."""

SPEED_RANGE = (0.3, 2.0)
"""Accepted walking speeds [m/s]."""
DEFAULT_SPEED = 2.0 / 3.6
"""The paper's treadmill condition, 2.0 km/h [m/s]."""
OFFSET_SD_DEG = 25.0
"""Per-stride angle offset SD per unit variability [deg]."""


@functools.lru_cache(maxsize=1)
def model_data() -> dict[str, Any]:
    """The bundled coefficients (``srlvic/data/normative_gait.json``)."""
    text = (
        importlib.resources.files("srlvic")
        .joinpath("data/normative_gait.json")
        .read_text(encoding="utf-8")
    )
    data: dict[str, Any] = json.loads(text)
    return data


def coefficients(speed: float) -> tuple[dict[str, Array], float, float]:
    """Fourier coefficients of every signal at ``speed`` [m/s], the step phase and leg length."""
    d = model_data()
    speeds = np.asarray(d["speed_m_s"], dtype=float)
    v = float(np.clip(speed, speeds[0], speeds[-1]))
    out = {}
    for name, rows in d["signals"].items():
        arr = np.asarray(rows, dtype=float)
        out[name] = np.array([np.interp(v, speeds, arr[:, j]) for j in range(arr.shape[1])])
    step = float(np.interp(v, speeds, np.asarray(d["step_phase"], dtype=float)))
    leg = float(np.interp(v, speeds, np.asarray(d["leg_length_m"], dtype=float)))
    return out, step, leg


def mean_cycle(speed: float, signal: str, phase: Array) -> Array:
    """A signal's normative mean cycle [rad] at ``speed`` [m/s] and phase (cycles from left HS)."""
    coefs, _, _ = coefficients(speed)
    return fourier_eval(coefs[signal], phase)


def _crossings(t: Array, phase: Array, offset: float) -> Array:
    """Times where ``phase − offset`` passes an integer (phase increasing)."""
    k0 = math.ceil(phase[0] - offset)
    k1 = math.floor(phase[-1] - offset)
    targets = np.arange(k0, k1 + 1) + offset
    return np.interp(targets, phase, t)


MARGIN_S = 1.0
"""Signal generated before and after the recording, so that the vertical's filter has no edge
effects [s]."""
SMOOTH_RATE_HZ = 200.0
"""Rate at or below which the derived vertical enters the common filter chain [Hz]."""


@dataclass(frozen=True)
class _Timing:
    """Phase and per-stride modulation on the padded time grid: the phase ``φ`` [cycles], the
    stride frequency ``f`` [Hz] and its rate, the amplitude factor ``a`` [-] and the offset ``b``
    [rad], each with its first two time derivatives."""

    phase: Array
    f: Array
    fd: Array
    a: tuple[Array, Array, Array]
    b: tuple[Array, Array, Array]


def normative_gait(
    speed_m_s: float = DEFAULT_SPEED,
    duration: float = 10.0,
    treadmill: bool = True,
    variability: float = 0.0,
    seed: int = 0,
    rate: float = 1000.0,
    leg_length: float | None = None,
    healthy_side: str = "left",
    stride_time: float | None = None,
    cutoff: float = DEFAULT_CUTOFF_HZ,
) -> GaitRecording:
    """Normative walking at ``speed_m_s`` for ``duration`` seconds (see the module docstring).

    Args:
        speed_m_s: walking (belt) speed [m/s], 0.3–2.0 (default 2.0 km/h).
        duration: length [s].
        treadmill: treadmill (torso stays at x = 0) or overground (x = v·t).
        variability: stride-to-stride variability σ (0: every stride the mean; 0.02 typical).
        seed: seed of the variability's random draws.
        rate: sample rate [Hz].
        leg_length: [m] (default: the WBDS subjects' mean, 0.90 m).
        healthy_side: which leg is the healthy one (the other is the SRL side).
        stride_time: [s] (default: from speed and leg length).
        cutoff: cutoff [Hz] of the filter applied to the derived vertical motion.
    """
    _check_arguments(speed_m_s, duration, variability, rate, healthy_side)
    coefs, step, leg0 = coefficients(speed_m_s)
    ll = leg_length or leg0
    period = stride_time or stride_time_from_speed(speed_m_s, ll)
    t, tt, inner = _time_grid(duration, rate)
    timing = _timing(tt, period, duration, variability, seed)
    legs = {
        side: {j: _signal(coefs[f"{side}_{j}"], timing) for j in ("hip", "knee", "ankle")}
        for side in ("left", "right")
    }
    tilt = _signal(coefs["pelvis_tilt"], timing, offsets=False)
    torso = _torso(legs, tilt, ll, t, tt, inner, rate, cutoff, speed_m_s, treadmill)
    other = "right" if healthy_side == "left" else "left"
    ph = np.asarray(timing.phase[inner], dtype=float)
    hs = {"left": _crossings(t, ph, 0.0), "right": _crossings(t, ph, step)}
    d = model_data()
    return GaitRecording(
        t=t,
        healthy=_leg_angles(legs[healthy_side], inner),
        srl_side=_leg_angles(legs[other], inner),
        torso=torso,
        speed_m_s=float(speed_m_s),
        treadmill=bool(treadmill),
        provenance=Provenance(
            source="normative gait (WBDS fit)",
            subject="mean of WBDS01–05",
            license=str(d["license"]),
            citation=str(d["citation"]),
        ),
        healthy_side=healthy_side,
        heel_strikes=hs[healthy_side],
        srl_side_heel_strikes=hs[other],
        leg_length=float(ll),
        events_source="generator (phase crossings)",
        notes=_notes(speed_m_s, period, step, variability, seed),
    )


def _check_arguments(
    speed_m_s: float, duration: float, variability: float, rate: float, healthy_side: str
) -> None:
    """Refuse arguments outside what :func:`normative_gait` covers (``ValueError``)."""
    lo, hi = SPEED_RANGE
    if not (lo <= speed_m_s <= hi):
        raise ValueError(f"speed_m_s = {speed_m_s!r}: the normative gait covers {lo}–{hi} m/s")
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: must be a positive time [s]")
    if not (0.0 <= variability <= 0.2):
        raise ValueError(f"variability = {variability!r}: must lie in 0 … 0.2")
    if not (rate >= 20.0 and math.isfinite(rate)):
        raise ValueError(f"rate = {rate!r}: must be at least 20 Hz")
    if healthy_side not in ("left", "right"):
        raise ValueError(f"healthy_side = {healthy_side!r}: must be 'left' or 'right'")


def _time_grid(duration: float, rate: float) -> tuple[Array, Array, slice]:
    """The recording's times ``t`` [s], the grid ``tt`` [s] padded by :data:`MARGIN_S` on both
    sides, and the slice of ``tt`` that is ``t``."""
    dt = 1.0 / rate
    n = int(np.rint(duration / dt)) + 1
    t = np.asarray(dt * np.arange(n), dtype=float)
    pad = int(MARGIN_S / dt)
    tt = np.concatenate([t[0] - dt * np.arange(pad, 0, -1), t, t[-1] + dt * np.arange(1, pad + 1)])
    return t, tt, slice(pad, pad + n)


def _timing(tt: Array, period: float, duration: float, variability: float, seed: int) -> _Timing:
    """Phase and modulation on ``tt`` [s] for strides of ``period`` [s]: constant without
    variability; else per-stride normal draws joined by cubic splines through the strides'
    nominal midpoints (the module docstring)."""
    f0 = 1.0 / period
    if variability <= 0:
        zeros = np.zeros_like(tt)
        return _Timing(
            phase=tt * f0,
            f=np.full_like(tt, f0),
            fd=zeros,
            a=(np.ones_like(tt), np.zeros_like(tt), np.zeros_like(tt)),
            b=(np.zeros_like(tt), np.zeros_like(tt), np.zeros_like(tt)),
        )
    n_str = math.ceil((duration + 2 * MARGIN_S) * f0 * 1.3) + 4
    draws = np.random.default_rng(seed).standard_normal((n_str, 3))
    fk = f0 * (1.0 + variability * draws[:, 0])
    ak = 1.0 + variability * draws[:, 1]
    bk = math.radians(OFFSET_SD_DEG) * variability * draws[:, 2]
    tk = tt[0] + (np.arange(n_str) + 0.5) / f0  # knots at the strides' nominal midpoints
    f_s, a_s, b_s = CubicSpline(tk, fk), CubicSpline(tk, ak), CubicSpline(tk, bk)
    return _Timing(
        phase=f_s.antiderivative()(tt) - f_s.antiderivative()(0.0),
        f=f_s(tt),
        fd=f_s(tt, 1),
        a=(a_s(tt), a_s(tt, 1), a_s(tt, 2)),
        b=(b_s(tt), b_s(tt, 1), b_s(tt, 2)),
    )


def _signal(coefs: Array, timing: _Timing, offsets: bool = True) -> Series:
    """A signal [rad] and its first two time derivatives from its Fourier coefficients, the
    amplitude modulated about the mean and (``offsets``) shifted per stride; chain rule through
    the phase."""
    c = np.ascontiguousarray(coefs, dtype=float)
    phase = timing.phase
    series = np.empty((3, phase.shape[0]))
    fourier_all(c, np.ascontiguousarray(phase, dtype=float), series)
    F, F1, F2 = series[0] - c[0], series[1], series[2]
    f, fd = timing.f, timing.fd
    a, ad, add = timing.a
    q = c[0] + a * F
    qd = ad * F + a * F1 * f
    qdd = add * F + 2 * ad * F1 * f + a * (F2 * f * f + F1 * fd)
    if offsets:
        b, bd, bdd = timing.b
        q, qd, qdd = q + b, qd + bd, qdd + bdd
    return q, qd, qdd


def _torso(
    legs: dict[str, dict[str, Series]],
    tilt: Series,
    leg_length: float,
    t: Array,
    tt: Array,
    inner: slice,
    rate: float,
    cutoff: float,
    speed_m_s: float,
    treadmill: bool,
) -> TorsoMotion:
    """The torso: pitch = the mean pelvis tilt; vertical = the hip height from both legs with
    ankles through the common filter chain (at ≤ :data:`SMOOTH_RATE_HZ`, then evaluated at
    ``t``); forward fixed on a treadmill, ``x = v·t`` overground."""
    geom = LegGeometry.from_leg_length(leg_length)
    left, right = legs["left"], legs["right"]
    z_raw = hip_height(
        geom,
        (left["hip"][0], left["knee"][0], left["ankle"][0]),
        (right["hip"][0], right["knee"][0], right["ankle"][0]),
        tilt[0],
    )
    sub = max(1, int(np.rint(rate / SMOOTH_RATE_HZ)))
    zq, zd, zdd = smooth(tt[::sub], z_raw[::sub], t, cutoff=cutoff)
    n = t.shape[0]
    zeros = np.zeros(n)
    ang = np.column_stack([zeros, tilt[0][inner], zeros])
    rate_ = np.column_stack([zeros, tilt[1][inner], zeros])
    acc = np.column_stack([zeros, tilt[2][inner], zeros])
    quat, omega, alpha = orientation_from_euler(ang, rate_, acc)
    x = zeros.copy() if treadmill else speed_m_s * t
    xd = zeros.copy() if treadmill else np.full(n, speed_m_s)
    forward = "x fixed (treadmill)" if treadmill else f"x = {speed_m_s:.2f} m/s · t"
    return TorsoMotion(
        p=np.column_stack([x, zeros, zq]),
        quat=quat,
        v=np.column_stack([xd, zeros, zd]),
        omega=omega,
        a=np.column_stack([zeros, zeros, zdd]),
        alpha=alpha,
        method=(
            f"normative: {forward}, z = hip height from both legs with ankles (Winter ratios, "
            f"leg {leg_length:.2f} m), pitch = mean pelvis tilt"
        ),
    )


def _leg_angles(leg: dict[str, Series], inner: slice) -> LegAngles:
    """One leg's hip and knee angles, rates and accelerations on the recording's times."""
    h, k = leg["hip"], leg["knee"]
    return LegAngles(
        hip=h[0][inner],
        knee=k[0][inner],
        hip_rate=h[1][inner],
        knee_rate=k[1][inner],
        hip_acc=h[2][inner],
        knee_acc=k[2][inner],
    )


def _notes(
    speed_m_s: float, period: float, step: float, variability: float, seed: int
) -> tuple[str, ...]:
    """What the recording is, and whether the speed lies outside the fitted levels."""
    notes = [
        f"normative gait at {speed_m_s:.3f} m/s ({speed_m_s * 3.6:.2f} km/h), stride time {period:.3f} s, "
        f"step phase {step:.3f}, variability {variability:g} (seed {seed})"
    ]
    speeds = model_data()["speed_m_s"]
    if not (speeds[0] <= speed_m_s <= speeds[-1]):
        notes.append(
            f"speed outside the fitted {speeds[0]:.2f}–{speeds[-1]:.2f} m/s: nearest level's cycles used"
        )
    return tuple(notes)


__all__ = [
    "DEFAULT_SPEED",
    "SPEED_RANGE",
    "coefficients",
    "mean_cycle",
    "model_data",
    "normative_gait",
]
