"""The hybrid controller: hip impedance (paper Eq. MB5–MB7, M = M_ss) and knee PID.

Hip (joint 1), force-sensorless impedance law with torso feedback (Eq. MB7):
``τ_1 = [M_ss q̈_d]_1 + B(t)(q̇_d − q̇_s)_1 + K(t)(q_d − q_s)_1 + [C_ss q̇_s + G_s]_1
+ [M_bsᵀ q̈_b + C_sb q̇_b]_1`` with ``B(t) = B_0 + ΔB``, ``K(t) = K_0 + ΔK`` chosen by the phase
(IIC: one fixed level; VIC: SW → low, CM → low, ST → high), smoothed by the sigmoid schedule
(Eq. SFun3–SFun4) and checked by the stability guard (Theorem 1) every tick.
Knee (joint 2): PID position control with optional model feed-forward.

One object, one method: :meth:`HybridController.compute` maps the measurement and the reference to
joint torques (saturated at the motor limits) and records its decisions in ``info``. A controller
given non-finite input commands zero torque and raises the ``fault`` flag in ``info``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pinocchio as pin
from pydantic import Field

from srlvic.control._kernels import all_finite
from srlvic.control.guard import (
    GuardParams,
    project_scalar,
    satisfied_scalar,
    static_check,
)
from srlvic.control.phase import PhaseRuleParams, PhaseSource, RulePhaseSource
from srlvic.control.pid import PID, PIDGains
from srlvic.control.schedule import ScheduleParams, SigmoidSchedule
from srlvic.control.types import Measurement, MotorCommand, Phase, Reference, TickInfo
from srlvic.model import closed_form
from srlvic.model.dynamics import NQ_B, NV_B, SRLModel
from srlvic.parameters import Params

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

_SW = Phase.SW  # enum members looked up once (a class attribute lookup costs a tick ~0.1 µs)

ControllerKind = Literal["iic_low", "iic_high", "vic"]
CONTROLLER_KINDS: tuple[str, ...] = ("iic_low", "iic_high", "vic")


class ImpedanceLevel(Params):
    """One impedance level of the hip."""

    K: float = Field(gt=0.0)
    """Stiffness [N·m/rad]."""
    B: float = Field(gt=0.0)
    """Damping [N·m·s/rad]."""


class ControllerParams(Params):
    """Settings of the hybrid hip-impedance / knee-PID controller."""

    low: ImpedanceLevel = ImpedanceLevel(K=60.0, B=2.0)
    """Low impedance LI (swing and contact moment); chosen by the design study
    (docs/design-study.md)."""
    high: ImpedanceLevel = ImpedanceLevel(K=500.0, B=5.0)
    """High impedance HI (stance): the most the default hardware's drives render in MIT mode
    (K ≤ 500 N·m/rad, B ≤ 5 N·m·s/rad; docs/design-study.md). The ideal profile keeps the first
    release's 700 / 35."""
    knee: PIDGains = Field(default_factory=lambda: PIDGains(kp=50.0, ki=0.0, kd=4.0))
    """Knee PID gains. The default runs without integral action (K_i = 0): an integral winds up
    against the support load in every stance and stiffens the knee until it carries the load
    instead of the hip (docs/design-study.md)."""
    knee_feedforward: Literal["none", "gravity", "model"] = "model"
    """Knee feed-forward: none (pure PID), gravity ``G_s``, or the model row
    ``[M_ss q̈_d + C_ss q̇_s + G_s + torso term]_2``."""
    phase_source: Literal["rule", "network"] = "network"
    """What names the phase for VIC: the RSG-IPGN network (default; the shipped model, trained by
    ``srlvic train`` on this design) or the rule on force and time."""
    network: str | None = None
    """Network model file for ``phase_source = "network"`` (``None``: the bundled default)."""
    network_period: float | None = Field(None, gt=0.0)
    """How often the network classifies [s], a whole number of control periods (``None``: at
    every control tick, the default; 0.01: a 100 Hz classifier, the rate the schedule's
    ``x_unit`` = 10 ms reads; docs/control.md). The label is held in between."""
    torso_feedback: bool = True
    """Include the torso term ``M_bsᵀ q̈_b + C_sb q̇_b`` (switch off for ablation)."""
    schedule: ScheduleParams = Field(default_factory=ScheduleParams)
    guard: GuardParams = Field(default_factory=GuardParams)
    phase_rule: PhaseRuleParams = Field(default_factory=PhaseRuleParams)
    environment_stiffness: float = Field(20_000.0, ge=0.0)
    """Normal contact stiffness the guard assumes for ``K_e`` [N/m]."""
    environment_tangential_stiffness: float = Field(20_000.0, ge=0.0)
    """Tangential (anchored) contact stiffness the guard assumes for ``K_e`` [N/m]."""


def level_policy(kind: str, params: ControllerParams) -> tuple[ImpedanceLevel, ...]:
    """Impedance level for each phase ``(SW, CM, ST)`` of a controller kind."""
    lo, hi = params.low, params.high
    if kind == "iic_low":
        return (lo, lo, lo)
    if kind == "iic_high":
        return (hi, hi, hi)
    if kind == "vic":
        return (lo, lo, hi)
    raise ValueError(f"unknown controller {kind!r} (expected one of {', '.join(CONTROLLER_KINDS)})")


def hip_inertia_range(srl_model: SRLModel, n: int = 64) -> tuple[float, float]:
    """Smallest and largest ``M_ss[0, 0]`` over the knee's range [kg·m²] (it does not depend on
    the hip angle for an upright, resting torso)."""
    data = srl_model.create_data()
    q = pin.neutral(srl_model.model)
    values = []
    for knee in np.linspace(srl_model.q_lower[1], srl_model.q_upper[1], n):
        q[NQ_B + 1] = knee
        values.append(float(pin.crba(srl_model.model, data, q)[NV_B, NV_B]))
    return min(values), max(values)


class HybridController:
    """Hip impedance (IIC or VIC) + knee PID for the two-joint SRL.

    Args:
        srl_model: the controller's model of the SRL (may differ from the plant's, e.g. for
            model-error studies).
        params: controller settings.
        kind: ``"iic_low"``, ``"iic_high"`` or ``"vic"``.
        phase_source: names the phase each tick. ``None``: the rule on force and time
            (:class:`RulePhaseSource`), which IIC uses only to label phases; VIC configured for
            the network (``params.phase_source = "network"``) needs the source passed in
            (:func:`srlvic.learn.make_phase_source`), as the controller layer does not load
            networks.
        dt: control period [s].
    """

    def __init__(
        self,
        srl_model: SRLModel,
        params: ControllerParams | None = None,
        kind: str = "vic",
        phase_source: PhaseSource | None = None,
        dt: float = 1e-3,
        backend: str = "auto",
    ) -> None:
        self.params = params or ControllerParams()
        p = self.params
        self.kind = kind
        self.levels = level_policy(kind, p)
        self.srl = srl_model
        self.dt = float(dt)
        m_min, m_max = hip_inertia_range(srl_model)
        static_check([p.low.B, p.high.B], [p.low.K, p.high.K], m_max, m_min, p.guard.alpha)
        if phase_source is None:
            if kind == "vic" and p.phase_source != "rule":
                raise ValueError(
                    f"controller 'vic' with phase_source={p.phase_source!r} needs its phase source: "
                    "pass phase_source=srlvic.learn.make_phase_source(params, 'vic')"
                )
            phase_source = RulePhaseSource(p.phase_rule)
        self.phase_source: PhaseSource = phase_source
        self.info = TickInfo()
        self.command = MotorCommand()
        """This tick's command in MIT form (the same terms as the torque), for drives that close
        the impedance loop themselves."""
        self._model = srl_model.model
        self._data = srl_model.create_data()
        self._q = np.zeros(self._model.nq)
        self._v = np.zeros(self._model.nv)
        self._a = np.zeros(self._model.nv)
        self._foot_id = srl_model.foot_frame_id
        self._lim = srl_model.torque_limits.copy()
        self._lim0, self._lim1 = float(self._lim[0]), float(self._lim[1])
        self._tau = np.zeros(2)
        self._pid = PID(p.knee, self.dt, float(self._lim[1]))
        self._schedule = SigmoidSchedule(p.schedule, 2)
        self._alpha = p.guard.alpha
        self._guard_mode = p.guard.mode
        self._kn = p.environment_stiffness
        self._kt = p.environment_tangential_stiffness if p.guard.tangential else 0.0
        self._torso = p.torso_feedback
        self._ff = p.knee_feedforward
        # compiled closed-form dynamics when they apply to the model (checked against Pinocchio)
        self._kp = closed_form.kernel_params(srl_model) if backend != "pinocchio" else None
        self.backend = "kernel" if self._kp is not None else "pinocchio"
        self._kM = np.zeros((2, 2))
        self._kh = np.zeros(2)
        self._kfoot = np.zeros(3)
        self._kfoot_v = np.zeros(3)
        self._kJ = np.zeros((3, 2))
        self._krows = closed_form.srl_rows
        self._krest = closed_form.bias_rest
        self.reset()

    def reset(self) -> None:
        """Start of a run: swing, at the level of swing, integrators and counters cleared."""
        self.phase_source.reset()
        self._pid.reset()
        lvl = self.levels[Phase.SW]
        self._K = lvl.K
        self._B = lvl.B
        self._phase = Phase.SW
        self._t_last = -math.inf
        self._schedule.reset([lvl.K, lvl.B], 0.0)
        info = self.info
        info.phase = Phase.SW
        info.K = info.K_candidate = lvl.K
        info.B = info.B_candidate = lvl.B
        info.guard_ok = True
        info.rejections = 0
        info.fault = False
        info.fault_count = 0
        info.K_e = 0.0
        info.saturated[:] = False
        self._tau[:] = 0.0

    def _pinocchio_rows(
        self, meas: Measurement, need_jacobian: bool
    ) -> tuple[float, float, float, float, float, float, float, float]:
        """``M_ss`` entries, the bias and the hip column of ``J_s`` from Pinocchio (any model)."""
        model, data, q, v, a = self._model, self._data, self._q, self._v, self._a
        q[:NQ_B] = meas.q_b
        q[NQ_B:] = meas.q_s
        v[:NV_B] = meas.v_b
        v[NV_B:] = meas.v_s
        M = pin.crba(model, data, q)
        m00, m01, m11 = float(M[6, 6]), float(M[6, 7]), float(M[7, 7])
        if self._torso:
            a[:NV_B] = meas.a_b
            a[NV_B:] = 0.0
            h = pin.rnea(model, data, q, v, a)
        else:  # ablation: the SRL's own bias on a torso at rest in its measured pose
            a[:] = 0.0
            v[:NV_B] = 0.0
            h = pin.rnea(model, data, q, v, a)
            v[:NV_B] = meas.v_b
        jx = jy = jz = 0.0
        if need_jacobian:
            J = pin.computeFrameJacobian(model, data, q, self._foot_id, LWA)
            jx, jy, jz = float(J[0, 6]), float(J[1, 6]), float(J[2, 6])
        return m00, m01, m11, float(h[6]), float(h[7]), jx, jy, jz

    def compute(self, meas: Measurement, ref: Reference) -> np.ndarray:
        """Joint torques ``[τ_hip, τ_knee]`` [N·m] for this tick (a buffer owned by the controller)."""
        info = self.info
        tau = self._tau
        q_s, v_s, q_b, v_b, a_b = meas.q_s, meas.v_s, meas.q_b, meas.v_b, meas.a_b
        qd, vd, ad = ref.q_d, ref.v_d, ref.a_d
        t = meas.t
        if not all_finite(q_s, v_s, q_b, v_b, a_b, qd, vd, ad, meas.f_foot, t):
            tau[0] = tau[1] = 0.0
            cmd = self.command
            cmd.kp[:] = 0.0
            cmd.kd[:] = 0.0
            cmd.tau_ff[:] = 0.0
            info.fault = True
            info.fault_count += 1
            info.saturated[:] = False
            return tau
        info.fault = False
        dt = self.dt

        # phase → level → schedule (candidate)
        phase = self.phase_source.update(meas, ref, dt)
        sched = self._schedule
        if phase != self._phase:
            lvl = self.levels[phase]
            sched.retarget([self._K, self._B], [lvl.K, lvl.B], t)
            self._phase = phase
        s = sched.fraction(t)
        start, target = sched.start, sched.target
        K_c = start[0] + s * (target[0] - start[0])
        B_c = start[1] + s * (target[1] - start[1])

        # dynamics of the controller's model at the measured state
        kp = self._kp
        if kp is not None:
            kM, kh, kJ = self._kM, self._kh, self._kJ
            self._krows(kp, q_b, v_b, a_b, q_s, v_s, kM, kh, self._kfoot, self._kfoot_v, kJ)
            if not self._torso:
                self._krest(kp, q_b, q_s, v_s, kh)
            m00, m01, m11 = kM.item(0), kM.item(1), kM.item(3)
            h0, h1 = kh.tolist()
            jx, jy, jz = kJ.item(0), kJ.item(2), kJ.item(4)  # hip column of the (3, 2) Jacobian
        else:
            m00, m01, m11, h0, h1, jx, jy, jz = self._pinocchio_rows(meas, phase != _SW)

        # environment stiffness at the hip: [J_sᵀ K_c J_s]_11 in contact, 0 in swing
        if phase != _SW:
            K_e = self._kn * jz * jz + self._kt * (jx * jx + jy * jy)
        else:
            K_e = 0.0

        # stability guard (Theorem 1)
        K_p, B_p = self._K, self._B
        mode = self._guard_mode
        alpha = self._alpha
        ok = mode == "off" or satisfied_scalar(
            B_c, K_c, m00, K_e, (B_c - B_p) / dt, (K_c - K_p) / dt, alpha
        )
        if ok:
            K, B = K_c, B_c
        else:
            info.rejections += 1
            K, B = K_p, B_p
            if mode == "project":
                lam = project_scalar(B_p, K_p, B_c, K_c, m00, K_e, dt, alpha)
                if lam > 0.0:
                    K = K_p + lam * (K_c - K_p)
                    B = B_p + lam * (B_c - B_p)
        self._K, self._B = K, B

        # hip: impedance law (Eq. MB7 with M = M_ss)
        qs0, qs1 = q_s.tolist()
        vs0, vs1 = v_s.tolist()
        qd0, qd1 = qd.tolist()
        vd0, vd1 = vd.tolist()
        ad0, ad1 = ad.tolist()
        e0 = qd0 - qs0
        ed0 = vd0 - vs0
        tau0 = m00 * ad0 + m01 * ad1 + B * ed0 + K * e0 + h0

        # knee: PID (+ feed-forward)
        e1 = qd1 - qs1
        ed1 = vd1 - vs1
        ff_kind = self._ff
        if ff_kind == "model":
            ff = m01 * ad0 + m11 * ad1 + h1
        elif ff_kind == "gravity":
            q = self._q
            q[:NQ_B] = q_b
            q[NQ_B:] = q_s
            ff = float(pin.computeGeneralizedGravity(self._model, self._data, q)[7])
        else:
            ff = 0.0
        pid = self._pid
        tau1 = pid.update(e1, ed1, ff)

        lim0, lim1 = self._lim0, self._lim1
        sat = info.saturated
        sat[0] = abs(tau0) > lim0
        sat[1] = abs(tau1) > lim1
        tau[0] = min(lim0, max(-lim0, tau0))
        tau[1] = min(lim1, max(-lim1, tau1))

        cmd = self.command
        cmd.p[0] = qd0
        cmd.p[1] = qd1
        cmd.v[0] = vd0
        cmd.v[1] = vd1
        cmd.kp[0] = K
        cmd.kd[0] = B
        cmd.tau_ff[0] = m00 * ad0 + m01 * ad1 + h0
        cmd.kp[1] = pid.gains.kp
        cmd.kd[1] = pid.gains.kd
        cmd.tau_ff[1] = ff + pid.gains.ki * pid.integral

        info.phase = phase
        info.K = K
        info.B = B
        info.K_candidate = K_c
        info.B_candidate = B_c
        info.guard_ok = ok
        info.K_e = K_e
        return tau


__all__ = [
    "CONTROLLER_KINDS",
    "ControllerParams",
    "HybridController",
    "ImpedanceLevel",
    "hip_inertia_range",
    "level_policy",
]
