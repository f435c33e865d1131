"""Prescribed torso motion on the physics grid, in Pinocchio's free-flyer coordinates.

The human drives the torso; the SRL cannot move it (as in the paper, where the floating base
enters the SRL row of the dynamics as an input). :class:`TorsoTrajectory` holds ``q_b`` (N, 7),
``v_b`` (N, 6, local) and ``a_b`` (N, 6) sampled at the physics step, so the plant reads them by
index without conversion in its loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)
from srlvic.gait.recording import TorsoMotion
from srlvic.model.torso import free_flyer_q, world_to_local

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TorsoTrajectory:
    """Torso pose, velocity and acceleration on a uniform grid (Pinocchio free-flyer convention)."""

    dt: float
    """Sample period [s] (the physics step)."""
    q_b: Array
    """Configurations (N, 7): position [m] and quaternion (x, y, z, w)."""
    v_b: Array
    """Local spatial velocities (N, 6) [m/s, rad/s]."""
    a_b: Array
    """Their time derivatives (N, 6) [m/s², rad/s²]."""

    def __post_init__(self) -> None:
        n = self.q_b.shape[0]
        if self.q_b.shape != (n, 7) or self.v_b.shape != (n, 6) or self.a_b.shape != (n, 6):
            raise ValueError(
                f"torso arrays must be (N,7), (N,6), (N,6); got {self.q_b.shape}, "
                f"{self.v_b.shape}, {self.a_b.shape}"
            )
        if not (self.dt > 0.0):
            raise ValueError(f"dt = {self.dt}: must be > 0 [s]")
        for name in ("q_b", "v_b", "a_b"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"torso trajectory {name} holds non-finite values")

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.q_b.shape[0])

    @property
    def duration(self) -> float:
        """Time span covered [s]."""
        return (self.n - 1) * self.dt

    @classmethod
    def from_motion(cls, t: Array, motion: TorsoMotion, dt: float) -> TorsoTrajectory:
        """Resample world-frame torso motion (at times ``t``) onto a grid of step ``dt``.

        Position, velocity and acceleration are interpolated with cubic splines of the given
        samples (not differentiated again); the orientation by spherical linear interpolation.
        """
        t = np.asarray(t, dtype=float)
        n = int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
        tg = t[0] + dt * np.arange(n)
        seg = _segments(t, tg)
        quat = _interp_quat(t, motion.quat, tg, seg)
        # one spline through the 15 columns (p, v, ω, a, α), evaluated on the segments found once
        cols = (motion.p, motion.v, motion.omega, motion.a, motion.alpha)
        spline = CubicSpline(t, np.hstack([np.asarray(c, dtype=float) for c in cols]), axis=0)
        y = np.empty((n, 15))
        _cubic_eval(np.ascontiguousarray(spline.c), seg, tg - t[seg], y)
        p, v, omega, a, alpha = (y[:, 3 * k : 3 * k + 3] for k in range(5))
        v_b, a_b = world_to_local(quat, v, omega, a, alpha)
        return cls(dt=dt, q_b=free_flyer_q(p, quat), v_b=v_b, a_b=a_b)

    @classmethod
    def from_functions(
        cls,
        duration: float,
        dt: float,
        position: Callable[[Array], tuple[Array, Array, Array]],
        lean: Callable[[Array], tuple[Array, Array, Array]] | None = None,
    ) -> TorsoTrajectory:
        """Analytic sagittal torso motion.

        Args:
            duration: length [s].
            dt: step [s].
            position: ``t → (p, v, a)``, each (N, 3) [m, m/s, m/s²] in the world frame.
            lean: optional ``t → (φ, φ̇, φ̈)`` forward lean about +y [rad, rad/s, rad/s²].
        """
        n = int(np.floor(duration / dt + 1e-9)) + 1
        tg = np.asarray(dt * np.arange(n), dtype=np.float64)
        p, v, a = position(tg)
        if lean is None:
            phi = dphi = ddphi = np.zeros_like(tg)
        else:
            phi, dphi, ddphi = lean(tg)
        half = 0.5 * phi
        quat = np.column_stack([np.zeros_like(tg), np.sin(half), np.zeros_like(tg), np.cos(half)])
        zeros = np.zeros_like(tg)
        omega = np.column_stack([zeros, dphi, zeros])
        alpha = np.column_stack([zeros, ddphi, zeros])
        v_b, a_b = world_to_local(quat, v, omega, a, alpha)
        return cls(dt=dt, q_b=free_flyer_q(p, quat), v_b=v_b, a_b=a_b)

    @classmethod
    def fixed(cls, duration: float, dt: float, height: float = 1.0) -> TorsoTrajectory:
        """A torso at rest, upright, at ``height`` [m] above the world origin."""

        def pos(t: Array) -> tuple[Array, Array, Array]:
            p = np.zeros((t.shape[0], 3))
            p[:, 2] = height
            return p, np.zeros_like(p), np.zeros_like(p)

        return cls.from_functions(duration, dt, pos)


def _segments(t: Array, tg: Array) -> npt.NDArray[np.int64]:
    """Index of the sample interval ``[t[i], t[i+1]]`` holding each of ``tg`` (held to the
    first and last interval)."""
    i = np.searchsorted(t, np.clip(tg, t[0], t[-1]), side="right") - 1
    return np.asarray(np.clip(i, 0, t.shape[0] - 2), dtype=np.int64)


@numba.njit(cache=True)  # type: ignore[misc]
def _cubic_eval(c: Array, seg: npt.NDArray[np.int64], dx: Array, out: Array) -> None:
    """``out[k] = Σ_m c[m, seg[k]] dx[k]^(3−m)``: a piecewise cubic (``CubicSpline.c``, 4 × n−1
    × columns) at offsets ``dx`` [s] into the intervals ``seg``, by Horner's rule."""
    for k in range(seg.shape[0]):
        i = seg[k]
        h = dx[k]
        for j in range(out.shape[1]):
            out[k, j] = ((c[0, i, j] * h + c[1, i, j]) * h + c[2, i, j]) * h + c[3, i, j]


def _interp_quat(
    t: Array, quat: Array, tg: Array, seg: npt.NDArray[np.int64] | None = None
) -> Array:
    """Unit quaternions ``(x, y, z, w)`` at times ``tg`` [s] by spherical linear interpolation
    between the samples ``quat`` at times ``t`` (the shorter arc, constant rate; ``tg`` held
    to ``[t[0], t[-1]]``): the rotations of ``scipy.spatial.transform.Slerp``, with the sign of
    the sample each segment starts from, in one compiled loop (Slerp builds a rotation object
    per output sample: 3 s for the 1.2 million of a 120 s run at 10 kHz)."""
    q = np.asarray(quat, dtype=float)
    q = np.ascontiguousarray(q / np.linalg.norm(q, axis=1, keepdims=True))
    tg = np.clip(tg, t[0], t[-1])
    i = _segments(t, tg) if seg is None else seg
    u = (tg - t[i]) / (t[i + 1] - t[i])
    out = np.empty((tg.shape[0], 4))
    _slerp(q, i, u, out)
    return out


@numba.njit(cache=True)  # type: ignore[misc]
def _slerp(q: Array, seg: npt.NDArray[np.int64], u: Array, out: Array) -> None:
    """Row ``k`` of ``out``: the slerp from ``q[seg[k]]`` to ``q[seg[k] + 1]`` at fraction
    ``u[k]`` (the shorter arc; linear where the two are within 1e-12 rad), normalised."""
    for k in range(seg.shape[0]):
        i = seg[k]
        d = q[i, 0] * q[i + 1, 0] + q[i, 1] * q[i + 1, 1] + q[i, 2] * q[i + 1, 2]
        d += q[i, 3] * q[i + 1, 3]
        sign = -1.0 if d < 0.0 else 1.0
        theta = math.acos(min(abs(d), 1.0))  # half the angle between the two rotations
        s = math.sin(theta)
        uk = u[k]
        if s < 1e-12:
            w0, w1 = 1.0 - uk, uk
        else:
            w0, w1 = math.sin((1.0 - uk) * theta) / s, math.sin(uk * theta) / s
        w1 *= sign
        n2 = 0.0
        for j in range(4):
            x = w0 * q[i, j] + w1 * q[i + 1, j]
            out[k, j] = x
            n2 += x * x
        r = 1.0 / math.sqrt(n2)
        for j in range(4):
            out[k, j] *= r


__all__ = ["TorsoTrajectory"]
