"""Compiled (numba) steps of the hardware plant, the same algorithm as the reference
:class:`srlvic.sim.hardware.HardwarePlant` (checked against it to 1e-9).

The plant's numbers go into a configuration vector (``H_*`` indices) and its working state into
one state vector (``S_*`` indices); the drive's encoder ring and the queue of host commands are
two more arrays. The dynamics are :func:`srlvic.model.closed_form.planar_rows` (the planar base
rows and the joints of the whole-body model) plus the frame body, the user and the strap; the
linear system is at most 7 × 7 and is solved by Gaussian elimination with partial pivoting.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
import numpy.typing as npt

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)
from srlvic.model.closed_form import foot_kinematics, kernel_params, planar_rows, rnea
from srlvic.sim.kernel import _stop, ground_force

if TYPE_CHECKING:
    from srlvic.control.types import MotorCommand

# The plant this backend serves (srlvic.sim.hardware.HardwarePlant, which imports this module) is
# typed structurally here: it hands itself in.
HardwarePlant = Any
HardwareState = Any

Array = npt.NDArray[np.float64]

# -- configuration vector ----------------------------------------------------------------------------
H_DT, H_NSUB, H_DRIVE_EVERY, H_WINDOW, H_LATENCY = 0, 1, 2, 3, 4
H_DRIVE_LOOP, H_QUANTISE, H_ACTUATED, H_ROTOR_SIDE = 5, 6, 7, 8
H_JOINT = 9
"""Per joint ``j`` the block at ``H_JOINT + j * J_SIZE``: the ``J_*`` offsets."""
(J_COMPLIANT, J_ARM, J_QUANTUM, J_KT, J_CT, J_HALF, J_TAUC, J_BV, J_WEPS, J_BETA, J_GAMMA,
 J_PEAK, J_RATED, J_NOLOAD, J_P, J_V, J_T, J_KP, J_KD) = range(19)  # fmt: skip
J_SIZE = 19
H_NY = H_JOINT + 2 * J_SIZE  # 47
H_DOFS = H_NY + 1  # (5) codes of the active body coordinates, −1 unused
H_HUMAN = H_DOFS + 5  # (6) m_h k_h c_h I_h k_θ c_θ
H_STRAP = H_HUMAN + 6  # (4) K C K_θ C_θ
H_FRAME = H_STRAP + 4  # (2) m_f I_f
H_DAMP, H_K_STOP, H_C_STOP = H_FRAME + 2, H_FRAME + 3, H_FRAME + 4
H_LO, H_HI = H_FRAME + 5, H_FRAME + 7  # (2) each
H_GROUND = H_FRAME + 9  # (10) as srlvic.sim.kernel.ground_force's ``gp``
H_WEIGHT = H_GROUND + 10  # m_total · |g| [N]
CONFIG_SIZE = H_WEIGHT + 1

# -- state vector -----------------------------------------------------------------------------------
S_T, S_K = 0, 1
S_Q, S_V, S_A = 2, 4, 6
S_PHI, S_W, S_WD = 8, 10, 12
S_Y, S_YD, S_YDD = 14, 19, 24  # (5) each
S_TAU, S_TAU_REQ, S_SAT = 29, 31, 33
S_FOOT, S_FOOT_V, S_F = 35, 38, 41
S_CONTACT = 44  # (5) in_contact anchored sliding anchor_x anchor_y
S_QB, S_VB, S_AB = 49, 56, 62  # (7) (6) (6)
S_ENC, S_ENC_V, S_Q_REPLY, S_V_REPLY = 68, 70, 72, 74
S_ACTIVE = 76  # (10) command in use: p v kp kd τ_ff, each (2)
S_RING_I = 86
S_A_SYS = 87  # (49) cached system matrix (7 × 7, row-major, n × n used)
S_RHS = S_A_SYS + 49  # (7)
S_TMAP = S_RHS + 7  # (15) T (3 × 5, row-major)
S_QUEUE_N = S_TMAP + 15  # commands waiting
S_QUEUE_HEAD = S_QUEUE_N + 1
S_TAU_OUT = S_QUEUE_HEAD + 1  # (2) the current loop's output at the step's end
S_QT = S_TAU_OUT + 2  # (7) the user's trunk (the torso IMU): pose
S_VT = S_QT + 7  # (6) its velocity, local
S_AT = S_VT + 6  # (6) its acceleration, local
STATE_SIZE = S_AT + 6
QUEUE_ROW = 11
"""A queued command: arrival step, then ``p v kp kd τ_ff`` (2 each)."""

Y_ZH, Y_TH, Y_SX, Y_SZ, Y_ST = 0, 1, 2, 3, 4


def config_vector(plant: HardwarePlant) -> Array:
    """The configuration vector of ``plant`` (its :class:`HardwareSetup` and model)."""
    su = plant.setup
    c = np.zeros(CONFIG_SIZE)
    c[H_DT] = su.dt
    c[H_NSUB] = su.nsub
    c[H_DRIVE_EVERY] = su.drive_every
    c[H_WINDOW] = su.window
    c[H_LATENCY] = su.latency
    c[H_DRIVE_LOOP] = float(su.drive_loop)
    c[H_QUANTISE] = float(su.quantise)
    c[H_ACTUATED] = float(su.actuated)
    c[H_ROTOR_SIDE] = float(su.rotor_side)
    for j in range(2):
        b = H_JOINT + j * J_SIZE
        vals = (
            float(su.compliant[j]), su.arm[j], su.quantum[j], su.k_t[j], su.c_t[j], su.half_gap[j],
            su.tau_c[j], su.b_v[j], su.w_eps[j], su.beta[j], su.gamma[j], su.peak[j], su.rated[j],
            su.no_load[j],
            *su.mit[j],
        )  # fmt: skip
        c[b : b + J_SIZE] = vals
    c[H_NY] = len(su.dofs)
    c[H_DOFS : H_DOFS + 5] = -1.0
    c[H_DOFS : H_DOFS + len(su.dofs)] = su.dofs
    c[H_HUMAN : H_HUMAN + 6] = su.human
    c[H_STRAP : H_STRAP + 4] = su.strap
    c[H_FRAME : H_FRAME + 2] = su.frame
    srl = plant.srl
    c[H_DAMP] = srl.joint_damping
    c[H_K_STOP] = plant.params.joint_stop_stiffness
    c[H_C_STOP] = plant.params.joint_stop_damping
    c[H_LO : H_LO + 2] = srl.q_lower
    c[H_HI : H_HI + 2] = srl.q_upper
    g = plant.ground_params
    c[H_GROUND : H_GROUND + 10] = (
        srl.foot_radius, g.height, 1.0 if g.model == "hunt_crossley" else 0.0, g.stiffness,
        g.damping, g.dissipation, g.friction, g.tangential_stiffness, g.tangential_damping,
        g.belt_speed or 0.0,
    )  # fmt: skip
    c[H_WEIGHT] = plant._m_total * plant._g
    return c


# ==================================================================================================
# Small numerics
# ==================================================================================================
@numba.njit(cache=True)
def _field(x: float, lo: float, hi: float, bits: int) -> float:
    """As :func:`srlvic.model.hardware.field_value`."""
    if x > hi:
        x = hi
    elif x < lo:
        x = lo
    n = float((1 << bits) - 1)
    u = int((x - lo) * n / (hi - lo))
    return float(u) * (hi - lo) / n + lo


@numba.njit(cache=True)
def _quantise(x: float, quantum: float) -> float:
    if quantum <= 0.0:
        return x
    return np.rint(x / quantum) * quantum


@numba.njit(cache=True)
def _friction(tau_c: float, b_v: float, w_eps: float, w: float) -> float:
    return tau_c * math.tanh(w / w_eps) + b_v * w


@numba.njit(cache=True)
def _transmission(k: float, c: float, half: float, delta: float, rate: float) -> float:
    if half <= 0.0:
        return k * delta + c * rate
    if delta > half:
        return max(0.0, k * (delta - half) + c * rate)
    if delta < -half:
        return min(0.0, k * (delta + half) + c * rate)
    return 0.0


@numba.njit(cache=True)
def _envelope(peak: float, rated: float, no_load: float, tau: float, w: float) -> float:
    limit = peak
    aw = abs(w)
    if tau * w > 0.0 and aw > rated:
        limit = peak * max(0.0, (no_load - aw) / (no_load - rated))
    return min(limit, max(-limit, tau))


@numba.njit(cache=True, inline="always")
def _solve(A: Array, b: Array, n: int, work: Array, x: Array) -> None:
    """``x = A⁻¹ b`` for the leading ``n × n`` block (A row-major flat, unchanged), Gaussian
    elimination with partial pivoting in ``work`` ((n, n + 1) flat, ≥ 56 entries)."""
    m = n + 1
    for i in range(n):
        for j in range(n):
            work[i * m + j] = A[i * 7 + j]
        work[i * m + n] = b[i]
    for col in range(n):
        piv = col
        best = abs(work[col * m + col])
        for r in range(col + 1, n):
            v = abs(work[r * m + col])
            if v > best:
                best = v
                piv = r
        if piv != col:
            for j in range(m):
                tmp = work[col * m + j]
                work[col * m + j] = work[piv * m + j]
                work[piv * m + j] = tmp
        d = work[col * m + col]
        for r in range(col + 1, n):
            f = work[r * m + col] / d
            if f != 0.0:
                for j in range(col, m):
                    work[r * m + j] -= f * work[col * m + j]
    for i in range(n - 1, -1, -1):
        acc = work[i * m + n]
        for j in range(i + 1, n):
            acc -= work[i * m + j] * x[j]
        x[i] = acc / work[i * m + i]


@numba.njit(cache=True)
def _quat_mul_y(qi: Array, half: float, out: Array) -> None:
    """``out[3:7] = q_i ⊗ (0, sin half, 0, cos half)`` (x, y, z, w order)."""
    x1, y1, z1, w1 = qi[3], qi[4], qi[5], qi[6]
    y2, w2 = math.sin(half), math.cos(half)
    out[3] = x1 * w2 - z1 * y2
    out[4] = w1 * y2 + y1 * w2
    out[5] = z1 * w2 + x1 * y2
    out[6] = w1 * w2 - y1 * y2


@numba.njit(cache=True)
def _rot(qi: Array) -> tuple[float, float, float, float, float, float, float, float, float]:
    x, y, z, w = qi[3], qi[4], qi[5], qi[6]
    return (
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w),
        2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w),
        2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y),
    )  # fmt: skip


# ==================================================================================================
# Base state, dynamics
# ==================================================================================================
@numba.njit(cache=True)
def _base(cfg: Array, tq: Array, tv: Array, ta: Array, st: Array, with_acc: bool) -> None:
    """The frame's pose, velocity and (intended, or with ``with_acc`` actual) acceleration from
    the intended torso sample and the body coordinates; the map ``T`` into ``st``."""
    ny = int(cfg[H_NY])
    if ny == 5:  # the default (human and strap): the loops over the body rows unrolled
        _base_n(cfg, tq, tv, ta, st, with_acc, 5)
    else:
        _base_n(cfg, tq, tv, ta, st, with_acc, ny)


@numba.njit(cache=True, inline="always")
def _base_n(
    cfg: Array, tq: Array, tv: Array, ta: Array, st: Array, with_acc: bool, ny: int
) -> None:
    """:func:`_base` with ``ny`` body coordinates."""
    k = int(st[S_K])
    if k > tq.shape[0] - 1:
        k = tq.shape[0] - 1
    qi, vi, ai = tq[k], tv[k], ta[k]
    R = _rot(qi)
    T = st[S_TMAP : S_TMAP + 15]
    for i in range(15):
        T[i] = 0.0
    d0 = d1 = d2 = dd0 = dd1 = dd2 = ddd0 = ddd1 = ddd2 = 0.0
    for r in range(ny):
        dof = int(cfg[H_DOFS + r])
        if dof == Y_ZH:
            c0, c1, c2 = R[6], R[8], 0.0
        elif dof == Y_TH:
            c0, c1, c2 = 0.0, 0.0, 1.0
        elif dof == Y_SX:
            c0, c1, c2 = 1.0, 0.0, 0.0
        elif dof == Y_SZ:
            c0, c1, c2 = 0.0, 1.0, 0.0
        else:
            c0, c1, c2 = 0.0, 0.0, 1.0
        T[0 * 5 + r] = c0
        T[1 * 5 + r] = c1
        T[2 * 5 + r] = c2
        y, yd, ydd = st[S_Y + dof], st[S_YD + dof], st[S_YDD + dof]
        d0 += c0 * y
        d1 += c1 * y
        d2 += c2 * y
        dd0 += c0 * yd
        dd1 += c1 * yd
        dd2 += c2 * yd
        ddd0 += c0 * ydd
        ddd1 += c1 * ydd
        ddd2 += c2 * ydd
    # in the frame's axes (the torso's turned by the pitch deviation d2): as _full_state
    c, s = math.cos(d2), math.sin(d2)
    for r in range(ny):  # the map of the rates: translation rotated by R_yᵀ
        x, z = T[0 * 5 + r], T[1 * 5 + r]
        T[0 * 5 + r] = c * x - s * z
        T[1 * 5 + r] = s * x + c * z
    _moved(
        qi, vi, ai, R, d0, d1, d2, dd0, dd1, dd2, ddd0, ddd1, ddd2, with_acc, st, S_QB, S_VB, S_AB
    )


@numba.njit(cache=True)
def _moved(
    qi: Array,
    vi: Array,
    ai: Array,
    R: tuple[float, float, float, float, float, float, float, float, float],
    d0: float,
    d1: float,
    d2: float,
    dd0: float,
    dd1: float,
    dd2: float,
    ddd0: float,
    ddd1: float,
    ddd2: float,
    with_acc: bool,
    st: Array,
    oq: int,
    ov: int,
    oa: int,
) -> None:
    """Pose, velocity and acceleration of a body moved from the intended torso sample by the
    deviation ``d`` (torso-frame x, z, pitch) with rates ``dd``, ``ddd``, in its own axes, into
    ``st`` at ``oq``, ``ov``, ``oa`` (acceleration of ``ddd`` only ``with_acc``)."""
    st[oq] = qi[0] + R[0] * d0 + R[2] * d1
    st[oq + 1] = qi[1] + R[3] * d0 + R[5] * d1
    st[oq + 2] = qi[2] + R[6] * d0 + R[8] * d1
    _quat_mul_y(qi, 0.5 * d2, st[oq : oq + 7])
    c, s = math.cos(d2), math.sin(d2)
    ux, uz = vi[0] + dd0, vi[2] + dd1
    st[ov] = c * ux - s * uz
    st[ov + 1] = vi[1]
    st[ov + 2] = s * ux + c * uz
    st[ov + 3] = c * vi[3] - s * vi[5]
    st[ov + 4] = vi[4] + dd2
    st[ov + 5] = s * vi[3] + c * vi[5]
    st[oa] = c * ai[0] - s * ai[2] + dd2 * (-s * dd0 - c * dd1)
    st[oa + 1] = ai[1]
    st[oa + 2] = s * ai[0] + c * ai[2] + dd2 * (c * dd0 - s * dd1)
    st[oa + 3] = c * ai[3] - s * ai[5]
    st[oa + 4] = ai[4]
    st[oa + 5] = s * ai[3] + c * ai[5]
    if with_acc:
        st[oa] += c * ddd0 - s * ddd1
        st[oa + 2] += s * ddd0 + c * ddd1
        st[oa + 4] += ddd2


@numba.njit(cache=True)
def _user_imu(tq: Array, tv: Array, ta: Array, st: Array) -> None:
    """The user's trunk (where the torso IMU sits): the intended torso moved by the user's own
    deviation ``(z_h, θ_h)`` only — not by the strap's."""
    k = int(st[S_K])
    if k > tq.shape[0] - 1:
        k = tq.shape[0] - 1
    qi, vi, ai = tq[k], tv[k], ta[k]
    R = _rot(qi)
    z, zd, zdd = st[S_Y + Y_ZH], st[S_YD + Y_ZH], st[S_YDD + Y_ZH]
    th, thd, thdd = st[S_Y + Y_TH], st[S_YD + Y_TH], st[S_YDD + Y_TH]
    _moved(
        qi, vi, ai, R, R[6] * z, R[8] * z, th, R[6] * zd, R[8] * zd, thd, R[6] * zdd, R[8] * zdd,
        thdd, True, st, S_QT, S_VT, S_AT,
    )  # fmt: skip


@numba.njit(cache=True)
def _evaluate(
    p: Array, cfg: Array, tq: Array, tv: Array, ta: Array, st: Array, work: Array
) -> None:
    """As ``HardwarePlant._evaluate``: kinematics, ground force and the cached system."""
    ny = int(cfg[H_NY])
    if ny == 5:  # the default (human and strap): the loops over the body rows unrolled
        _evaluate_n(p, cfg, tq, tv, ta, st, work, 5)
    else:
        _evaluate_n(p, cfg, tq, tv, ta, st, work, ny)


@numba.njit(cache=True, inline="always")
def _evaluate_n(
    p: Array, cfg: Array, tq: Array, tv: Array, ta: Array, st: Array, work: Array, ny: int
) -> None:
    """:func:`_evaluate` with ``ny`` body coordinates."""
    _base_n(cfg, tq, tv, ta, st, False, ny)
    qb = st[S_QB : S_QB + 7]
    vb = st[S_VB : S_VB + 6]
    ab = st[S_AB : S_AB + 6]
    q0, q1, v0, v1 = st[S_Q], st[S_Q + 1], st[S_V], st[S_V + 1]
    M = work[0:25].reshape((5, 5))
    h = work[25:30]
    planar_rows(p, qb, vb, ab, q0, q1, v0, v1, work[30:36], work[36:42], M, h)
    # the frame body (mass at the base origin, isotropic inertia)
    m_f, i_f = cfg[H_FRAME], cfg[H_FRAME + 1]
    if m_f > 0.0:
        R = _rot(qb)
        gx = p[31] * R[0] + p[32] * R[3] + p[33] * R[6]
        gz = p[31] * R[2] + p[32] * R[5] + p[33] * R[8]
        # linear: m (a − g + ω × v)
        wx, wy, wz = vb[3], vb[4], vb[5]
        vx, vy, vz = vb[0], vb[1], vb[2]
        h[0] += m_f * (ab[0] - gx + (wy * vz - wz * vy))
        h[1] += m_f * (ab[2] - gz + (wx * vy - wy * vx))
        h[2] += i_f * ab[4]
        M[0, 0] += m_f
        M[1, 1] += m_f
        M[2, 2] += i_f
    f = foot_kinematics(p, qb, vb, q0, q1, v0, v1)
    for i in range(3):
        st[S_FOOT + i] = f[i]
        st[S_FOOT_V + i] = f[3 + i]
    fx, fy, fz = ground_force(
        cfg[H_GROUND : H_GROUND + 10], st[S_T], f[0], f[1], f[2], f[3], f[4], f[5],
        st[S_CONTACT : S_CONTACT + 5],
    )  # fmt: skip
    st[S_F] = fx
    st[S_F + 1] = fy
    st[S_F + 2] = fz
    # generalised ground force: base rows from the local wrench, joints from the Jacobian
    R = _rot(qb)
    lx = R[0] * fx + R[3] * fy + R[6] * fz
    lz = R[2] * fx + R[5] * fy + R[8] * fz
    rx0, ry0, rz0 = f[0] - qb[0], f[1] - qb[1], f[2] - qb[2]
    rx = R[0] * rx0 + R[3] * ry0 + R[6] * rz0
    rz = R[2] * rx0 + R[5] * ry0 + R[8] * rz0
    qg0, qg1, qg2 = lx, lz, rz * lx - rx * lz
    qg3 = f[6] * fx + f[8] * fy + f[10] * fz
    qg4 = f[7] * fx + f[9] * fy + f[11] * fz
    # system: [Tᵀ M_BB T + D, Tᵀ M_BS; M_SB T, M_SS]
    A = st[S_A_SYS : S_A_SYS + 49]
    rhs = st[S_RHS : S_RHS + 7]
    T = st[S_TMAP : S_TMAP + 15]
    for i in range(49):
        A[i] = 0.0
    for i in range(7):
        rhs[i] = 0.0
    rb0, rb1, rb2 = qg0 - h[0], qg1 - h[1], qg2 - h[2]
    for r in range(ny):
        for c in range(ny):
            acc = 0.0
            for a in range(3):
                for b in range(3):
                    acc += T[a * 5 + r] * M[a, b] * T[b * 5 + c]
            A[r * 7 + c] = acc
        for j in range(2):
            acc = 0.0
            for a in range(3):
                acc += T[a * 5 + r] * M[a, 3 + j]
            A[r * 7 + ny + j] = acc
            A[(ny + j) * 7 + r] = acc
        rhs[r] = T[0 * 5 + r] * rb0 + T[1 * 5 + r] * rb1 + T[2 * 5 + r] * rb2
    for i in range(2):
        for j in range(2):
            A[(ny + i) * 7 + ny + j] = M[3 + i, 3 + j]
    R_i = _rot(tq[min(int(st[S_K]), tq.shape[0] - 1)])
    w = cfg[H_WEIGHT]
    w_pre0, w_pre1 = w * R_i[6], w * R_i[8]
    for r in range(ny):
        dof = int(cfg[H_DOFS + r])
        y, yd = st[S_Y + dof], st[S_YD + dof]
        if dof == Y_ZH:
            A[r * 7 + r] += cfg[H_HUMAN]
            rhs[r] += -cfg[H_HUMAN + 1] * y - cfg[H_HUMAN + 2] * yd
        elif dof == Y_TH:
            A[r * 7 + r] += cfg[H_HUMAN + 3]
            rhs[r] += -cfg[H_HUMAN + 4] * y - cfg[H_HUMAN + 5] * yd
        elif dof == Y_SX:
            rhs[r] += w_pre0 - cfg[H_STRAP] * y - cfg[H_STRAP + 1] * yd
        elif dof == Y_SZ:
            rhs[r] += w_pre1 - cfg[H_STRAP] * y - cfg[H_STRAP + 1] * yd
        else:
            rhs[r] += -cfg[H_STRAP + 2] * y - cfg[H_STRAP + 3] * yd
    b = cfg[H_DAMP]
    ks, cs = cfg[H_K_STOP], cfg[H_C_STOP]
    rhs[ny] = qg3 - h[3] - b * v0 + _stop(q0, v0, cfg[H_LO], cfg[H_HI], ks, cs)
    rhs[ny + 1] = qg4 - h[4] - b * v1 + _stop(q1, v1, cfg[H_LO + 1], cfg[H_HI + 1], ks, cs)


@numba.njit(cache=True)
def _accelerations(cfg: Array, st: Array, work: Array) -> None:
    """As ``HardwarePlant._accelerations``: solve the cached system with the motor torques."""
    ny = int(cfg[H_NY])
    n = ny + 2
    b = work[42:49]
    x = work[49:56]
    for i in range(n):
        b[i] = st[S_RHS + i]
    rot0 = 0.0
    rot1 = 0.0
    for j in range(2):
        o = H_JOINT + j * J_SIZE
        q, v = st[S_Q + j], st[S_V + j]
        w = st[S_W + j]
        if cfg[o + J_COMPLIANT] != 0.0:
            t_t = _transmission(
                cfg[o + J_KT], cfg[o + J_CT], cfg[o + J_HALF], st[S_PHI + j] - q, w - v
            )
            tj = t_t
            rot = (
                st[S_TAU + j] - t_t - _friction(cfg[o + J_TAUC], cfg[o + J_BV], cfg[o + J_WEPS], w)
            )
        else:
            tj = st[S_TAU + j] - _friction(cfg[o + J_TAUC], cfg[o + J_BV], cfg[o + J_WEPS], v)
            rot = 0.0
        b[ny + j] += tj
        if j == 0:
            rot0 = rot
        else:
            rot1 = rot
    A = st[S_A_SYS : S_A_SYS + 49]
    if n == 7:  # the default: a moving human and a strap (the size known, the loops unrolled)
        _solve(A, b, 7, work[56:112], x)
    elif n == 2:  # the SRL alone (a rigid mount)
        _solve(A, b, 2, work[56:112], x)
    else:
        _solve(A, b, n, work[56:112], x)
    for i in range(5):
        st[S_YDD + i] = 0.0
    for r in range(ny):
        st[S_YDD + int(cfg[H_DOFS + r])] = x[r]
    st[S_A] = x[ny]
    st[S_A + 1] = x[ny + 1]
    for j in range(2):
        o = H_JOINT + j * J_SIZE
        if cfg[o + J_COMPLIANT] != 0.0:
            st[S_WD + j] = (rot0 if j == 0 else rot1) / cfg[o + J_ARM]
        else:
            st[S_WD + j] = st[S_A + j]


# ==================================================================================================
# Drive
# ==================================================================================================
@numba.njit(cache=True)
def _read_encoder(cfg: Array, st: Array, ring: Array, first: bool) -> None:
    rotor = cfg[H_ROTOR_SIDE] != 0.0
    for j in range(2):
        src = st[S_PHI + j] if rotor else st[S_Q + j]
        st[S_ENC + j] = _quantise(src, cfg[H_JOINT + j * J_SIZE + J_QUANTUM])
    n = ring.shape[0]
    if first:
        for i in range(n):
            ring[i, 0] = st[S_ENC]
            ring[i, 1] = st[S_ENC + 1]
        st[S_RING_I] = 0.0
        st[S_ENC_V] = 0.0
        st[S_ENC_V + 1] = 0.0
        return
    i = (int(st[S_RING_I]) + 1) % n
    st[S_RING_I] = i
    ring[i, 0] = st[S_ENC]
    ring[i, 1] = st[S_ENC + 1]
    old = (i + 1) % n
    span = cfg[H_WINDOW] * cfg[H_DRIVE_EVERY] * cfg[H_DT]
    st[S_ENC_V] = (st[S_ENC] - ring[old, 0]) / span
    st[S_ENC_V + 1] = (st[S_ENC + 1] - ring[old, 1]) / span


@numba.njit(cache=True)
def _drive_request(cfg: Array, st: Array) -> None:
    for j in range(2):
        o = H_JOINT + j * J_SIZE
        a = S_ACTIVE
        tau = (
            st[a + 4 + j] * (st[a + j] - st[S_ENC + j])
            + st[a + 6 + j] * (st[a + 2 + j] - st[S_ENC_V + j])
            + st[a + 8 + j]
        )
        lim = _envelope(cfg[o + J_PEAK], cfg[o + J_RATED], cfg[o + J_NOLOAD], tau, st[S_W + j])
        if lim != tau:
            st[S_SAT + j] = 1.0
        st[S_TAU_REQ + j] = lim


@numba.njit(cache=True)
def _reply(cfg: Array, st: Array) -> None:
    actuated = cfg[H_ACTUATED] != 0.0
    quant = cfg[H_QUANTISE] != 0.0
    for j in range(2):
        o = H_JOINT + j * J_SIZE
        if not actuated:
            st[S_Q_REPLY + j] = st[S_Q + j]
            st[S_V_REPLY + j] = st[S_V + j]
        elif quant:
            P, V = cfg[o + J_P], cfg[o + J_V]
            st[S_Q_REPLY + j] = _field(st[S_ENC + j], -P, P, 16)
            st[S_V_REPLY + j] = _field(st[S_ENC_V + j], -V, V, 12)
        else:
            st[S_Q_REPLY + j] = st[S_ENC + j]
            st[S_V_REPLY + j] = st[S_ENC_V + j]


@numba.njit(cache=True)
def enqueue(cfg: Array, st: Array, queue: Array, tau_cmd: Array, command: Array) -> None:
    """Queue the host's command of this tick (``command``: ``p v kp kd τ_ff`` rows (5, 2), used
    in MIT mode; ``tau_cmd`` (2) in torque mode) as it arrives through the MIT fields."""
    nq = queue.shape[0]
    count = int(st[S_QUEUE_N])
    head = int(st[S_QUEUE_HEAD])
    slot = (head + count) % nq
    queue[slot, 0] = st[S_K] + cfg[H_LATENCY]
    drive_loop = cfg[H_DRIVE_LOOP] != 0.0
    actuated = cfg[H_ACTUATED] != 0.0
    quant = cfg[H_QUANTISE] != 0.0
    for j in range(2):
        o = H_JOINT + j * J_SIZE
        P, V, T, KP, KD = cfg[o + J_P], cfg[o + J_V], cfg[o + J_T], cfg[o + J_KP], cfg[o + J_KD]
        for i in range(5):
            if drive_loop:
                x = command[i, j]
            else:
                x = tau_cmd[j] if i == 4 else 0.0
            if i == 0:
                lo, hi, bits = -P, P, 16
            elif i == 1:
                lo, hi, bits = -V, V, 12
            elif i == 2:
                lo, hi, bits = 0.0, KP, 12
            elif i == 3:
                lo, hi, bits = 0.0, KD, 12
            else:
                lo, hi, bits = -T, T, 12
            if not actuated:
                val = x
            elif quant:
                val = _field(x, lo, hi, bits)
            else:
                val = min(hi, max(lo, x))
            queue[slot, 1 + 2 * i + j] = val
    st[S_QUEUE_N] = count + 1


@numba.njit(cache=True)
def _take_arrived(st: Array, queue: Array) -> None:
    nq = queue.shape[0]
    while st[S_QUEUE_N] > 0.0:
        head = int(st[S_QUEUE_HEAD])
        if queue[head, 0] > st[S_K]:
            return
        for i in range(10):
            st[S_ACTIVE + i] = queue[head, 1 + i]
        st[S_QUEUE_HEAD] = (head + 1) % nq
        st[S_QUEUE_N] -= 1.0


# ==================================================================================================
# Steps
# ==================================================================================================
@numba.njit(cache=True)
def _rigid_rotors(cfg: Array, st: Array) -> None:
    for j in range(2):
        if cfg[H_JOINT + j * J_SIZE + J_COMPLIANT] == 0.0:
            st[S_PHI + j] = st[S_Q + j]
            st[S_W + j] = st[S_V + j]
            st[S_WD + j] = st[S_A + j]


@numba.njit(cache=True)
def physics_step(
    p: Array,
    cfg: Array,
    tq: Array,
    tv: Array,
    ta: Array,
    st: Array,
    ring: Array,
    queue: Array,
    work: Array,
) -> None:
    """One physics step (as ``HardwarePlant._physics_step``)."""
    dt = cfg[H_DT]
    _take_arrived(st, queue)
    if int(st[S_K]) % int(cfg[H_DRIVE_EVERY]) == 0:
        _drive_request(cfg, st)
    for j in range(2):  # the current loop: exact over the step for a held request
        o = H_JOINT + j * J_SIZE
        err = st[S_TAU_OUT + j] - st[S_TAU_REQ + j]
        st[S_TAU + j] = st[S_TAU_REQ + j] + cfg[o + J_GAMMA] * err
        st[S_TAU_OUT + j] = st[S_TAU_REQ + j] + (1.0 - cfg[o + J_BETA]) * err
    _accelerations(cfg, st, work)
    v0 = work[112:121]
    a0 = work[121:130]
    # second-order coordinates: (q, v, a) triples at offsets into st
    for i in range(2):
        v0[i], a0[i] = st[S_V + i], st[S_A + i]
        v0[2 + i], a0[2 + i] = st[S_W + i], st[S_WD + i]
    for i in range(5):
        v0[4 + i], a0[4 + i] = st[S_YD + i], st[S_YDD + i]
    for i in range(2):
        st[S_Q + i] += dt * v0[i] + 0.5 * dt * dt * a0[i]
        st[S_PHI + i] += dt * v0[2 + i] + 0.5 * dt * dt * a0[2 + i]
        st[S_V + i] = v0[i] + dt * a0[i]
        st[S_W + i] = v0[2 + i] + dt * a0[2 + i]
    for i in range(5):
        st[S_Y + i] += dt * v0[4 + i] + 0.5 * dt * dt * a0[4 + i]
        st[S_YD + i] = v0[4 + i] + dt * a0[4 + i]
    _rigid_rotors(cfg, st)
    st[S_K] += 1.0
    st[S_T] = st[S_K] * dt
    _evaluate(p, cfg, tq, tv, ta, st, work)
    _accelerations(cfg, st, work)
    for i in range(2):
        st[S_V + i] = v0[i] + 0.5 * dt * (a0[i] + st[S_A + i])
        st[S_W + i] = v0[2 + i] + 0.5 * dt * (a0[2 + i] + st[S_WD + i])
    for i in range(5):
        st[S_YD + i] = v0[4 + i] + 0.5 * dt * (a0[4 + i] + st[S_YDD + i])
    _rigid_rotors(cfg, st)
    _base(cfg, tq, tv, ta, st, True)  # the frame's motion at the corrected rates
    if int(st[S_K]) % int(cfg[H_DRIVE_EVERY]) == 0:  # the drive samples at t_k
        _read_encoder(cfg, st, ring, False)


@numba.njit(cache=True)
def control_period(
    p: Array,
    cfg: Array,
    tq: Array,
    tv: Array,
    ta: Array,
    st: Array,
    ring: Array,
    queue: Array,
    work: Array,
    tau_cmd: Array,
    command: Array,
) -> int:
    """One control period: queue the command, ``nsub`` physics steps, the host's reply.
    Returns −1 (nothing done) when the trajectory is shorter than the period."""
    nsub = int(cfg[H_NSUB])
    if int(st[S_K]) + nsub >= tq.shape[0]:
        return -1
    enqueue(cfg, st, queue, tau_cmd, command)
    st[S_SAT] = 0.0
    st[S_SAT + 1] = 0.0
    for _ in range(nsub):
        physics_step(p, cfg, tq, tv, ta, st, ring, queue, work)
    _reply(cfg, st)
    _user_imu(tq, tv, ta, st)
    return 0


@numba.njit(cache=True)
def reset(
    p: Array,
    cfg: Array,
    tq: Array,
    tv: Array,
    ta: Array,
    st: Array,
    ring: Array,
    queue: Array,
    work: Array,
    k: int,
    q_s: Array,
    v_s: Array,
    y0: Array,
    yd0: Array,
) -> None:
    """As ``HardwarePlant.reset``, from body coordinates ``y0`` and rates ``yd0`` (5) each."""
    for i in range(STATE_SIZE):
        st[i] = 0.0
    for i in range(queue.shape[0]):
        for j in range(queue.shape[1]):
            queue[i, j] = 0.0
    st[S_K] = k
    st[S_T] = k * cfg[H_DT]
    for j in range(2):
        st[S_Q + j] = q_s[j]
        st[S_V + j] = v_s[j]
        st[S_PHI + j] = q_s[j]
        st[S_W + j] = v_s[j]
    for i in range(5):
        st[S_Y + i] = y0[i]
        st[S_YD + i] = yd0[i]
    _read_encoder(cfg, st, ring, True)
    _evaluate(p, cfg, tq, tv, ta, st, work)
    _accelerations(cfg, st, work)
    _base(cfg, tq, tv, ta, st, True)
    _reply(cfg, st)
    _user_imu(tq, tv, ta, st)


@numba.njit(cache=True)
def interaction_force(
    p: Array, cfg: Array, tq: Array, tv: Array, ta: Array, st: Array, out: Array
) -> None:
    """As ``HardwarePlant.interaction_force``: ``F_foot − Σ m_i (a_ci − g)`` of links and frame."""
    _base(cfg, tq, tv, ta, st, True)
    qb = st[S_QB : S_QB + 7]
    vb = st[S_VB : S_VB + 6]
    ab = st[S_AB : S_AB + 6]
    _, _, F0, F1, F2 = rnea(
        p, qb, vb, ab, False, st[S_Q], st[S_Q + 1], st[S_V], st[S_V + 1], st[S_A], st[S_A + 1]
    )
    m_f = cfg[H_FRAME]
    R = _rot(qb)
    if m_f > 0.0:
        gx = p[31] * R[0] + p[32] * R[3] + p[33] * R[6]
        gy = p[31] * R[1] + p[32] * R[4] + p[33] * R[7]
        gz = p[31] * R[2] + p[32] * R[5] + p[33] * R[8]
        wx, wy, wz = vb[3], vb[4], vb[5]
        vx, vy, vz = vb[0], vb[1], vb[2]
        l0 = m_f * (ab[0] - gx + (wy * vz - wz * vy))
        l1 = m_f * (ab[1] - gy + (wz * vx - wx * vz))
        l2 = m_f * (ab[2] - gz + (wx * vy - wy * vx))
        F0 += R[0] * l0 + R[1] * l1 + R[2] * l2
        F1 += R[3] * l0 + R[4] * l1 + R[5] * l2
        F2 += R[6] * l0 + R[7] * l1 + R[8] * l2
    out[0] = st[S_F] - F0
    out[1] = st[S_F + 1] - F1
    out[2] = st[S_F + 2] - F2


# ==================================================================================================
# The plant's compiled backend
# ==================================================================================================
class KernelHardware:
    """The compiled backend of a :class:`~srlvic.sim.hardware.HardwarePlant`: its arrays, and
    views of them bound into the plant's :class:`~srlvic.sim.hardware.HardwareState`."""

    def __init__(self, plant: HardwarePlant, p: Array) -> None:
        self.plant = plant
        self.p = p
        self.cfg = config_vector(plant)
        su = plant.setup
        self.st = np.zeros(STATE_SIZE)
        self.ring = np.zeros((su.window + 1, 2))
        self.queue = np.zeros((su.latency // su.nsub + 3, QUEUE_ROW))
        self.work = np.zeros(130)
        self.tq = np.ascontiguousarray(plant.torso.q_b, dtype=float)
        self.tv = np.ascontiguousarray(plant.torso.v_b, dtype=float)
        self.ta = np.ascontiguousarray(plant.torso.a_b, dtype=float)
        self.tau = np.zeros(2)
        self.command = np.zeros((5, 2))
        self._bind(plant.state)

    @classmethod
    def create(cls, plant: HardwarePlant, required: bool) -> KernelHardware | None:
        """The backend, or ``None`` when the kernels do not cover the model (``required``:
        raise instead)."""
        p = kernel_params(plant.model)
        if p is None:
            if required:
                raise ValueError("backend 'kernel' does not apply to this model (use 'pinocchio')")
            return None
        return cls(plant, p)

    def _bind(self, s: HardwareState) -> None:
        st = self.st
        for name, off, n in (
            ("q_s", S_Q, 2), ("v_s", S_V, 2), ("a_s", S_A, 2), ("phi", S_PHI, 2), ("w", S_W, 2),
            ("w_dot", S_WD, 2), ("y", S_Y, 5), ("y_dot", S_YD, 5), ("y_ddot", S_YDD, 5),
            ("tau", S_TAU, 2), ("tau_out", S_TAU_OUT, 2), ("tau_req", S_TAU_REQ, 2),
            ("f_ground", S_F, 3),
            ("foot", S_FOOT, 3), ("foot_v", S_FOOT_V, 3), ("q_b", S_QB, 7), ("v_b", S_VB, 6),
            ("a_b", S_AB, 6), ("enc", S_ENC, 2), ("enc_v", S_ENC_V, 2), ("q_reply", S_Q_REPLY, 2),
            ("v_reply", S_V_REPLY, 2), ("q_t", S_QT, 7), ("v_t", S_VT, 6), ("a_t", S_AT, 6),
        ):  # fmt: skip
            setattr(s, name, st[off : off + n])
        s.contact.anchor = st[S_CONTACT + 3 : S_CONTACT + 5]

    def _flags(self) -> None:
        s = self.plant.state
        st = self.st
        s.t = float(st[S_T])
        s.k = int(st[S_K])
        c = s.contact
        c.in_contact = bool(st[S_CONTACT])
        c.anchored = bool(st[S_CONTACT + 1])
        c.sliding = bool(st[S_CONTACT + 2])
        s.saturated[0] = st[S_SAT] != 0.0
        s.saturated[1] = st[S_SAT + 1] != 0.0

    def reset(self, q_s: Array, v_s: Array | None, k: int, y0: Array, yd0: Array) -> HardwareState:
        v = np.zeros(2) if v_s is None else np.asarray(v_s, dtype=float)
        reset(
            self.p, self.cfg, self.tq, self.tv, self.ta, self.st, self.ring, self.queue,
            self.work, int(k), np.asarray(q_s, dtype=float), v, y0, yd0,
        )  # fmt: skip
        self._flags()
        return self.plant.state

    def step(self, tau_cmd: Array, command: MotorCommand | None) -> HardwareState:
        t = self.tau
        t[0] = tau_cmd[0]
        t[1] = tau_cmd[1]
        c = self.command
        if command is not None:
            c[0] = command.p
            c[1] = command.v
            c[2] = command.kp
            c[3] = command.kd
            c[4] = command.tau_ff
        elif self.cfg[H_DRIVE_LOOP] != 0.0:
            c[:4] = 0.0
            c[4] = t
        if control_period(
            self.p, self.cfg, self.tq, self.tv, self.ta, self.st, self.ring, self.queue,
            self.work, t, c,
        ):  # fmt: skip
            raise IndexError("the torso trajectory is shorter than the simulated time")
        self._flags()
        return self.plant.state

    def set_ground_height(self, height: float) -> None:
        """The ground at ``height`` [m] from the next physics step on."""
        self.cfg[H_GROUND + 1] = height

    def interaction_force(self, out: Array) -> Array:
        interaction_force(self.p, self.cfg, self.tq, self.tv, self.ta, self.st, out)
        return out


__all__ = [
    "CONFIG_SIZE",
    "STATE_SIZE",
    "KernelHardware",
    "config_vector",
    "control_period",
    "physics_step",
    "reset",
]
