"""Strides, seamless looping, trimming and resampling of a :class:`GaitRecording`.

**Looping** (:func:`loop`): the recording is cut at the healthy leg's first and last heel strike,
so it holds a whole number of strides, and repeated for any duration. Where the last stride's
end does not meet the first stride's start exactly (stride-to-stride variability), every signal is
corrected over the last stride by the quintic polynomial ``c(τ) = a₃τ³ + a₄τ⁴ + a₅τ⁵``
(``τ`` from 0 to 1 over that stride) that is zero with zero slope and curvature at the stride's
start and cancels the mismatch of value, rate and acceleration at its end. Rates and
accelerations are corrected by ``c'``, ``c''`` too, so they stay the derivatives of the angles,
and the seam shows no step in any of them. Overground, the forward position is not made periodic:
each repetition continues from where the last ended (only its rate and acceleration are matched).
Torso orientation is corrected in its Z-Y-X angles (:mod:`srlvic.gait.signal.kinematics`).

The note :func:`loop` adds gives the seam's jump before blending: the largest difference, in
degrees, of the hip and knee angles between the last stride's end and the first stride's start.

**Resampling** (:func:`resample`): quintic Hermite interpolation of value, rate and acceleration
(:func:`srlvic.gait.signal.filters.hermite_resample`) — no further filtering.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import numpy.typing as npt

from srlvic.gait.recording import GaitRecording, LegAngles, TorsoMotion
from srlvic.gait.signal.filters import hermite_resample
from srlvic.gait.signal.kinematics import euler_from_orientation, orientation_from_euler
from srlvic.gait.signal.onecycle import seam_jump

Array = npt.NDArray[np.float64]
Triple = tuple[Array, Array, Array]


def _channels(rec: GaitRecording) -> dict[str, Triple]:
    out: dict[str, Triple] = {}
    legs = {"healthy": rec.healthy}
    if rec.srl_side is not None:
        legs["srl"] = rec.srl_side
    for name, leg in legs.items():
        out[f"{name}.hip"] = (leg.hip, leg.hip_rate, leg.hip_acc)
        out[f"{name}.knee"] = (leg.knee, leg.knee_rate, leg.knee_acc)
    tr = rec.torso
    for i, ax in enumerate("xyz"):
        out[f"p.{ax}"] = (tr.p[:, i], tr.v[:, i], tr.a[:, i])
    ang, rate, acc = euler_from_orientation(tr.quat, tr.omega, tr.alpha)
    for i, ax in enumerate(("roll", "pitch", "yaw")):
        out[f"r.{ax}"] = (ang[:, i], rate[:, i], acc[:, i])
    return out


def _rebuild(
    rec: GaitRecording, ch: dict[str, Triple], t: Array, **changes: object
) -> GaitRecording:
    def leg(name: str) -> LegAngles:
        h, k = ch[f"{name}.hip"], ch[f"{name}.knee"]
        return LegAngles(
            hip=h[0], knee=k[0], hip_rate=h[1], knee_rate=k[1], hip_acc=h[2], knee_acc=k[2]
        )

    p = np.column_stack([ch[f"p.{a}"][0] for a in "xyz"])
    v = np.column_stack([ch[f"p.{a}"][1] for a in "xyz"])
    a = np.column_stack([ch[f"p.{a}"][2] for a in "xyz"])
    names = ("roll", "pitch", "yaw")
    ang = np.column_stack([ch[f"r.{n}"][0] for n in names])
    rate = np.column_stack([ch[f"r.{n}"][1] for n in names])
    acc = np.column_stack([ch[f"r.{n}"][2] for n in names])
    quat, omega, alpha = orientation_from_euler(ang, rate, acc)
    torso = TorsoMotion(p=p, quat=quat, v=v, omega=omega, a=a, alpha=alpha, method=rec.torso.method)
    return dataclasses.replace(
        rec,
        t=t,
        healthy=leg("healthy"),
        srl_side=leg("srl") if rec.srl_side is not None else None,
        torso=torso,
        **changes,  # type: ignore[arg-type]
    )


def stride_windows(rec: GaitRecording) -> list[tuple[float, float]]:
    """``(start, end)`` times [s] of the healthy leg's complete strides."""
    hs = rec.heel_strikes
    return [(float(a), float(b)) for a, b in itertools.pairwise(hs)]


def typical_stride(rec: GaitRecording, span: float | None = None) -> int:
    """Index (into :func:`stride_windows`) of the stride closest to the walk's mean cycle.

    Closest: the smallest RMS difference over both legs' hip and knee (the healthy leg's alone
    if the other is not recorded) of its normalised cycle from the mean normalised cycle.
    ``span`` [s]: only the strides ending within that time of the first heel strike count.
    """
    wins = stride_windows(rec)
    use = [
        i for i, (_, b) in enumerate(wins) if span is None or b <= rec.heel_strikes[0] + span + 1e-9
    ]
    if not use:
        raise ValueError(f"{rec.provenance.source}: no complete stride within {span} s")
    h, s = normalised_cycles(rec)
    cycles = (h if s is None else np.concatenate([h, s], axis=2))[use]
    d = np.sqrt(np.mean((cycles - cycles.mean(axis=0)) ** 2, axis=(1, 2)))
    return use[int(np.argmin(d))]


def trim(rec: GaitRecording, start: float = 0.0, end: float | None = None) -> GaitRecording:
    """The part of ``rec`` between ``start`` and ``end`` [s], time shifted to start at 0."""
    if start < 0 or (end is not None and end <= start):
        raise ValueError(f"start = {start!r}, end = {end!r}: need 0 <= start < end [s]")
    hi = rec.t[-1] if end is None else end
    idx = np.flatnonzero((rec.t >= start - 1e-9) & (rec.t <= hi + 1e-9))
    if idx.size < 2:
        raise ValueError(f"start = {start!r}, end = {end!r}: the window holds fewer than 2 samples")
    sl = slice(int(idx[0]), int(idx[-1]) + 1)
    t0 = float(rec.t[sl][0])
    ch = {k: (q[sl], qd[sl], qdd[sl]) for k, (q, qd, qdd) in _channels(rec).items()}
    ch["p.x"] = (ch["p.x"][0] - ch["p.x"][0][0], ch["p.x"][1], ch["p.x"][2])
    ch["p.y"] = (ch["p.y"][0] - ch["p.y"][0][0], ch["p.y"][1], ch["p.y"][2])

    def ev(e: Array) -> Array:
        e = e - t0
        return e[(e >= -1e-9) & (e <= rec.t[sl][-1] - t0 + 1e-9)]

    return _rebuild(
        rec,
        ch,
        rec.t[sl] - t0,
        heel_strikes=ev(rec.heel_strikes),
        srl_side_heel_strikes=ev(rec.srl_side_heel_strikes),
    )


def _quintic(dq: float, dqd: float, dqdd: float, tw: float) -> Array:
    """Coefficients (a3, a4, a5) of c(τ) with c(1) = dq, c'(1) = dqd·tw, c''(1) = dqdd·tw²."""
    m = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
    return np.asarray(np.linalg.solve(m, np.array([dq, dqd * tw, dqdd * tw * tw])), dtype=float)


def loop(rec: GaitRecording, duration: float) -> GaitRecording:
    """Repeat the recording's whole strides seamlessly to last ``duration`` [s] (see module doc).

    The result starts at the healthy leg's first heel strike. Raises ``ValueError`` if the
    recording has fewer than two heel strikes of the healthy leg.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: must be a positive time [s]")
    i0, i1, iw = _loop_ticks(rec)
    dt = rec.dt
    length = i1 - i0
    jump, joint = seam_jump(_joint_angles(rec), i0, i1)
    seg, advance = _blended_strides(rec, i0, i1, iw)
    n_out = math.ceil(duration / dt - 1e-9) + 1  # last sample at or just after `duration`
    period = length * dt
    t0 = i0 * dt
    return _rebuild(
        rec,
        _repeated(seg, advance, length, n_out),
        np.asarray(dt * np.arange(n_out), dtype=float),
        heel_strikes=_repeated_events(rec.heel_strikes, t0, period, dt, duration),
        srl_side_heel_strikes=_repeated_events(rec.srl_side_heel_strikes, t0, period, dt, duration),
        notes=(
            *rec.notes,
            f"looped: {rec.heel_strikes.shape[0] - 1} stride(s) of {period:.3f} s repeated to "
            f"{duration:g} s (seam jump {jump:.1f}° ({joint}), blended)",
        ),
    )


def _loop_ticks(rec: GaitRecording) -> tuple[int, int, int]:
    """Sample indices ``(i0, i1, iw)`` of the healthy leg's first and last heel strike and of the
    last stride's start (``i0`` with a single stride); ``ValueError`` if there is nothing to
    loop."""
    hs = rec.heel_strikes
    if hs.shape[0] < 2:
        raise ValueError(
            f"{rec.provenance.source}: needs at least 2 heel strikes of the healthy leg to loop, "
            f"found {hs.shape[0]}"
        )
    dt = rec.dt
    i0 = int(np.rint(hs[0] / dt))
    i1 = min(int(np.rint(hs[-1] / dt)), rec.n - 1)
    iw = int(np.rint(hs[-2] / dt)) if hs.shape[0] >= 3 else i0
    if i1 - i0 < 2:
        raise ValueError(f"{rec.provenance.source}: strides too short to loop")
    return i0, i1, iw


def _joint_angles(rec: GaitRecording) -> dict[str, Array]:
    """Hip and knee angles [rad] of the recorded legs, by name (``left hip`` …)."""
    side = rec.healthy_side
    other = "right" if side == "left" else "left"
    angles = {f"{side} hip": rec.healthy.hip, f"{side} knee": rec.healthy.knee}
    if rec.srl_side is not None:
        angles |= {f"{other} hip": rec.srl_side.hip, f"{other} knee": rec.srl_side.knee}
    return angles


def _blended_strides(
    rec: GaitRecording, i0: int, i1: int, iw: int
) -> tuple[dict[str, Triple], float]:
    """Every channel over samples ``i0`` … ``i1`` − 1, its last stride (from ``iw``) blended
    into the first; and how far [m] the forward position advances per loop (0 on a treadmill,
    where ``p.x`` is made periodic too)."""
    dt = rec.dt
    tw = (i1 - iw) * dt
    tau = (np.arange(iw, i1 + 1) - iw) / (i1 - iw)
    seg: dict[str, Triple] = {}
    advance = 0.0
    for name, (q, qd, qdd) in _channels(rec).items():
        q, qd, qdd = q.copy(), qd.copy(), qdd.copy()
        dq = q[i0] - q[i1]
        if name == "p.x" and not rec.treadmill:
            advance = float(q[i1] - q[i0])
            dq = 0.0
        c, c1, c2 = _seam_correction(dq, qd[i0] - qd[i1], qdd[i0] - qdd[i1], tau, tw)
        q[iw : i1 + 1] += c
        qd[iw : i1 + 1] += c1
        qdd[iw : i1 + 1] += c2
        seg[name] = (q[i0:i1], qd[i0:i1], qdd[i0:i1])
    return seg, advance


def _seam_correction(dq: float, dqd: float, dqdd: float, tau: Array, tw: float) -> Triple:
    """The quintic correction ``c``, ``c'`` [/s], ``c''`` [/s²] at phases ``tau`` of the last
    stride (``tw`` [s] long) that cancels the seam's mismatch of value ``dq``, rate ``dqd`` [/s]
    and acceleration ``dqdd`` [/s²]."""
    a3, a4, a5 = _quintic(dq, dqd, dqdd, tw)
    c = a3 * tau**3 + a4 * tau**4 + a5 * tau**5
    c1 = (3 * a3 * tau**2 + 4 * a4 * tau**3 + 5 * a5 * tau**4) / tw
    c2 = (6 * a3 * tau + 12 * a4 * tau**2 + 20 * a5 * tau**3) / tw**2
    return c, c1, c2


def _repeated(seg: dict[str, Triple], advance: float, length: int, n_out: int) -> dict[str, Triple]:
    """``n_out`` samples of the ``length`` samples of strides repeated; the torso's horizontal
    position starts at 0, forward advancing by ``advance`` [m] per repetition."""
    j = np.arange(n_out)
    idx = j % length
    k = j // length
    out: dict[str, Triple] = {}
    for name, (q, qd, qdd) in seg.items():
        qq = q[idx]
        if name == "p.x":
            qq = qq - q[0] + k * advance
        elif name == "p.y":
            qq = qq - q[0]
        out[name] = (qq, qd[idx], qdd[idx])
    return out


def _repeated_events(e: Array, t0: float, period: float, dt: float, duration: float) -> Array:
    """Event times ``e`` [s] within the strides (from ``t0`` [s], ``period`` [s] long, samples
    ``dt`` [s] apart) on the looped time axis, repeated up to ``duration`` [s]."""
    reps = np.arange(math.ceil(duration / period) + 1)
    base = e[(e >= t0 - 0.5 * dt) & (e < t0 + period - 0.5 * dt)] - t0
    allv = (reps[:, None] * period + base[None, :]).ravel()
    return np.sort(allv[allv <= duration + 1e-9])


def resample(rec: GaitRecording, dt: float) -> GaitRecording:
    """The recording at sample period ``dt`` [s] (quintic Hermite, no further filtering)."""
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt = {dt!r}: must be a positive sample period [s]")
    if abs(dt - rec.dt) <= 1e-12:
        return rec
    n_out = math.floor(rec.duration / dt + 1e-9) + 1
    t_out = np.asarray(dt * np.arange(n_out), dtype=float)
    ch = _channels(rec)
    names = list(ch)
    q = np.column_stack([ch[k][0] for k in names])
    qd = np.column_stack([ch[k][1] for k in names])
    qdd = np.column_stack([ch[k][2] for k in names])
    rq, rqd, rqdd = hermite_resample(rec.t, q, qd, qdd, t_out)
    out = {k: (rq[:, i], rqd[:, i], rqdd[:, i]) for i, k in enumerate(names)}
    return _rebuild(rec, out, t_out)


def normalised_cycles(
    rec: GaitRecording, n: int = 100, which: str = "both"
) -> tuple[Array, Array | None]:
    """Each healthy stride resampled onto ``n`` phase points ``k/n`` (k = 0 … n−1).

    Returns ``(healthy, srl)`` arrays of shape (n_strides, n, 2) with hip and knee [rad] (``srl``
    is ``None`` if the other leg is not recorded), both on the healthy leg's phase.
    """
    del which
    wins = stride_windows(rec)
    if not wins:
        raise ValueError(f"{rec.provenance.source}: no complete stride of the healthy leg")
    phase = np.arange(n) / n
    hl, sl = [], []
    for a, b in wins:
        tt = a + phase * (b - a)
        hl.append(
            np.column_stack(
                [np.interp(tt, rec.t, rec.healthy.hip), np.interp(tt, rec.t, rec.healthy.knee)]
            )
        )
        if rec.srl_side is not None:
            sl.append(
                np.column_stack(
                    [
                        np.interp(tt, rec.t, rec.srl_side.hip),
                        np.interp(tt, rec.t, rec.srl_side.knee),
                    ]
                )
            )
    return np.asarray(hl), (np.asarray(sl) if sl else None)


__all__ = ["loop", "normalised_cycles", "resample", "stride_windows", "trim", "typical_stride"]
