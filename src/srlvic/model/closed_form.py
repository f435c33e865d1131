"""Closed-form (numba-compiled) dynamics of the default SRL topology, checked against Pinocchio.

The Pinocchio model (:class:`srlvic.model.dynamics.SRLModel`) is the reference; this module
re-derives the same quantities for the one topology the generated URDF has, so that the
controller and the plant evaluate them without Python glue:

- a free-flyer torso ``q_b = [x y z qx qy qz qw]``, ``v_b`` local spatial velocity, ``a_b = v̇_b``;
- ``hip`` revolute about ±y, placed at a translation ``r1`` from the torso frame (no rotation);
- ``knee`` revolute about ±y, placed at a translation ``r2`` from the hip frame (no rotation);
- a ``foot`` frame on the knee joint at translation ``r3``;
- any mass, centre of mass and (full, symmetric) rotational inertia of the two bodies, any
  gravity vector and joint armature.

:func:`kernel_params` reads these numbers from the Pinocchio model itself and returns ``None``
when the model has another structure (rotated joint frames, other axes, other joint types, a foot
frame on another joint); the caller then stays on the Pinocchio path.

The dynamics are a recursive Newton–Euler pass over the two bodies (:func:`rnea`), written out in
3-D scalar arithmetic in each body's frame (Pinocchio's conventions: spatial velocities and
accelerations in local coordinates, gravity entering as a base acceleration ``−g``); the
joint-space inertia is the composite-rigid-body formula (:func:`mass_matrix`). All kernels are
allocation-free. The plant's compiled step (:mod:`srlvic.sim.kernel`) and the hybrid controller
(:mod:`srlvic.control.hybrid`) both use them from here.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)

if TYPE_CHECKING:
    from srlvic.model.dynamics import SRLModel

Array = npt.NDArray[np.float64]

# -- parameter vector (from kernel_params) ----------------------------------------------------------
P_R1 = 0
"""Hip joint position in the torso frame (3) [m]."""
P_S1 = 3
"""Hip axis sign: the axis is ``(0, s1, 0)`` [-]."""
P_R2 = 4
"""Knee joint position in the hip frame (3) [m]."""
P_S2 = 7
"""Knee axis sign: the axis is ``(0, s2, 0)`` [-]."""
P_R3 = 8
"""Foot frame position in the knee frame (3) [m]."""
P_M1 = 11
"""Thigh mass [kg], then its centre of mass (3) [m] and inertia about it (xx xy xz yy yz zz)."""
P_M2 = 21
"""Shank mass [kg], then its centre of mass (3) [m] and inertia about it (xx xy xz yy yz zz)."""
P_G = 31
"""Gravity, world (3) [m/s²]."""
P_ARM = 34
"""Joint armature (2) [kg·m²]."""
PARAM_SIZE = 36

_TOL = 1e-12


# ==================================================================================================
# Applicability and parameters (Python)
# ==================================================================================================
def _y_axis_signs(model: Any, joint_ids: tuple[int, int]) -> tuple[float, float] | None:
    """Axis signs ``(s1, s2)`` if both joints are 1-dof revolute joints about ±y of their frame
    (with the placement translated only), else ``None``."""
    signs: list[float] = []
    for jid in joint_ids:
        if model.nqs[jid] != 1 or model.nvs[jid] != 1:
            return None
        placement = model.jointPlacements[jid]
        if np.max(np.abs(np.asarray(placement.rotation) - np.eye(3))) > _TOL:
            return None
    data = model.createData()
    for angles in ((0.7, -1.9), (-2.3, 1.1)):
        q = pin.neutral(model)
        signs = []
        for jid, angle in zip(joint_ids, angles, strict=True):
            q[model.idx_qs[jid]] = angle
        pin.forwardKinematics(model, data, q)
        for jid, angle in zip(joint_ids, angles, strict=True):
            S = np.asarray(data.joints[jid].S, dtype=float).reshape(6)
            if abs(abs(S[4]) - 1.0) > _TOL or np.max(np.abs(np.delete(S, 4))) > _TOL:
                return None
            sign = float(np.sign(S[4]))
            c, s = math.cos(sign * angle), math.sin(sign * angle)
            expected = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            liMi = data.liMi[jid]
            if np.max(np.abs(np.asarray(liMi.rotation) - expected)) > _TOL:
                return None
            offset = np.asarray(liMi.translation) - model.jointPlacements[jid].translation
            if np.max(np.abs(offset)) > _TOL:
                return None
            signs.append(sign)
    return signs[0], signs[1]


def kernel_params(srl_model: SRLModel) -> Array | None:
    """Parameter vector (:data:`PARAM_SIZE`) of the compiled kernels, read from the Pinocchio
    model of ``srl_model``, or ``None`` when the model is not the topology the kernels cover
    (free-flyer torso → hip → knee → foot; both joints revolute about ±y; joint placements and
    the foot frame translated only)."""
    model = srl_model.model
    hip, knee = srl_model.hip_joint_id, srl_model.knee_joint_id
    if model.njoints != 4 or model.nq != 9 or model.nv != 8:
        return None
    if model.joints[1].shortname() != "JointModelFreeFlyer" or model.parents[1] != 0:
        return None
    if model.parents[hip] != 1 or model.parents[knee] != hip:
        return None
    if np.max(np.abs(np.asarray(model.jointPlacements[1].homogeneous) - np.eye(4))) > _TOL:
        return None
    signs = _y_axis_signs(model, (hip, knee))
    if signs is None:
        return None
    s1, s2 = signs
    frame = model.frames[srl_model.foot_frame_id]
    if frame.parentJoint != knee:
        return None
    g = model.gravity
    if np.max(np.abs(np.asarray(g.angular))) > 0.0:
        return None
    p = np.zeros(PARAM_SIZE)
    p[P_R1 : P_R1 + 3] = model.jointPlacements[hip].translation
    p[P_S1] = s1
    p[P_R2 : P_R2 + 3] = model.jointPlacements[knee].translation
    p[P_S2] = s2
    p[P_R3 : P_R3 + 3] = frame.placement.translation
    for base, jid in ((P_M1, hip), (P_M2, knee)):
        inertia = model.inertias[jid]
        I = np.asarray(inertia.inertia, dtype=float)
        if np.max(np.abs(I - I.T)) > 1e-12 * max(1.0, float(np.max(np.abs(I)))):
            return None
        p[base] = inertia.mass
        p[base + 1 : base + 4] = inertia.lever
        p[base + 4 : base + 10] = (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])
    p[P_G : P_G + 3] = g.linear
    p[P_ARM] = model.armature[model.idx_vs[hip]]
    p[P_ARM + 1] = model.armature[model.idx_vs[knee]]
    if not np.all(np.isfinite(p)):
        return None
    return p


# ==================================================================================================
# 3-D helpers (inlined by LLVM; tuples of floats, no allocation)
# ==================================================================================================
@numba.njit(cache=True, inline="always")
def _cross(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> tuple[float, float, float]:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True, inline="always")
def _rot_q(q: Array) -> tuple[float, float, float, float, float, float, float, float, float]:
    """Rotation matrix (row-major) of quaternion ``q[3:7] = (x, y, z, w)`` (Eigen's formula)."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    return (
        1.0 - (tyy + tzz),
        txy - twz,
        txz + twy,
        txy + twz,
        1.0 - (txx + tzz),
        tyz - twx,
        txz - twy,
        tyz + twx,
        1.0 - (txx + tyy),
    )


@numba.njit(cache=True, inline="always")
def _ry(c: float, s: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``Ry(φ) (x, y, z)`` with ``c = cos φ``, ``s = sin φ``."""
    return c * x + s * z, y, -s * x + c * z


@numba.njit(cache=True, inline="always")
def _ryt(c: float, s: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``Ry(φ)ᵀ (x, y, z)``."""
    return c * x - s * z, y, s * x + c * z


@numba.njit(cache=True, inline="always")
def _inertia_mul(
    p: Array, b: int, vx: float, vy: float, vz: float, wx: float, wy: float, wz: float
) -> tuple[float, float, float, float, float, float]:
    """Spatial inertia of the body at ``p[b:b+10]`` times the motion ``(v, ω)``: ``(f, n)``."""
    m = p[b]
    cx, cy, cz = p[b + 1], p[b + 2], p[b + 3]
    ixx, ixy, ixz, iyy, iyz, izz = p[b + 4], p[b + 5], p[b + 6], p[b + 7], p[b + 8], p[b + 9]
    ux, uy, uz = _cross(wx, wy, wz, cx, cy, cz)
    fx, fy, fz = m * (vx + ux), m * (vy + uy), m * (vz + uz)
    kx, ky, kz = _cross(cx, cy, cz, fx, fy, fz)
    nx = ixx * wx + ixy * wy + ixz * wz + kx
    ny = ixy * wx + iyy * wy + iyz * wz + ky
    nz = ixz * wx + iyz * wy + izz * wz + kz
    return fx, fy, fz, nx, ny, nz


@numba.njit(cache=True, inline="always")
def _body_force(
    p: Array,
    b: int,
    vx: float,
    vy: float,
    vz: float,
    wx: float,
    wy: float,
    wz: float,
    ax: float,
    ay: float,
    az: float,
    alx: float,
    aly: float,
    alz: float,
) -> tuple[float, float, float, float, float, float]:
    """Newton–Euler body force ``I a + v ×* (I v)`` in the body frame."""
    f0, f1, f2, n0, n1, n2 = _inertia_mul(p, b, ax, ay, az, alx, aly, alz)
    h0, h1, h2, k0, k1, k2 = _inertia_mul(p, b, vx, vy, vz, wx, wy, wz)
    c0, c1, c2 = _cross(wx, wy, wz, h0, h1, h2)
    d0, d1, d2 = _cross(wx, wy, wz, k0, k1, k2)
    e0, e1, e2 = _cross(vx, vy, vz, h0, h1, h2)
    return f0 + c0, f1 + c1, f2 + c2, n0 + d0 + e0, n1 + d1 + e1, n2 + d2 + e2


# ==================================================================================================
# Core: recursive Newton–Euler over thigh and shank with the torso as the moving base
# ==================================================================================================
@numba.njit(cache=True, inline="always")
def rnea_base(
    p: Array,
    qb: Array,
    vb: Array,
    ab: Array,
    rest: bool,
    gravity: bool,
    q0: float,
    q1: float,
    v0: float,
    v1: float,
    a0: float,
    a1: float,
) -> tuple[float, float, float, float, float, float]:
    """Joint torques ``rnea(q, v, a)[6:]`` and the links' force on the base ``f_B`` (torso axes,
    3) with its moment about the base origin's y axis ``n_By``: the planar base rows
    ``rnea(q, v, a)[(0, 2, 4)]`` of a massless base are ``(f_Bx, f_Bz, n_By)``.
    ``rest``: the torso is at rest (``v_b = a_b = 0``); ``gravity``: include it."""
    R = _rot_q(qb)
    g0, g1, g2 = p[P_G], p[P_G + 1], p[P_G + 2]
    # gravity in the torso frame (Rᵀ g)
    if gravity:
        gl0 = R[0] * g0 + R[3] * g1 + R[6] * g2
        gl1 = R[1] * g0 + R[4] * g1 + R[7] * g2
        gl2 = R[2] * g0 + R[5] * g1 + R[8] * g2
    else:
        gl0 = gl1 = gl2 = 0.0
    if rest:
        vB0 = vB1 = vB2 = wB0 = wB1 = wB2 = 0.0
        aB0 = aB1 = aB2 = alB0 = alB1 = alB2 = 0.0
    else:
        vB0, vB1, vB2, wB0, wB1, wB2 = vb[0], vb[1], vb[2], vb[3], vb[4], vb[5]
        aB0, aB1, aB2, alB0, alB1, alB2 = ab[0], ab[1], ab[2], ab[3], ab[4], ab[5]
    aB0 -= gl0
    aB1 -= gl1
    aB2 -= gl2
    s1, s2 = p[P_S1], p[P_S2]
    # -- hip (thigh body) --
    r0, r1, r2 = p[P_R1], p[P_R1 + 1], p[P_R1 + 2]
    c, s = math.cos(s1 * q0), math.sin(s1 * q0)
    x0, x1, x2 = _cross(wB0, wB1, wB2, r0, r1, r2)
    vH0, vH1, vH2 = _ryt(c, s, vB0 + x0, vB1 + x1, vB2 + x2)
    wH0, wH1, wH2 = _ryt(c, s, wB0, wB1, wB2)
    jw = s1 * v0  # joint angular velocity about y
    wH1 += jw
    x0, x1, x2 = _cross(alB0, alB1, alB2, r0, r1, r2)
    aH0, aH1, aH2 = _ryt(c, s, aB0 + x0, aB1 + x1, aB2 + x2)
    alH0, alH1, alH2 = _ryt(c, s, alB0, alB1, alB2)
    alH1 += s1 * a0
    # v × (0, S q̇): linear v_lin × S q̇, angular ω × S q̇ (S q̇ = (0, jw, 0))
    aH0 += -vH2 * jw
    aH2 += vH0 * jw
    alH0 += -wH2 * jw
    alH2 += wH0 * jw
    cH, sH = c, s
    # -- knee (shank body) --
    r0, r1, r2 = p[P_R2], p[P_R2 + 1], p[P_R2 + 2]
    c, s = math.cos(s2 * q1), math.sin(s2 * q1)
    x0, x1, x2 = _cross(wH0, wH1, wH2, r0, r1, r2)
    vK0, vK1, vK2 = _ryt(c, s, vH0 + x0, vH1 + x1, vH2 + x2)
    wK0, wK1, wK2 = _ryt(c, s, wH0, wH1, wH2)
    jw = s2 * v1
    wK1 += jw
    x0, x1, x2 = _cross(alH0, alH1, alH2, r0, r1, r2)
    aK0, aK1, aK2 = _ryt(c, s, aH0 + x0, aH1 + x1, aH2 + x2)
    alK0, alK1, alK2 = _ryt(c, s, alH0, alH1, alH2)
    alK1 += s2 * a1
    aK0 += -vK2 * jw
    aK2 += vK0 * jw
    alK0 += -wK2 * jw
    alK2 += wK0 * jw
    # -- backward pass --
    fK0, fK1, fK2, _, nK1, _ = _body_force(
        p, P_M2, vK0, vK1, vK2, wK0, wK1, wK2, aK0, aK1, aK2, alK0, alK1, alK2
    )
    tau1 = s2 * nK1 + p[P_ARM + 1] * a1
    fH0, fH1, fH2, _, nH1, _ = _body_force(
        p, P_M1, vH0, vH1, vH2, wH0, wH1, wH2, aH0, aH1, aH2, alH0, alH1, alH2
    )
    e0, e1, e2 = _ry(c, s, fK0, fK1, fK2)
    _, x1, _ = _cross(r0, r1, r2, e0, e1, e2)
    fH0 += e0
    fH1 += e1
    fH2 += e2
    nH1 += nK1 + x1  # y of Ry(φ2) n_K + r2 × Ry(φ2) f_K
    tau0 = s1 * nH1 + p[P_ARM] * a0
    # f_B = Ry(φ1) (f_H + Ry(φ2) f_K); moment about the base origin: n_H + r1 × f_B (y part)
    t0, t1, t2 = _ry(cH, sH, fH0, fH1, fH2)
    nBy = nH1 + p[P_R1 + 2] * t0 - p[P_R1] * t2
    return tau0, tau1, t0, t1, t2, nBy


@numba.njit(cache=True, inline="always")
def rnea(
    p: Array,
    qb: Array,
    vb: Array,
    ab: Array,
    rest: bool,
    q0: float,
    q1: float,
    v0: float,
    v1: float,
    a0: float,
    a1: float,
) -> tuple[float, float, float, float, float]:
    """Joint torques ``rnea(q, v, a)[6:]`` and ``Σ_i R_i f_i`` (world axes, linear part of the
    body forces, ``= Σ m_i (a_ci − g)``). ``rest``: the torso is at rest (``v_b = a_b = 0``)."""
    tau0, tau1, t0, t1, t2, _ = rnea_base(p, qb, vb, ab, rest, True, q0, q1, v0, v1, a0, a1)
    R = _rot_q(qb)
    F0 = R[0] * t0 + R[1] * t1 + R[2] * t2
    F1 = R[3] * t0 + R[4] * t1 + R[5] * t2
    F2 = R[6] * t0 + R[7] * t1 + R[8] * t2
    return tau0, tau1, F0, F1, F2


@numba.njit(cache=True, inline="always")
def planar_rows(
    p: Array,
    qb: Array,
    vb: Array,
    ab: Array,
    q0: float,
    q1: float,
    v0: float,
    v1: float,
    zero6: Array,
    unit6: Array,
    out_M: Array,
    out_h: Array,
) -> None:
    """The planar rows ``(v_x, v_z, ω_y, hip, knee)`` of the whole-body dynamics of a massless
    base carrying the SRL: ``out_M`` (5, 5) = ``crba(q)`` on those rows and columns, ``out_h``
    (5) = ``rnea(q, v, [a_b, 0])`` on those rows. ``zero6`` and ``unit6`` are (6,) work arrays
    (``zero6`` must hold zeros)."""
    t0, t1, f0, _, f2, n1 = rnea_base(p, qb, vb, ab, False, True, q0, q1, v0, v1, 0.0, 0.0)
    out_h[0] = f0
    out_h[1] = f2
    out_h[2] = n1
    out_h[3] = t0
    out_h[4] = t1
    for c, row in enumerate((0, 2, 4)):  # base columns by unit base accelerations
        for i in range(6):
            unit6[i] = 0.0
        unit6[row] = 1.0
        t0, t1, f0, _, f2, n1 = rnea_base(
            p, qb, zero6, unit6, False, False, q0, q1, 0.0, 0.0, 0.0, 0.0
        )
        out_M[0, c] = f0
        out_M[1, c] = f2
        out_M[2, c] = n1
        out_M[3, c] = t0
        out_M[4, c] = t1
    m00, m01, m11 = mass_matrix(p, q1)
    for r in range(3):
        out_M[r, 3] = out_M[3, r]
        out_M[r, 4] = out_M[4, r]
    out_M[3, 3] = m00
    out_M[3, 4] = m01
    out_M[4, 3] = m01
    out_M[4, 4] = m11


@numba.njit(cache=True, inline="always")
def mass_matrix(p: Array, q1: float) -> tuple[float, float, float]:
    """Joint-space inertia ``(M00, M01, M11)`` (composite rigid bodies; torso pose-independent)."""
    s1, s2 = p[P_S1], p[P_S2]
    r0, r1, r2 = p[P_R2], p[P_R2 + 1], p[P_R2 + 2]
    c, s = math.cos(s2 * q1), math.sin(s2 * q1)
    # knee column: unit knee rate seen by the shank (its axis is the shank's y axis)
    f0, f1, f2, _, n1, _ = _inertia_mul(p, P_M2, 0.0, 0.0, 0.0, 0.0, s2, 0.0)
    m11 = s2 * n1 + p[P_ARM + 1]
    e0, e1, e2 = _ry(c, s, f0, f1, f2)
    _, x1, _ = _cross(r0, r1, r2, e0, e1, e2)
    m01 = s1 * (n1 + x1)  # (Ry n)_y = n_y
    # hip column: unit hip rate; the thigh turns about its y axis, the shank is carried along
    _, _, _, _, n1, _ = _inertia_mul(p, P_M1, 0.0, 0.0, 0.0, 0.0, s1, 0.0)
    m00 = s1 * n1
    u0, u1, u2 = _cross(0.0, s1, 0.0, r0, r1, r2)
    u0, u1, u2 = _ryt(c, s, u0, u1, u2)
    f0, f1, f2, _, n1, _ = _inertia_mul(p, P_M2, u0, u1, u2, 0.0, s1, 0.0)
    e0, e1, e2 = _ry(c, s, f0, f1, f2)
    _, x1, _ = _cross(r0, r1, r2, e0, e1, e2)
    m00 += s1 * (n1 + x1) + p[P_ARM]
    return m00, m01, m11


@numba.njit(cache=True, inline="always")
def foot_kinematics(
    p: Array, qb: Array, vb: Array, q0: float, q1: float, v0: float, v1: float
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """Foot position (3), velocity (3) and SRL Jacobian (3×2 row-major), world axes."""
    R = _rot_q(qb)
    s1, s2 = p[P_S1], p[P_S2]
    c, s = math.cos(s1 * q0), math.sin(s1 * q0)
    c2, sn2 = math.cos(s2 * q1), math.sin(s2 * q1)
    # foot relative to the knee, then to the hip, in torso axes
    k0, k1, k2 = _ry(c2, sn2, p[P_R3], p[P_R3 + 1], p[P_R3 + 2])
    k0, k1, k2 = _ry(c, s, k0, k1, k2)
    h0, h1, h2 = _ry(c, s, p[P_R2], p[P_R2 + 1], p[P_R2 + 2])
    h0 += k0
    h1 += k1
    h2 += k2
    b0, b1, b2 = p[P_R1] + h0, p[P_R1 + 1] + h1, p[P_R1 + 2] + h2
    # Jacobian columns in torso axes: (0, s_i, 0) × (foot − joint)
    j00, j20 = s1 * h2, -s1 * h0  # (their y components are zero)
    j01, j21 = s2 * k2, -s2 * k0
    x0, x1, x2 = _cross(vb[3], vb[4], vb[5], b0, b1, b2)
    u0 = vb[0] + x0 + j00 * v0 + j01 * v1
    u1 = vb[1] + x1
    u2 = vb[2] + x2 + j20 * v0 + j21 * v1
    return (
        qb[0] + R[0] * b0 + R[1] * b1 + R[2] * b2,
        qb[1] + R[3] * b0 + R[4] * b1 + R[5] * b2,
        qb[2] + R[6] * b0 + R[7] * b1 + R[8] * b2,
        R[0] * u0 + R[1] * u1 + R[2] * u2,
        R[3] * u0 + R[4] * u1 + R[5] * u2,
        R[6] * u0 + R[7] * u1 + R[8] * u2,
        R[0] * j00 + R[2] * j20,
        R[0] * j01 + R[2] * j21,
        R[3] * j00 + R[5] * j20,
        R[3] * j01 + R[5] * j21,
        R[6] * j00 + R[8] * j20,
        R[6] * j01 + R[8] * j21,
    )


# ==================================================================================================
# Public kernels
# ==================================================================================================
@numba.njit(cache=True, inline="always")
def srl_rows(
    p: Array,
    q_b: Array,
    v_b: Array,
    a_b: Array,
    q_s: Array,
    v_s: Array,
    out_M: Array,
    out_h: Array,
    out_foot: Array,
    out_foot_v: Array,
    out_J: Array,
) -> None:
    """The SRL rows of the whole-body dynamics at one state (world axes for the foot).

    Args:
        p: :func:`kernel_params` vector.
        q_b, v_b, a_b: torso configuration (7), local velocity (6), acceleration (6).
        q_s, v_s: SRL joint angles and rates (2).
        out_M: receives ``M_ss`` (2, 2) = ``crba(q)[6:, 6:]``.
        out_h: receives ``rnea(q, v, [a_b, 0])[6:]`` (2): gravity, Coriolis, torso coupling.
        out_foot: receives the foot frame position (3).
        out_foot_v: receives the foot velocity, torso motion included (3).
        out_J: receives the foot's LOCAL_WORLD_ALIGNED linear Jacobian, SRL columns (3, 2).
    """
    q0, q1, v0, v1 = q_s[0], q_s[1], v_s[0], v_s[1]
    m00, m01, m11 = mass_matrix(p, q1)
    out_M[0, 0] = m00
    out_M[0, 1] = m01
    out_M[1, 0] = m01
    out_M[1, 1] = m11
    t0, t1, _, _, _ = rnea(p, q_b, v_b, a_b, False, q0, q1, v0, v1, 0.0, 0.0)
    out_h[0] = t0
    out_h[1] = t1
    f = foot_kinematics(p, q_b, v_b, q0, q1, v0, v1)
    for i in range(3):
        out_foot[i] = f[i]
        out_foot_v[i] = f[3 + i]
    out_J[0, 0], out_J[0, 1] = f[6], f[7]
    out_J[1, 0], out_J[1, 1] = f[8], f[9]
    out_J[2, 0], out_J[2, 1] = f[10], f[11]


@numba.njit(cache=True, inline="always")
def mount_force(
    p: Array,
    q_b: Array,
    v_b: Array,
    a_b: Array,
    q_s: Array,
    v_s: Array,
    a_s: Array,
    f_foot: Array,
    out: Array,
) -> None:
    """Force the SRL applies to the torso at the mount, world axes, into ``out`` (3) [N]:
    ``f_foot + m g − Σ m_i a_ci`` (as :meth:`SRLDynamics.mount_force`)."""
    _, _, F0, F1, F2 = rnea(p, q_b, v_b, a_b, False, q_s[0], q_s[1], v_s[0], v_s[1], a_s[0], a_s[1])
    out[0] = f_foot[0] - F0
    out[1] = f_foot[1] - F1
    out[2] = f_foot[2] - F2


@numba.njit(cache=True, inline="always")
def bias_rest(p: Array, q_b: Array, q_s: Array, v_s: Array, out_h: Array) -> None:
    """``rnea(q, [0_6, v_s], 0)[6:]`` (2) into ``out_h``: the SRL's bias on a torso at rest in its
    pose (``C_ss q̇_s + G_s``, as :meth:`SRLDynamics.bias_fixed_torso`)."""
    t0, t1, _, _, _ = rnea(p, q_b, q_b, q_b, True, q_s[0], q_s[1], v_s[0], v_s[1], 0.0, 0.0)
    out_h[0] = t0
    out_h[1] = t1


__all__ = [
    "PARAM_SIZE",
    "bias_rest",
    "foot_kinematics",
    "kernel_params",
    "mass_matrix",
    "mount_force",
    "planar_rows",
    "rnea",
    "rnea_base",
    "srl_rows",
]
