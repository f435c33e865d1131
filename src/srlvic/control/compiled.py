"""The hybrid controller's tick compiled (numba), for closed loops that run without Python.

:class:`srlvic.control.hybrid.HybridController` is the reference and the runtime's API; this module
computes the same tick on three float64 vectors, so that a compiled loop (:mod:`srlvic.sim.compiled`)
can call it every control period:

- ``cfg`` (:data:`CFG_SIZE`, ``C_*`` indices): the controller's constant numbers — period, torque
  limits, the impedance level of each phase, the knee PID, the sigmoid schedule, the stability
  guard, the environment stiffness, the torso term and knee feed-forward switches, the phase source
  (rule thresholds, or network, or a constant phase);
- ``st`` (:data:`STATE_SIZE`, ``S_*`` indices): what the controller carries from tick to tick —
  the impedance in use, the schedule, the PID, the rule's contact state, the counters, the MIT
  command (rows ``p, v, kp, kd, τ_ff`` of two joints, row-major at :data:`S_CMD`), and the last
  tick's decisions (what :class:`~srlvic.control.types.TickInfo` holds);
- ``p``: the closed-form dynamics parameters of the controller's model
  (:func:`srlvic.model.closed_form.kernel_params`).

A tick runs in two calls, as :meth:`HybridController.compute` does in one: :func:`measurement_ok`
(a non-finite input: :func:`fault`, zero torque) and, with the phase named by the phase source,
:func:`control_law`. The stability guard and the sigmoid are the very functions the Python
controller calls (:mod:`srlvic.control.guard`, :mod:`srlvic.control.schedule`, compiled with
``register_jitable``); the arithmetic is written in the same order as the reference, so that the
two agree to rounding (bit for bit in practice; tests/sim/test_compiled_loop.py checks 1e-9).

With :data:`C_EXTERNAL` set, the impedance candidate is not the schedule's but ``(K, B)`` at
:data:`S_EXT_K`, :data:`S_EXT_B` (a learned policy's action, :mod:`srlvic.envs`); it goes through
the stability guard all the same.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np
import numpy.typing as npt

from srlvic.control._kernels import all_finite
from srlvic.control.guard import project_scalar, satisfied_scalar
from srlvic.control.phase import ConstantPhase, RulePhaseSource
from srlvic.control.schedule import sigmoid
from srlvic.model.closed_form import foot_kinematics, mass_matrix, rnea

if TYPE_CHECKING:
    from srlvic.control.hybrid import HybridController

Array = npt.NDArray[np.float64]

# -- configuration vector -----------------------------------------------------------------------------
C_DT, C_LIM0, C_LIM1 = 0, 1, 2
C_LEVELS = 3
"""(6) ``K, B`` of the level of SW, CM, ST."""
C_KP, C_KI, C_KD, C_BETA, C_IMAX = 9, 10, 11, 12, 13
C_SA, C_SB, C_UNIT = 14, 15, 16
C_ALPHA, C_MODE = 17, 18
"""Guard mode: 0 skip, 1 project, 2 off."""
C_KN, C_KT = 19, 20
C_TORSO, C_FF = 21, 22
"""Knee feed-forward: 0 none, 1 gravity, 2 model."""
C_PHASE, C_CONST = 23, 24
"""Phase source: 0 rule, 1 network, 2 constant (:data:`C_CONST`)."""
C_RULE = 25
"""(6) rule thresholds ``contact_on, contact_off, stance_force, cm_min, cm_max, swing_delay``."""
C_EXTERNAL = 31
"""1: the impedance candidate is given in the state (:data:`S_EXT_K`, :data:`S_EXT_B`)."""
CFG_SIZE = 32

PHASE_RULE, PHASE_NETWORK, PHASE_CONSTANT = 0, 1, 2
GUARD_MODES = {"skip": 0, "project": 1, "off": 2}
FEEDFORWARD = {"none": 0, "gravity": 1, "model": 2}

# -- state vector -----------------------------------------------------------------------------------
S_K, S_B, S_PHASE = 0, 1, 2
S_START, S_TARGET, S_TSWITCH = 3, 5, 7  # (2) (2) K, B of the schedule
S_INTEGRAL, S_RATE_F, S_PRIMED = 8, 9, 10
S_REJECTIONS, S_FAULTS = 11, 12
S_IN_CONTACT, S_T_CONTACT, S_RULE_PHASE = 13, 14, 15
S_CMD = 16
"""(10) the MIT command, rows ``p, v, kp, kd, τ_ff`` × ``(hip, knee)``."""
S_TAU = 26  # (2) the torque of the last tick (saturated)
S_I_PHASE, S_I_K, S_I_B, S_I_KC, S_I_BC, S_I_KE = 28, 29, 30, 31, 32, 33
S_I_OK, S_I_SAT, S_I_FAULT = 34, 35, 37  # S_I_SAT: (2)
S_EXT_K, S_EXT_B = 38, 39
S_T_LOW = 40
"""The rule's time with the force below ``contact_off`` while in contact [s]."""
STATE_SIZE = 41


def supported(controller: HybridController) -> str | None:
    """``None`` when :func:`pack` covers ``controller``, else why not (one line)."""
    if controller._kp is None:
        return (
            "the controller's model is not the topology the closed-form kernels cover "
            "(a user URDF?): its dynamics run on Pinocchio"
        )
    src = controller.phase_source
    name = type(src).__name__
    if type(src) in (RulePhaseSource, ConstantPhase) or name == "NetworkPhaseSource":
        return None
    return f"phase source {name} runs in Python only (compiled: the rule, the network, a constant)"


def pack(controller: HybridController) -> tuple[Array, Array, Array]:
    """``(p, cfg, st)`` of ``controller``: its model's parameters, its configuration and a state
    as after :meth:`HybridController.reset`. The phase source's kind and rule thresholds are in
    ``cfg``; a network's arrays come from the network itself.

    Raises:
        ValueError: the controller is not covered (:func:`supported` says why).
    """
    why = supported(controller)
    if why is not None:
        raise ValueError(why)
    c = controller
    cfg = np.zeros(CFG_SIZE)
    cfg[C_DT] = c.dt
    cfg[C_LIM0] = c._lim0
    cfg[C_LIM1] = c._lim1
    for i, lvl in enumerate(c.levels):
        cfg[C_LEVELS + 2 * i] = lvl.K
        cfg[C_LEVELS + 2 * i + 1] = lvl.B
    pid = c._pid
    cfg[C_KP], cfg[C_KI], cfg[C_KD] = pid._kp, pid._ki, pid._kd
    cfg[C_BETA], cfg[C_IMAX] = pid._beta, pid._imax
    sch = c._schedule
    cfg[C_SA], cfg[C_SB], cfg[C_UNIT] = sch._a, sch._b, sch._unit
    cfg[C_ALPHA] = c._alpha
    cfg[C_MODE] = GUARD_MODES[c._guard_mode]
    cfg[C_KN], cfg[C_KT] = c._kn, c._kt
    cfg[C_TORSO] = 1.0 if c._torso else 0.0
    cfg[C_FF] = FEEDFORWARD[c._ff]
    src = c.phase_source
    if isinstance(src, RulePhaseSource):
        cfg[C_PHASE] = PHASE_RULE
        r = src.params
        cfg[C_RULE : C_RULE + 6] = (
            r.contact_on, r.contact_off, r.stance_force, r.cm_min, r.cm_max, r.swing_delay
        )  # fmt: skip
    elif isinstance(src, ConstantPhase):
        cfg[C_PHASE] = PHASE_CONSTANT
        cfg[C_CONST] = int(src.phase)
    else:
        cfg[C_PHASE] = PHASE_NETWORK
    st = np.zeros(STATE_SIZE)
    reset(cfg, st)
    return np.array(c._kp, dtype=float), cfg, st


def reset(cfg: Array, st: Array) -> None:
    """:meth:`HybridController.reset` on the state: swing, at the level of swing, the schedule
    holding it from t = 0, integrators, counters and the command cleared. Plain NumPy: it runs
    once per run, from :func:`pack` (compiled, it cost every process a 0.4 s compile)."""
    st[:STATE_SIZE] = 0.0
    K, B = cfg[C_LEVELS], cfg[C_LEVELS + 1]
    st[S_K], st[S_B] = K, B
    st[S_START], st[S_START + 1] = K, B
    st[S_TARGET], st[S_TARGET + 1] = K, B
    st[S_I_K], st[S_I_KC] = K, K
    st[S_I_B], st[S_I_BC] = B, B
    st[S_I_OK] = 1.0


@numba.njit(cache=False, inline="always")
def measurement_ok(meas: Array, q_d: Array, v_d: Array, a_d: Array) -> bool:
    """Every input of the tick is finite (``meas``: ``t, q_s(2), v_s(2), q_b(7), v_b(6), a_b(6),
    f_foot``), as :func:`srlvic.control._kernels.all_finite` in the reference."""
    return all_finite(
        meas[1:3], meas[3:5], meas[5:12], meas[12:18], meas[18:24], q_d, v_d, a_d, meas[24],
        meas[0],
    )  # fmt: skip


@numba.njit(cache=False, inline="always")
def fault(st: Array) -> None:
    """A tick with non-finite input: zero torque and command gains, fault counted; the other
    decisions of the last tick are kept (as the reference's ``TickInfo``)."""
    st[S_TAU] = 0.0
    st[S_TAU + 1] = 0.0
    for i in range(4, 10):  # kp, kd, τ_ff rows
        st[S_CMD + i] = 0.0
    st[S_I_FAULT] = 1.0
    st[S_FAULTS] += 1.0
    st[S_I_SAT] = 0.0
    st[S_I_SAT + 1] = 0.0


@numba.njit(cache=False, inline="always")
def rule_phase(cfg: Array, st: Array, f: float, dt: float) -> int:
    """:meth:`RulePhaseSource.label` on the state: the phase from the foot force ``f`` [N]."""
    if st[S_IN_CONTACT] != 0.0:
        if f < cfg[C_RULE + 1]:
            st[S_T_LOW] += dt
            if st[S_T_LOW] >= cfg[C_RULE + 5]:
                st[S_IN_CONTACT] = 0.0
        else:
            st[S_T_LOW] = 0.0
    elif f > cfg[C_RULE]:
        st[S_IN_CONTACT] = 1.0
        st[S_T_CONTACT] = 0.0
        st[S_T_LOW] = 0.0
        st[S_RULE_PHASE] = 1.0
    if st[S_IN_CONTACT] == 0.0:
        st[S_RULE_PHASE] = 0.0
        return 0
    st[S_T_CONTACT] += dt
    if st[S_RULE_PHASE] == 1.0:
        tc = st[S_T_CONTACT]
        if tc >= cfg[C_RULE + 4] or (tc >= cfg[C_RULE + 3] and f >= cfg[C_RULE + 2]):
            st[S_RULE_PHASE] = 2.0
    return int(st[S_RULE_PHASE])


@numba.njit(cache=False, inline="always")
def _pid(cfg: Array, st: Array, e: float, e_rate: float, feedforward: float) -> float:
    """:meth:`srlvic.control.pid.PID.update` on the state."""
    if st[S_PRIMED] == 0.0:
        st[S_RATE_F] = e_rate
        st[S_PRIMED] = 1.0
    beta = cfg[C_BETA]
    rate_f = beta * st[S_RATE_F] + (1.0 - beta) * e_rate
    st[S_RATE_F] = rate_f
    u_no_i = cfg[C_KP] * e + cfg[C_KD] * rate_f + feedforward
    trial = st[S_INTEGRAL] + e * cfg[C_DT]
    ki = cfg[C_KI]
    u_trial = u_no_i + ki * trial
    lim = cfg[C_LIM1]
    winding = (u_trial > lim and e > 0.0) or (u_trial < -lim and e < 0.0)
    if not winding:
        imax = cfg[C_IMAX]
        st[S_INTEGRAL] = min(imax, max(-imax, trial))
    return u_no_i + ki * st[S_INTEGRAL]


@numba.njit(cache=False, inline="always")
def _candidate(cfg: Array, st: Array, phase: int, t: float) -> tuple[float, float]:
    """Phase → level → sigmoid schedule: the impedance candidate ``(K, B)`` at time ``t``."""
    if phase != int(st[S_PHASE]):
        st[S_START] = st[S_K]
        st[S_START + 1] = st[S_B]
        st[S_TARGET] = cfg[C_LEVELS + 2 * phase]
        st[S_TARGET + 1] = cfg[C_LEVELS + 2 * phase + 1]
        st[S_TSWITCH] = t
        st[S_PHASE] = phase
    s = sigmoid((t - st[S_TSWITCH]) / cfg[C_UNIT], cfg[C_SA], cfg[C_SB])
    K_c = st[S_START] + s * (st[S_TARGET] - st[S_START])
    B_c = st[S_START + 1] + s * (st[S_TARGET + 1] - st[S_START + 1])
    if cfg[C_EXTERNAL] != 0.0:
        K_c = st[S_EXT_K]
        B_c = st[S_EXT_B]
    return K_c, B_c


@numba.njit(cache=False, inline="always")
def _guard(
    cfg: Array, st: Array, K_c: float, B_c: float, m00: float, K_e: float
) -> tuple[float, float, bool]:
    """The stability guard on the candidate: the impedance to use and whether it passed."""
    K_p, B_p = st[S_K], st[S_B]
    mode = int(cfg[C_MODE])
    dt = cfg[C_DT]
    alpha = cfg[C_ALPHA]
    ok = mode == 2 or satisfied_scalar(
        B_c, K_c, m00, K_e, (B_c - B_p) / dt, (K_c - K_p) / dt, alpha
    )
    if ok:
        return K_c, B_c, True
    st[S_REJECTIONS] += 1.0
    K, B = K_p, B_p
    if mode == 1:
        lam = project_scalar(B_p, K_p, B_c, K_c, m00, K_e, dt, alpha)
        if lam > 0.0:
            K = K_p + lam * (K_c - K_p)
            B = B_p + lam * (B_c - B_p)
    return K, B, False


@numba.njit(cache=False, inline="always")
def control_law(
    p: Array, cfg: Array, st: Array, phase: int, meas: Array, q_d: Array, v_d: Array, a_d: Array
) -> None:
    """The tick after the phase is named (:meth:`HybridController.compute` from the schedule on):
    candidate, dynamics of the controller's model, guard, hip impedance law, knee PID, saturation,
    the MIT command; the torque at :data:`S_TAU`, the decisions at ``S_I_*``."""
    t = meas[0]
    q_b, v_b, a_b = meas[5:12], meas[12:18], meas[18:24]
    qs0, qs1, vs0, vs1 = meas[1], meas[2], meas[3], meas[4]
    st[S_I_FAULT] = 0.0
    K_c, B_c = _candidate(cfg, st, phase, t)
    m00, m01, m11 = mass_matrix(p, qs1)
    if cfg[C_TORSO] != 0.0:
        h0, h1, _, _, _ = rnea(p, q_b, v_b, a_b, False, qs0, qs1, vs0, vs1, 0.0, 0.0)
    else:
        # the SRL's own bias on a torso at rest (closed_form.bias_rest)
        h0, h1, _, _, _ = rnea(p, q_b, q_b, q_b, True, qs0, qs1, vs0, vs1, 0.0, 0.0)
    if phase != 0:
        f = foot_kinematics(p, q_b, v_b, qs0, qs1, vs0, vs1)
        jx, jy, jz = f[6], f[8], f[10]
        K_e = cfg[C_KN] * jz * jz + cfg[C_KT] * (jx * jx + jy * jy)
    else:
        K_e = 0.0
    K, B, ok = _guard(cfg, st, K_c, B_c, m00, K_e)
    st[S_K] = K
    st[S_B] = B
    qd0, qd1, vd0, vd1, ad0, ad1 = q_d[0], q_d[1], v_d[0], v_d[1], a_d[0], a_d[1]
    e0 = qd0 - qs0
    ed0 = vd0 - vs0
    tau0 = m00 * ad0 + m01 * ad1 + B * ed0 + K * e0 + h0
    e1 = qd1 - qs1
    ed1 = vd1 - vs1
    ff_kind = int(cfg[C_FF])
    if ff_kind == 2:
        ff = m01 * ad0 + m11 * ad1 + h1
    elif ff_kind == 1:
        _, ff, _, _, _ = rnea(p, q_b, q_b, q_b, True, qs0, qs1, 0.0, 0.0, 0.0, 0.0)
    else:
        ff = 0.0
    tau1 = _pid(cfg, st, e1, ed1, ff)
    lim0, lim1 = cfg[C_LIM0], cfg[C_LIM1]
    st[S_I_SAT] = 1.0 if abs(tau0) > lim0 else 0.0
    st[S_I_SAT + 1] = 1.0 if abs(tau1) > lim1 else 0.0
    st[S_TAU] = min(lim0, max(-lim0, tau0))
    st[S_TAU + 1] = min(lim1, max(-lim1, tau1))
    c = S_CMD
    st[c], st[c + 1] = qd0, qd1
    st[c + 2], st[c + 3] = vd0, vd1
    st[c + 4], st[c + 5] = K, cfg[C_KP]
    st[c + 6], st[c + 7] = B, cfg[C_KD]
    st[c + 8] = m00 * ad0 + m01 * ad1 + h0
    st[c + 9] = ff + cfg[C_KI] * st[S_INTEGRAL]
    st[S_I_PHASE] = phase
    st[S_I_K] = K
    st[S_I_B] = B
    st[S_I_KC] = K_c
    st[S_I_BC] = B_c
    st[S_I_OK] = 1.0 if ok else 0.0
    st[S_I_KE] = K_e


__all__ = [
    "CFG_SIZE",
    "PHASE_CONSTANT",
    "PHASE_NETWORK",
    "PHASE_RULE",
    "STATE_SIZE",
    "control_law",
    "fault",
    "measurement_ok",
    "pack",
    "reset",
    "rule_phase",
    "supported",
]
