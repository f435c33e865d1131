"""Torso (floating base) motion: world-frame kinematics ↔ Pinocchio's free-flyer coordinates.

A walking recording gives the torso's pose and its velocity and acceleration in the *world* frame:
position ``p`` [m], orientation quaternion ``quat`` (x, y, z, w), linear velocity ``v`` [m/s],
angular velocity ``ω`` [rad/s], linear acceleration ``a`` [m/s²] and angular acceleration ``α``
[rad/s²], all in world axes. Pinocchio's free-flyer joint uses the *local* (body) frame: its
velocity is the spatial velocity ``(Rᵀ v, Rᵀ ω)`` and its acceleration is the time derivative of
that vector, ``(Rᵀ a − (Rᵀ ω) × (Rᵀ v), Rᵀ α)``. The conversions below are vectorised over time.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)

Array = npt.NDArray[np.float64]


def rotation_matrices(quat: Array) -> Array:
    """Rotation matrices (N, 3, 3) of quaternions (N, 4) in (x, y, z, w) order."""
    return np.asarray(Rotation.from_quat(np.atleast_2d(quat)).as_matrix(), dtype=float)


def world_to_local(
    quat: Array, v: Array, omega: Array, a: Array, alpha: Array
) -> tuple[Array, Array]:
    """Pinocchio free-flyer velocity and acceleration (N, 6) from world-frame torso motion.

    Args:
        quat: orientation (N, 4), (x, y, z, w), torso frame → world.
        v: linear velocity of the torso frame origin in world axes (N, 3) [m/s].
        omega: angular velocity in world axes (N, 3) [rad/s].
        a: linear acceleration of the torso frame origin in world axes (N, 3) [m/s²].
        alpha: angular acceleration in world axes (N, 3) [rad/s²].

    Returns:
        ``(v_b, a_b)``: local spatial velocity ``[v_lin, ω]`` and its time derivative, (N, 6).
    """
    q_, v_, w_, a_, al_ = (
        np.ascontiguousarray(np.atleast_2d(x), dtype=float) for x in (quat, v, omega, a, alpha)
    )
    n = q_.shape[0]
    v_b, a_b = np.empty((n, 6)), np.empty((n, 6))
    _world_to_local(q_, v_, w_, a_, al_, v_b, a_b)
    return v_b, a_b


@numba.njit(cache=True)  # type: ignore[misc]
def _rotate_back(
    x: float, y: float, z: float, w: float, r: Array, k: int, out: Array, j: int
) -> None:
    """``out[k, j:j+3] = Rᵀ r[k]`` for the unit quaternion ``(x, y, z, w)``: the rotation by
    its conjugate, ``r + 2w (u × r) + 2 u × (u × r)`` with ``u = −(x, y, z)``."""
    ux, uy, uz = -x, -y, -z
    rx, ry, rz = r[k, 0], r[k, 1], r[k, 2]
    cx = uy * rz - uz * ry
    cy = uz * rx - ux * rz
    cz = ux * ry - uy * rx
    out[k, j] = rx + 2.0 * (w * cx + uy * cz - uz * cy)
    out[k, j + 1] = ry + 2.0 * (w * cy + uz * cx - ux * cz)
    out[k, j + 2] = rz + 2.0 * (w * cz + ux * cy - uy * cx)


@numba.njit(cache=True)  # type: ignore[misc]
def _world_to_local(
    quat: Array, v: Array, omega: Array, a: Array, alpha: Array, v_b: Array, a_b: Array
) -> None:
    """The loop of :func:`world_to_local` (quaternions normalised, as ``Rotation`` does)."""
    for k in range(quat.shape[0]):
        x, y, z, w = quat[k, 0], quat[k, 1], quat[k, 2], quat[k, 3]
        s = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x * s, y * s, z * s, w * s
        _rotate_back(x, y, z, w, v, k, v_b, 0)
        _rotate_back(x, y, z, w, omega, k, v_b, 3)
        _rotate_back(x, y, z, w, a, k, a_b, 0)
        _rotate_back(x, y, z, w, alpha, k, a_b, 3)
        vx, vy, vz = v_b[k, 0], v_b[k, 1], v_b[k, 2]
        wx, wy, wz = v_b[k, 3], v_b[k, 4], v_b[k, 5]
        a_b[k, 0] -= wy * vz - wz * vy
        a_b[k, 1] -= wz * vx - wx * vz
        a_b[k, 2] -= wx * vy - wy * vx


def local_to_world(quat: Array, v_b: Array, a_b: Array) -> tuple[Array, Array, Array, Array]:
    """Inverse of :func:`world_to_local`: ``(v, ω, a, α)`` in world axes, each (N, 3)."""
    rot = rotation_matrices(quat)
    v_b = np.atleast_2d(v_b)
    a_b = np.atleast_2d(a_b)
    v_loc, w_loc = v_b[:, :3], v_b[:, 3:]
    a_loc = a_b[:, :3] + np.cross(w_loc, v_loc)
    v = np.einsum("nij,nj->ni", rot, v_loc)
    w = np.einsum("nij,nj->ni", rot, w_loc)
    a = np.einsum("nij,nj->ni", rot, a_loc)
    al = np.einsum("nij,nj->ni", rot, a_b[:, 3:])
    return v, w, a, al


def free_flyer_q(p: Array, quat: Array) -> Array:
    """Pinocchio free-flyer configuration (N, 7) = ``[x, y, z, qx, qy, qz, qw]``."""
    q = np.hstack([np.atleast_2d(p), np.atleast_2d(quat)])
    q[:, 3:] /= np.linalg.norm(q[:, 3:], axis=1, keepdims=True)
    return q


def quat_from_rpy(roll: Array, pitch: Array, yaw: Array) -> Array:
    """Quaternions (N, 4), (x, y, z, w), from roll, pitch, yaw [rad], R = Rz(yaw) Ry(pitch) Rx(roll).

    With x forward, y left and z up, a positive pitch (about +y) tilts the torso's top forward.
    """
    return np.asarray(
        Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll])).as_quat(), dtype=float
    )


def quat_from_forward_lean(lean: Array) -> Array:
    """Quaternions (N, 4) of a torso leaning forward by ``lean`` [rad]: a rotation by +lean about
    the lateral axis +y moves the torso's top (+z) toward +x, the walking direction."""
    lean = np.asarray(lean, dtype=float)
    return np.asarray(
        Rotation.from_rotvec(np.outer(lean, np.array([0.0, 1.0, 0.0]))).as_quat(), dtype=float
    )


__all__ = [
    "free_flyer_q",
    "local_to_world",
    "quat_from_forward_lean",
    "quat_from_rpy",
    "rotation_matrices",
    "world_to_local",
]
