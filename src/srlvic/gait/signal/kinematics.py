"""Kinematics used by the gait module: torso orientation angles and a sagittal leg model.

**Orientation.** The torso's orientation is carried as Z-Y-X Euler angles ``(roll, pitch, yaw)``
[rad], ``R = Rz(yaw)·Ry(pitch)·Rx(roll)`` (world x forward, y left, z up; positive pitch tilts the
top forward, as in :func:`srlvic.model.torso.quat_from_rpy`). :func:`orientation_from_euler` turns
the angles and their first two time derivatives into the quaternion, angular velocity and angular
acceleration (world axes) of :class:`~srlvic.gait.recording.TorsoMotion` exactly (no numerical
differentiation); :func:`euler_from_orientation` inverts it.

**Leg model.** A sagittal leg of thigh, shank and foot, with segment lengths from Winter's
anthropometric ratios (Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed., 2009,
Fig. 4.1, after Drillis & Contini): with body height H, hip (greater trochanter) height 0.530 H,
knee 0.285 H, ankle 0.039 H, foot length 0.152 H. From the leg length L (hip joint to floor,
standing, = 0.530 H):

- thigh = (0.530 − 0.285)/0.530 · L = 0.462 L,
- shank = (0.285 − 0.039)/0.530 · L = 0.464 L,
- ankle height above the sole = 0.039/0.530 · L = 0.074 L,
- heel 0.25 and metatarsal heads 0.70 of the foot length (0.152 H) behind and ahead of the ankle
  (our assumption for the ankle's place along the foot).

Segment angles are measured from the vertical, positive when the distal end is forward:
thigh ``φt = hip − pelvis_tilt`` (anterior tilt +), shank ``φs = φt − knee``, and the foot's
toe-up angle ``ψ = φs + ankle`` (dorsiflexion +). The hip joint's height over the lowest point of
the foot is ``h = lt·cos φt + ls·cos φs + drop(ψ)``, with ``drop`` the depth of the lower of heel
and toe below the ankle. On level ground the lower foot carries the body, so the hip height is
``max(h_left, h_right)`` (:func:`hip_height`): this is the torso's vertical motion when a recording
has no pelvis translation. A leg's foot lies ``lt·sin φt + ls·sin φs`` ahead of the hip
(:func:`foot_forward`); its maximum in each stride marks the heel strike (Zeni et al. 2008,
*Gait & Posture* 27:710, with the ankle instead of a heel marker).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

Array = npt.NDArray[np.float64]

WINTER_HIP = 0.530
"""Greater trochanter height / body height (Winter 2009)."""
WINTER_KNEE = 0.285
"""Knee height / body height."""
WINTER_ANKLE = 0.039
"""Ankle (malleolus) height / body height."""
WINTER_FOOT = 0.152
"""Foot length / body height."""
HEEL_FRACTION = 0.25
"""Part of the foot length behind the ankle (assumption)."""
TOE_FRACTION = 0.50
"""Part of the foot length from the ankle to the metatarsal heads (assumption)."""


@dataclass(frozen=True)
class LegGeometry:
    """Sagittal segment lengths of a human leg [m] (Winter's ratios, see the module docstring)."""

    thigh: float
    """Hip to knee [m]."""
    shank: float
    """Knee to ankle [m]."""
    ankle_height: float
    """Ankle above the sole [m]."""
    heel: float
    """Heel behind the ankle [m]."""
    toe: float
    """Metatarsal heads ahead of the ankle [m]."""

    @classmethod
    def from_leg_length(cls, leg_length: float) -> LegGeometry:
        """Geometry of a leg whose hip joint stands ``leg_length`` [m] above the floor."""
        if not (0.3 <= leg_length <= 1.5):
            raise ValueError(f"leg_length = {leg_length!r}: must lie in 0.3 … 1.5 m")
        h = leg_length / WINTER_HIP
        return cls(
            thigh=(WINTER_HIP - WINTER_KNEE) * h,
            shank=(WINTER_KNEE - WINTER_ANKLE) * h,
            ankle_height=WINTER_ANKLE * h,
            heel=HEEL_FRACTION * WINTER_FOOT * h,
            toe=TOE_FRACTION * WINTER_FOOT * h,
        )


def segment_angles(
    hip: Array, knee: Array, pelvis_tilt: Array | float = 0.0
) -> tuple[Array, Array]:
    """Thigh and shank angles from the vertical (distal end forward +) [rad]."""
    phi_t = np.asarray(hip) - pelvis_tilt
    return phi_t, phi_t - np.asarray(knee)


def leg_height(
    geom: LegGeometry,
    hip: Array,
    knee: Array,
    ankle: Array | None = None,
    pelvis_tilt: Array | float = 0.0,
) -> Array:
    """Height of the hip joint above the lowest point of this leg's foot [m].

    Args:
        hip, knee: flexion angles [rad]; ankle: dorsiflexion [rad] (``None``: a point foot at the
            ankle height below the ankle, foot kept level).
        pelvis_tilt: anterior pelvis tilt (torso pitch) [rad].
    """
    phi_t, phi_s = segment_angles(hip, knee, pelvis_tilt)
    h = geom.thigh * np.cos(phi_t) + geom.shank * np.cos(phi_s)
    if ankle is None:
        return np.asarray(h + geom.ankle_height, dtype=float)
    psi = phi_s + np.asarray(ankle)
    # foot points relative to the ankle in the foot frame (x along the sole, z up), rotated by
    # the toe-up angle ψ: z' = x sin ψ + z cos ψ
    a = geom.ankle_height
    z_heel = -geom.heel * np.sin(psi) - a * np.cos(psi)
    z_toe = geom.toe * np.sin(psi) - a * np.cos(psi)
    return np.asarray(h - np.minimum(z_heel, z_toe), dtype=float)


def hip_height(
    geom: LegGeometry,
    left: tuple[Array, Array, Array | None],
    right: tuple[Array, Array, Array | None] | None,
    pelvis_tilt: Array | float = 0.0,
) -> Array:
    """Hip-joint height above level ground [m]: the higher of the two legs' :func:`leg_height`.

    ``left``/``right`` are ``(hip, knee, ankle_or_None)`` in rad. With one leg only, that leg is
    taken as the support throughout (less accurate in its swing).
    """
    hl = leg_height(geom, left[0], left[1], left[2], pelvis_tilt)
    if right is None:
        return hl
    hr = leg_height(geom, right[0], right[1], right[2], pelvis_tilt)
    return np.maximum(hl, hr)


def foot_forward(
    geom: LegGeometry, hip: Array, knee: Array, pelvis_tilt: Array | float = 0.0
) -> Array:
    """Forward position of the ankle relative to the hip joint [m]."""
    phi_t, phi_s = segment_angles(hip, knee, pelvis_tilt)
    return np.asarray(geom.thigh * np.sin(phi_t) + geom.shank * np.sin(phi_s), dtype=float)


# ---------------------------------------------------------------- orientation


def _rz(c: Array, s: Array) -> Array:
    n = c.shape[0]
    m = np.zeros((n, 3, 3))
    m[:, 0, 0] = c
    m[:, 0, 1] = -s
    m[:, 1, 0] = s
    m[:, 1, 1] = c
    m[:, 2, 2] = 1.0
    return m


def quat_from_zyx(roll: Array, pitch: Array, yaw: Array) -> Array:
    """Quaternions (x, y, z, w), (N, 4), of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` [rad]: the product
    ``q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll)`` of the three elementary ones, written out (what
    ``Rotation.from_euler("ZYX", …)`` computes, a few times faster on a million samples)."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def orientation_from_euler(ang: Array, rate: Array, acc: Array) -> tuple[Array, Array, Array]:
    """Quaternion (x, y, z, w), angular velocity and acceleration (world axes) from Z-Y-X angles.

    Args:
        ang: ``(roll, pitch, yaw)`` per sample, (N, 3) [rad]; ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
        rate: their time derivatives (N, 3) [rad/s].
        acc: their second derivatives (N, 3) [rad/s²].

    Returns:
        ``(quat (N, 4), ω (N, 3) [rad/s], α (N, 3) [rad/s²])``.
    """
    ang = np.atleast_2d(ang)
    rate = np.atleast_2d(rate)
    acc = np.atleast_2d(acc)
    roll, pitch, yaw = ang[:, 0], ang[:, 1], ang[:, 2]
    droll, dpitch, dyaw = rate[:, 0], rate[:, 1], rate[:, 2]
    quat = quat_from_zyx(roll, pitch, yaw)
    ez = np.array([0.0, 0.0, 1.0])
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    # axes of the successive rotations in world coordinates
    a_y = np.column_stack([-sy, cy, np.zeros_like(cy)])  # Rz(yaw) e_y
    a_x = np.column_stack([cy * cp, sy * cp, -sp])  # Rz(yaw) Ry(pitch) e_x
    omega = dyaw[:, None] * ez + dpitch[:, None] * a_y + droll[:, None] * a_x
    w1 = dyaw[:, None] * ez  # angular velocity of the frame carrying a_y
    w2 = w1 + dpitch[:, None] * a_y  # ... carrying a_x
    da_y = np.cross(w1, a_y)
    da_x = np.cross(w2, a_x)
    alpha = (
        acc[:, 2][:, None] * ez
        + acc[:, 1][:, None] * a_y
        + dpitch[:, None] * da_y
        + acc[:, 0][:, None] * a_x
        + droll[:, None] * da_x
    )
    return quat, omega, alpha


def euler_from_orientation(quat: Array, omega: Array, alpha: Array) -> tuple[Array, Array, Array]:
    """Inverse of :func:`orientation_from_euler`: Z-Y-X angles and their two derivatives.

    Valid away from pitch = ±90°. Yaw is unwrapped over time (continuous).
    """
    quat = np.atleast_2d(quat)
    omega = np.atleast_2d(omega)
    alpha = np.atleast_2d(alpha)
    e = np.asarray(Rotation.from_quat(quat).as_euler("ZYX"))
    yaw, pitch, roll = np.unwrap(e[:, 0]), e[:, 1], np.unwrap(e[:, 2])
    n = quat.shape[0]
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    ez = np.tile(np.array([0.0, 0.0, 1.0]), (n, 1))
    a_y = np.column_stack([-sy, cy, np.zeros(n)])
    a_x = np.column_stack([cy * cp, sy * cp, -sp])

    def solve(w: Array) -> Array:
        # w = roll' a_x + pitch' a_y + yaw' e_z, solved in closed form (cp ≠ 0)
        d_roll = (w[:, 0] * cy + w[:, 1] * sy) / cp
        return np.column_stack([d_roll, w[:, 1] * cy - w[:, 0] * sy, w[:, 2] + sp * d_roll])

    rates = solve(omega)
    droll, dpitch, dyaw = rates[:, 0], rates[:, 1], rates[:, 2]
    w1 = dyaw[:, None] * ez
    w2 = w1 + dpitch[:, None] * a_y
    rest = alpha - dpitch[:, None] * np.cross(w1, a_y) - droll[:, None] * np.cross(w2, a_x)
    accs = solve(rest)
    ang = np.column_stack([roll, pitch, yaw])
    return ang, rates, accs


# OpenSim ground: x forward, y up, z right  →  srlvic world: x forward, y left, z up
OPENSIM_TO_WORLD = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Rotation taking OpenSim ground coordinates (x fwd, y up, z right) to ours (x fwd, y left, z up)."""


def opensim_pelvis_rotation(tilt: Array, list_: Array, rotation: Array) -> Array:
    """Pelvis orientation in OpenSim ground: body-fixed Z(tilt)·X(list)·Y(rotation), (N, 3, 3).

    This is the rotation order of the pelvis free joint in the Gait2392 and Rajagopal models.
    """
    r = Rotation.from_euler("ZXY", np.column_stack([tilt, list_, rotation]))
    return np.asarray(r.as_matrix())


def world_euler_from_opensim(tilt: Array, list_: Array, rotation: Array) -> Array:
    """Our Z-Y-X angles ``(roll, pitch, yaw)`` (N, 3) [rad] of an OpenSim pelvis orientation.

    The body frame is converted with the ground: ``R = P·R_os·Pᵀ`` with ``P`` =
    :data:`OPENSIM_TO_WORLD`; so OpenSim's +tilt (about +z, to the right) becomes a negative pitch
    (posterior lean) in our frame. A row with a missing (NaN) angle gives NaN angles (a gap,
    filled or refused by the loader like any other).
    """
    rows = np.column_stack([tilt, list_, rotation])
    ok = np.all(np.isfinite(rows), axis=1)
    out = np.full((rows.shape[0], 3), np.nan)
    if not np.any(ok):
        return out
    r_os = opensim_pelvis_rotation(rows[ok, 0], rows[ok, 1], rows[ok, 2])
    p = OPENSIM_TO_WORLD
    r = np.einsum("ij,njk,lk->nil", p, r_os, p)
    e = np.asarray(Rotation.from_matrix(r).as_euler("ZYX"))
    out[ok] = np.column_stack([np.unwrap(e[:, 2]), e[:, 1], np.unwrap(e[:, 0])])
    return out


__all__ = [
    "OPENSIM_TO_WORLD",
    "LegGeometry",
    "euler_from_orientation",
    "foot_forward",
    "hip_height",
    "leg_height",
    "opensim_pelvis_rotation",
    "orientation_from_euler",
    "segment_angles",
    "world_euler_from_opensim",
]
