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
    coefs, step, leg0 = coefficients(speed_m_s)
    ll = leg_length or leg0
    period = stride_time or stride_time_from_speed(speed_m_s, ll)
    dt = 1.0 / rate
    margin = 1.0  # generated before and after, so the vertical's filter has no edge effects
    n = int(np.rint(duration / dt)) + 1
    t = np.asarray(dt * np.arange(n), dtype=float)
    tt = np.concatenate(
        [
            t[0] - dt * np.arange(int(margin / dt), 0, -1),
            t,
            t[-1] + dt * np.arange(1, int(margin / dt) + 1),
        ]
    )
    inner = slice(int(margin / dt), int(margin / dt) + n)
    f0 = 1.0 / period
    n_str = math.ceil((duration + 2 * margin) * f0 * 1.3) + 4
    if variability > 0:
        rng = np.random.default_rng(seed)
        draws = rng.standard_normal((n_str, 3))
        fk = f0 * (1.0 + variability * draws[:, 0])
        ak = 1.0 + variability * draws[:, 1]
        bk = math.radians(OFFSET_SD_DEG) * variability * draws[:, 2]
        # knots at the strides' nominal midpoints
        tk = tt[0] + (np.arange(n_str) + 0.5) / f0
        f_s = CubicSpline(tk, fk)
        a_s = CubicSpline(tk, ak)
        b_s = CubicSpline(tk, bk)
        phase = f_s.antiderivative()(tt) - f_s.antiderivative()(0.0)
        f = f_s(tt)
        fd = f_s(tt, 1)
        a, ad, add = a_s(tt), a_s(tt, 1), a_s(tt, 2)
        b, bd, bdd = b_s(tt), b_s(tt, 1), b_s(tt, 2)
    else:
        phase = tt * f0
        f = np.full_like(tt, f0)
        fd = np.zeros_like(tt)
        a, ad, add = np.ones_like(tt), np.zeros_like(tt), np.zeros_like(tt)
        b, bd, bdd = np.zeros_like(tt), np.zeros_like(tt), np.zeros_like(tt)

    def signal(name: str, offsets: bool = True) -> tuple[Array, Array, Array]:
        c = np.ascontiguousarray(coefs[name], dtype=float)
        series = np.empty((3, phase.shape[0]))
        fourier_all(c, np.ascontiguousarray(phase, dtype=float), series)
        F, F1, F2 = series[0] - c[0], series[1], series[2]
        q = c[0] + a * F
        qd = ad * F + a * F1 * f
        qdd = add * F + 2 * ad * F1 * f + a * (F2 * f * f + F1 * fd)
        if offsets:
            q, qd, qdd = q + b, qd + bd, qdd + bdd
        return q, qd, qdd

    legs = {
        side: {j: signal(f"{side}_{j}") for j in ("hip", "knee", "ankle")}
        for side in ("left", "right")
    }
    tilt = signal("pelvis_tilt", offsets=False)
    geom = LegGeometry.from_leg_length(ll)
    z_raw = hip_height(
        geom,
        (legs["left"]["hip"][0], legs["left"]["knee"][0], legs["left"]["ankle"][0]),
        (legs["right"]["hip"][0], legs["right"]["knee"][0], legs["right"]["ankle"][0]),
        tilt[0],
    )
    # the derived vertical through the common chain (at ≤ 200 Hz, then evaluated at the output)
    sub = max(1, int(np.rint(rate / 200.0)))
    zq, zd, zdd = smooth(tt[::sub], z_raw[::sub], t, cutoff=cutoff)
    other = "right" if healthy_side == "left" else "left"

    def leg(side: str) -> LegAngles:
        h, k = legs[side]["hip"], legs[side]["knee"]
        return LegAngles(
            hip=h[0][inner],
            knee=k[0][inner],
            hip_rate=h[1][inner],
            knee_rate=k[1][inner],
            hip_acc=h[2][inner],
            knee_acc=k[2][inner],
        )

    zeros = np.zeros(n)
    ang = np.column_stack([zeros, tilt[0][inner], zeros])
    rate_ = np.column_stack([zeros, tilt[1][inner], zeros])
    acc = np.column_stack([zeros, tilt[2][inner], zeros])
    quat, omega, alpha = orientation_from_euler(ang, rate_, acc)
    x = zeros.copy() if treadmill else speed_m_s * t
    xd = zeros.copy() if treadmill else np.full(n, speed_m_s)
    torso = TorsoMotion(
        p=np.column_stack([x, zeros, zq]),
        quat=quat,
        v=np.column_stack([xd, zeros, zd]),
        omega=omega,
        a=np.column_stack([zeros, zeros, zdd]),
        alpha=alpha,
        method=(
            "normative: "
            + ("x fixed (treadmill)" if treadmill else f"x = {speed_m_s:.2f} m/s · t")
            + f", z = hip height from both legs with ankles (Winter ratios, leg {ll:.2f} m), pitch = mean pelvis tilt"
        ),
    )
    ph = np.asarray(phase[inner], dtype=float)
    hs = {"left": _crossings(t, ph, 0.0), "right": _crossings(t, ph, step)}
    d = model_data()
    notes = [
        f"normative gait at {speed_m_s:.3f} m/s ({speed_m_s * 3.6:.2f} km/h), stride time {period:.3f} s, "
        f"step phase {step:.3f}, variability {variability:g} (seed {seed})"
    ]
    speeds = d["speed_m_s"]
    if not (speeds[0] <= speed_m_s <= speeds[-1]):
        notes.append(
            f"speed outside the fitted {speeds[0]:.2f}–{speeds[-1]:.2f} m/s: nearest level's cycles used"
        )
    return GaitRecording(
        t=t,
        healthy=leg(healthy_side),
        srl_side=leg(other),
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
        notes=tuple(notes),
    )


__all__ = [
    "DEFAULT_SPEED",
    "SPEED_RANGE",
    "coefficients",
    "mean_cycle",
    "model_data",
    "normative_gait",
]
