"""Prescribed torso motion on the physics grid, in Pinocchio's free-flyer coordinates.

The human drives the torso; the SRL cannot move it (as in the paper, where the floating base
enters the SRL row of the dynamics as an input). :class:`TorsoTrajectory` holds ``q_b`` (N, 7),
``v_b`` (N, 6, local) and ``a_b`` (N, 6) sampled at the physics step, so the plant reads them by
index without conversion in its loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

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

        def interp(x: Array) -> Array:
            return np.asarray(CubicSpline(t, x, axis=0)(tg), dtype=float)

        quat = _interp_quat(t, motion.quat, tg)
        v_b, a_b = world_to_local(
            quat, interp(motion.v), interp(motion.omega), interp(motion.a), interp(motion.alpha)
        )
        return cls(dt=dt, q_b=free_flyer_q(interp(motion.p), quat), v_b=v_b, a_b=a_b)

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


def _interp_quat(t: Array, quat: Array, tg: Array) -> Array:
    """Unit quaternions ``(x, y, z, w)`` at times ``tg`` [s] by spherical linear interpolation
    between the samples ``quat`` at times ``t`` (the shorter arc, constant rate; ``tg`` held
    to ``[t[0], t[-1]]``): the rotations of ``scipy.spatial.transform.Slerp``, with the sign of
    the sample each segment starts from, in a few vectorised passes (Slerp builds a rotation
    object per output sample: 3 s for the 1.2 million of a 120 s run at 10 kHz)."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    tg = np.clip(tg, t[0], t[-1])
    i = np.clip(np.searchsorted(t, tg, side="right") - 1, 0, t.shape[0] - 2)
    u = (tg - t[i]) / (t[i + 1] - t[i])
    q0, q1 = q[i], q[i + 1]
    d = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where((d < 0.0)[:, None], -q1, q1)  # the shorter arc
    theta = np.arccos(np.minimum(np.abs(d), 1.0))  # half the angle between the two rotations
    s = np.sin(theta)
    tiny = s < 1e-12
    s_safe = np.where(tiny, 1.0, s)
    w0 = np.where(tiny, 1.0 - u, np.sin((1.0 - u) * theta) / s_safe)
    w1 = np.where(tiny, u, np.sin(u * theta) / s_safe)
    out = w0[:, None] * q0 + w1[:, None] * q1
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    return np.asarray(out, dtype=float)


__all__ = ["TorsoTrajectory"]
