"""Compiled (numba) plant step: ground contact, joint stops and the integrator on the state vector.

The Python plant (:class:`srlvic.sim.plant.Plant`) is the reference; :func:`plant_steps` performs
one control period of ``Plant.step`` on a float64 state vector with the closed-form dynamics of
:mod:`srlvic.model.closed_form`, so that the plant's inner loop runs without Python glue.

Plant state array (see :data:`STATE_SIZE` and the ``ST_*`` indices): one float64 vector holds
what :class:`srlvic.sim.plant.PlantState` holds (flags as 0.0/1.0) plus the cached dynamics of the
last evaluation, so that :func:`plant_steps` can continue from one call to the next.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)
from srlvic.model.closed_form import foot_kinematics, mass_matrix, rnea

Array = npt.NDArray[np.float64]

# -- plant configuration vector (from srlvic.sim.plant.plant_config) -------------------------------------------------
C_DT = 0
C_NSUB = 1
C_TAU_LIM = 2  # (2)
C_LO = 4  # (2)
C_HI = 6  # (2)
C_DAMP = 8
C_K_STOP = 9
C_C_STOP = 10
C_FOOT_R = 11
C_G_HEIGHT = 12
C_HC = 13  # 1.0: Hunt–Crossley, 0.0: linear
C_K = 14
C_C = 15
C_D = 16
C_MU = 17
C_KT = 18
C_CT = 19
C_BELT = 20
CONFIG_SIZE = 21

# -- plant state vector ---------------------------------------------------------------------------
ST_T = 0
ST_K = 1
ST_Q = 2  # (2)
ST_V = 4  # (2)
ST_A = 6  # (2)
ST_TAU = 8  # (2)
ST_F = 10  # (3) ground force
ST_FOOT = 13  # (3)
ST_FOOT_V = 16  # (3)
ST_IN_CONTACT = 19
ST_ANCHORED = 20
ST_SLIDING = 21
ST_ANCHOR = 22  # (2)
ST_SAT = 24  # (2)
ST_CACHE = 26  # (5): m00 m01 m11 g0 g1
STATE_SIZE = 31


def new_state() -> Array:
    """A zeroed plant state vector (:data:`STATE_SIZE`)."""
    return np.zeros(STATE_SIZE)


def reset_state(st: Array, k: int, dt: float, q_s: Array, v_s: Array | None) -> None:
    """``Plant.reset`` on the state vector (contact cleared, accelerations and torques zero) up to
    the final evaluation: call :func:`plant_evaluate` next."""
    st[:] = 0.0
    st[ST_K] = int(k)
    st[ST_T] = int(k) * dt
    st[ST_Q : ST_Q + 2] = q_s
    st[ST_V : ST_V + 2] = 0.0 if v_s is None else v_s


# ==================================================================================================
# Plant
# ==================================================================================================
@numba.njit(cache=True, inline="always")
def _stop(qi: float, vi: float, lo: float, hi: float, k: float, c: float) -> float:
    if qi > hi:
        return -k * (qi - hi) - c * vi
    if qi < lo:
        return -k * (qi - lo) - c * vi
    return 0.0


@numba.njit(cache=True, inline="always")
def ground_force(
    gp: Array, t: float, px: float, py: float, pz: float, vx: float, vy: float, vz: float, cs: Array
) -> tuple[float, float, float]:
    """:meth:`srlvic.sim.contact.Ground.force` on a foot at ``p`` moving at ``v`` (world) at time
    ``t``: returns the force (world); updates the contact state ``cs`` = ``(in_contact, anchored,
    sliding, anchor_x, anchor_y)``. ``gp`` = ``(foot radius, height, Hunt–Crossley 1/0, k, c, d,
    μ, k_t, c_t, belt speed)``."""
    delta = gp[1] - (pz - gp[0])
    if delta <= 0.0:
        if cs[0] != 0.0 or cs[1] != 0.0:
            cs[0] = 0.0
            cs[1] = 0.0
            cs[2] = 0.0
        return 0.0, 0.0, 0.0
    ddelta = -vz
    k = gp[3]
    if gp[2] != 0.0:
        fn = k * delta * (1.0 + gp[5] * ddelta)
    else:
        fn = k * delta + gp[4] * ddelta
    if fn < 0.0:
        fn = 0.0
    cs[0] = 1.0
    belt = gp[9]
    ux = px + belt * t
    uy = py
    if cs[1] == 0.0:
        cs[1] = 1.0
        cs[3] = ux
        cs[4] = uy
    dx = ux - cs[3]
    dy = uy - cs[4]
    wx = vx + belt
    wy = vy
    kt, ct = gp[7], gp[8]
    fx = -kt * dx - ct * wx
    fy = -kt * dy - ct * wy
    ft = math.hypot(fx, fy)
    limit = gp[6] * fn
    if ft > limit:
        scale = limit / ft if ft > 0.0 else 0.0
        fx *= scale
        fy *= scale
        cs[3] = ux + fx / kt
        cs[4] = uy + fy / kt
        cs[2] = 1.0
    else:
        cs[2] = 0.0
    return fx, fy, fn


@numba.njit(cache=True, inline="always")
def _ground(cfg: Array, st: Array) -> None:
    """:func:`ground_force` on the state's foot; the force into ``st``."""
    fx, fy, fz = ground_force(
        cfg[C_FOOT_R : C_BELT + 1], st[ST_T], st[ST_FOOT], st[ST_FOOT + 1], st[ST_FOOT + 2],
        st[ST_FOOT_V], st[ST_FOOT_V + 1], st[ST_FOOT_V + 2], st[ST_IN_CONTACT : ST_ANCHOR + 2],
    )  # fmt: skip
    st[ST_F] = fx
    st[ST_F + 1] = fy
    st[ST_F + 2] = fz


@numba.njit(cache=True, inline="always")
def _evaluate(p: Array, cfg: Array, q_b: Array, v_b: Array, a_b: Array, st: Array) -> None:
    """``Plant._evaluate`` at the state's torso sample: foot kinematics, ground force, and the
    cached inertia and generalised force without the motor torque."""
    k = int(st[ST_K])
    qb, vb, ab = q_b[k], v_b[k], a_b[k]
    q0, q1 = st[ST_Q], st[ST_Q + 1]
    v0, v1 = st[ST_V], st[ST_V + 1]
    m00, m01, m11 = mass_matrix(p, q1)
    h0, h1, _, _, _ = rnea(p, qb, vb, ab, False, q0, q1, v0, v1, 0.0, 0.0)
    f = foot_kinematics(p, qb, vb, q0, q1, v0, v1)
    for i in range(3):
        st[ST_FOOT + i] = f[i]
        st[ST_FOOT_V + i] = f[3 + i]
    _ground(cfg, st)
    fx, fy, fz = st[ST_F], st[ST_F + 1], st[ST_F + 2]
    b, ks, cs = cfg[C_DAMP], cfg[C_K_STOP], cfg[C_C_STOP]
    g0 = -h0 - b * v0 + _stop(q0, v0, cfg[C_LO], cfg[C_HI], ks, cs)
    g1 = -h1 - b * v1 + _stop(q1, v1, cfg[C_LO + 1], cfg[C_HI + 1], ks, cs)
    g0 += f[6] * fx + f[8] * fy + f[10] * fz
    g1 += f[7] * fx + f[9] * fy + f[11] * fz
    st[ST_CACHE] = m00
    st[ST_CACHE + 1] = m01
    st[ST_CACHE + 2] = m11
    st[ST_CACHE + 3] = g0
    st[ST_CACHE + 4] = g1


@numba.njit(cache=True, inline="always")
def _accel(st: Array) -> None:
    """``Plant._accel``: joint accelerations from the cached dynamics and the held torque."""
    m00, m01, m11 = st[ST_CACHE], st[ST_CACHE + 1], st[ST_CACHE + 2]
    r0 = st[ST_TAU] + st[ST_CACHE + 3]
    r1 = st[ST_TAU + 1] + st[ST_CACHE + 4]
    det = m00 * m11 - m01 * m01
    st[ST_A] = (m11 * r0 - m01 * r1) / det
    st[ST_A + 1] = (m00 * r1 - m01 * r0) / det


@numba.njit(cache=True)
def plant_evaluate(p: Array, cfg: Array, q_b: Array, v_b: Array, a_b: Array, st: Array) -> None:
    """Evaluate the dynamics at the state's sample ``k`` and set the accelerations (the end of
    ``Plant.reset``: set ``t, k, q, v``, zero ``a, tau``, clear the contact, then call this)."""
    _evaluate(p, cfg, q_b, v_b, a_b, st)
    _accel(st)


@numba.njit(cache=True)
def plant_steps(
    p: Array, cfg: Array, q_b: Array, v_b: Array, a_b: Array, tau_cmd: Array, st: Array
) -> int:
    """One control period of ``Plant.step``: saturate and hold ``tau_cmd``, then ``nsub`` physics
    steps (velocity Verlet with a velocity predictor), updating ``st`` in place.

    Args:
        p: :func:`kernel_params` vector.
        cfg: :func:`srlvic.sim.plant.plant_config` vector.
        q_b, v_b, a_b: the torso trajectory (N, 7), (N, 6), (N, 6).
        tau_cmd: commanded joint torques (2) [N·m].
        st: plant state vector (:data:`STATE_SIZE`), updated in place.

    Returns:
        0, or −1 (nothing done) when the trajectory is shorter than the period.
    """
    nsub = int(cfg[C_NSUB])
    k = int(st[ST_K])
    if k + nsub >= q_b.shape[0]:
        return -1
    for i in range(2):
        x = tau_cmd[i]
        lim = cfg[C_TAU_LIM + i]
        if x > lim:
            x = lim
            st[ST_SAT + i] = 1.0
        elif x < -lim:
            x = -lim
            st[ST_SAT + i] = 1.0
        else:
            st[ST_SAT + i] = 0.0
        st[ST_TAU + i] = x
    _accel(st)
    dt = cfg[C_DT]
    for _ in range(nsub):
        a0, a1 = st[ST_A], st[ST_A + 1]
        v0, v1 = st[ST_V], st[ST_V + 1]
        st[ST_Q] += dt * v0 + 0.5 * dt * dt * a0
        st[ST_Q + 1] += dt * v1 + 0.5 * dt * dt * a1
        st[ST_V] = v0 + dt * a0
        st[ST_V + 1] = v1 + dt * a1
        k += 1
        st[ST_K] = k
        st[ST_T] = k * dt
        _evaluate(p, cfg, q_b, v_b, a_b, st)
        _accel(st)
        st[ST_V] = v0 + 0.5 * dt * (a0 + st[ST_A])
        st[ST_V + 1] = v1 + 0.5 * dt * (a1 + st[ST_A + 1])
    return 0


__all__ = [
    "CONFIG_SIZE",
    "STATE_SIZE",
    "ground_force",
    "new_state",
    "plant_evaluate",
    "plant_steps",
    "reset_state",
]
