"""The SRL on real hardware: actuators, drives, sensing as drives do it, and a moving human.

:class:`HardwarePlant` simulates what :class:`srlvic.model.hardware.HardwareParams` describes; with
every part ideal it is not used (the ``ideal`` profile runs :class:`srlvic.sim.plant.Plant`).
Two backends compute the same steps: ``pinocchio`` (this module, Pinocchio calls from Python, the
reference) and ``kernel`` (:mod:`srlvic.sim.hardware_kernel`, compiled, checked against it to
1e-9). The equations, with the sources of every default, are in ``docs/model.md``.

**Degrees of freedom.** The SRL's joints ``q`` (hip, knee); per compliant actuator its rotor angle
``φ = θ_m/N`` (output side); and the *body* coordinates ``y`` about the recorded (intended) torso
motion: the user's vertical deviation ``z_h`` [m, world z] and pitch ``θ_h`` [rad] (with a
:class:`HumanParams`), and the strap's deflection ``s = (s_x, s_z, s_θ)`` in the torso frame
(with a :class:`StrapParams`). The frame (the SRL's base) deviates from the intended torso pose by
``d = T₀ y`` (torso-frame x, z and pitch; ``T₀`` maps ``z_h`` through world z expressed in the
torso frame, and ``θ_h``, ``s`` one to one): its pose is the intended one moved by ``d``, its axes
the torso's turned by the pitch deviation ``θ = d_θ``. In those axes its velocity is
``R_y(θ)ᵀ (v_i + ḋ)`` and its acceleration ``R_y(θ)ᵀ (a_i + d̈) + θ̇ (dR_y(θ)ᵀ/dθ) ḋ`` (``T = ∂v/∂ẏ``
is ``T₀`` with the translation turned by ``R_y(θ)ᵀ``); products of deviations or their rates with
the torso's rates are neglected, so that with the torso at rest the kinematics are exact.

**Equations.** With ``M`` and ``h`` the whole-body inertia and bias of the free-flyer model (the
frame as its base body) restricted to the planar base rows ``B = (v_x, v_z, ω_y)`` and the joints
``S``, at the intended base acceleration:

``[Tᵀ M_BB T + D,  Tᵀ M_BS; M_SB T,  M_SS] [ÿ; q̈] = [Tᵀ (J_Bᵀ F − h_B) + Q_y;  τ_j + J_Sᵀ F + τ_stop − b q̇ − h_S]``

``D = diag(m_h, I_h)`` on the user's coordinates (0 on the strap's); ``Q_y`` the user's
spring–dampers (``−k z_h − c ż_h``, ``−k_θ θ_h − c_θ θ̇_h``) and the strap's
(``W_pre − K s − C ṡ``, with ``W_pre`` the pre-tension carrying frame and SRL: their weight along
world z). The joint torque ``τ_j`` is the motor's (rigid transmission: ``τ_m − τ_f(q̇)``, the
rotor's inertia on ``M_SS``) or the transmission's (compliant: ``τ_t = k·dz(φ − q) + c (φ̇ − q̇)``
outside the backlash dead band ``dz``, never pulling the teeth apart; without backlash a linear
spring–damper ``k (φ − q) + c (φ̇ − q̇)``), and each compliant rotor
obeys ``N² J_r φ̈ = τ_m − τ_t − τ_f(φ̇)``, with ``τ_f(ω) = τ_c tanh(ω/ω_ε) + b ω``.

**Drive.** At every drive instant ``t_k`` (``k`` a multiple of the drive period) the drive reads
its encoder (quantised rotor angle ``φ`` or link angle ``q``), estimates the velocity by a moving
difference, and requests ``τ_req = kp (p − θ̂) + kd (v − θ̂̇) + τ_ff`` from the command in use
(torque mode: ``kp = kd = 0``, ``τ_ff = τ``), clipped at the peak torque and a linear derating
between the rated and the no-load speed (ideal actuators: at the SRL model's torque limits). The
current loop is a first-order lag ``T_c τ̇ = τ_req − τ`` solved exactly over each physics step
(the request is held): its state ``τ_out`` follows ``e^(−dt/T_c)``, and the torque acting through
the step is the lag's exact mean over it (so that the impulse, hence the rotor's speed, is
exact). A host command takes ``command_latency`` to arrive. The host reads the drive's latest
sample (at the end of the control period when the drive period divides it) through the MIT reply
fields.

**Integration.** Velocity Verlet with a velocity predictor over all second-order coordinates (as
:class:`srlvic.sim.plant.Plant`), the drive's request and the current loop's mean torque held
through each step.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from srlvic.control.types import MotorCommand
from srlvic.model.dynamics import NV_B, SRLModel
from srlvic.model.hardware import (
    ActuatorParams,
    HardwareParams,
    drive_period_steps,
    field_value,
)
from srlvic.sim.contact import ContactState, Ground, GroundParams
from srlvic.sim.plant import PlantParams, joint_stop
from srlvic.sim.torso import TorsoTrajectory

Array = npt.NDArray[np.float64]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

Y_ZH, Y_TH, Y_SX, Y_SZ, Y_ST = range(5)
"""Body coordinates: user vertical, user pitch, strap x, strap z, strap pitch."""
BASE_ROWS = (0, 2, 4)
"""Planar rows of the free-flyer base velocity (local v_x, v_z, ω_y)."""
POS_BITS, VEL_BITS, KP_BITS, KD_BITS, TAU_BITS = 16, 12, 12, 12, 12
"""Widths of the MIT-mode CAN fields."""


@dataclass(frozen=True)
class HardwareSetup:
    """The numbers a hardware plant steps with, derived once from the parameters.

    Attributes are plain floats and tuples (SI, output side), shared by both backends.
    """

    dt: float
    """Physics step [s]."""
    nsub: int
    """Physics steps per control period [-]."""
    drive_every: int
    """Physics steps per drive period [-]."""
    window: int
    """Drive periods in the velocity estimate's moving difference [-]."""
    latency: int
    """Physics steps from a host command to its use [-]."""
    drive_loop: bool
    """The drive closes the command's ``kp, kd`` (MIT mode); else torque mode."""
    quantise: bool
    """Commands and replies go through the MIT fields."""
    actuated: bool
    """Actuator models present (else ideal torque sources on rigid joints)."""
    compliant: tuple[bool, bool]
    """Per joint: the transmission is a spring (the rotor is a coordinate)."""
    rotor_side: bool
    """The drive's encoder is on the rotor (else on the link)."""
    arm: tuple[float, float]
    """Rotor inertia ``N² J_r`` [kg·m²]."""
    quantum: tuple[float, float]
    """Encoder quantum at the output [rad] (0: none)."""
    k_t: tuple[float, float]
    """Transmission stiffness [N·m/rad] (0 when rigid)."""
    c_t: tuple[float, float]
    """Transmission damping [N·m·s/rad]."""
    half_gap: tuple[float, float]
    """Half the backlash [rad]."""
    tau_c: tuple[float, float]
    """Coulomb friction [N·m]."""
    b_v: tuple[float, float]
    """Viscous friction [N·m·s/rad]."""
    w_eps: tuple[float, float]
    """Coulomb regularisation speed [rad/s]."""
    beta: tuple[float, float]
    """Current-loop update fraction per physics step ``1 − e^(−dt/T_c)`` (1: ideal) [-]."""
    gamma: tuple[float, float]
    """Weight of the lag's error in its mean over a physics step ``(1 − e^(−dt/T_c)) T_c/dt``
    (0: ideal) [-]."""
    peak: tuple[float, float]
    """Peak torque [N·m]."""
    rated: tuple[float, float]
    """Rated speed [rad/s]."""
    no_load: tuple[float, float]
    """No-load speed [rad/s]."""
    mit: tuple[tuple[float, float, float, float, float], ...]
    """Per joint MIT ranges ``(P, V, T, Kp_max, Kd_max)``."""
    dofs: tuple[int, ...]
    """Active body coordinates (``Y_*``), in order."""
    human: tuple[float, float, float, float, float, float]
    """``(m_h, k_h, c_h, I_h, k_θ, c_θ)`` (zeros without a user model)."""
    strap: tuple[float, float, float, float]
    """``(K, C, K_θ, C_θ)`` of the strap (zeros without)."""
    frame: tuple[float, float]
    """Frame mass [kg] and pitch inertia [kg·m²] (zeros without a strap)."""

    @classmethod
    def build(
        cls, hw: HardwareParams, plant: PlantParams, torque_limits: tuple[float, float]
    ) -> HardwareSetup:
        """The setup of ``hw`` at the physics step of ``plant``; ``torque_limits`` [N·m] clip
        the torque of ideal actuators (the SRL model's motor limits, as :class:`Plant` does)."""
        dt = plant.dt_physics
        d = hw.drive
        acts = hw.actuators()
        actuated = acts is not None
        drive_every = drive_period_steps(d.rate, dt) if actuated else 1
        a: tuple[ActuatorParams, ActuatorParams] = acts or (ActuatorParams(), ActuatorParams())

        def pair(f: object) -> tuple[float, float]:
            return (float(f(a[0])), float(f(a[1])))  # type: ignore[operator]

        def lag(x: ActuatorParams) -> tuple[float, float]:
            return _current_lag(x, dt) if actuated else (1.0, 0.0)

        compliant = (
            (a[0].transmission_stiffness is not None, a[1].transmission_stiffness is not None)
            if actuated
            else (False, False)
        )
        dofs, human, strap, frame = _body_coordinates(hw)
        return cls(
            dt=dt,
            nsub=plant.substeps,
            drive_every=drive_every,
            window=max(1, round(d.velocity_window * d.rate)),
            latency=round(d.command_latency / dt),
            drive_loop=actuated and d.loop == "drive",
            quantise=actuated and d.reply_quantisation,
            actuated=actuated,
            compliant=compliant,
            rotor_side=hw.encoder_side == "rotor",
            arm=pair(lambda x: x.reflected_inertia) if actuated else (0.0, 0.0),
            quantum=pair(
                lambda x: (
                    x.encoder_quantum
                    if hw.encoder_side == "rotor"
                    else (2.0 * math.pi / (1 << x.encoder_bits) if x.encoder_bits else 0.0)
                )
            )
            if actuated
            else (0.0, 0.0),
            k_t=pair(lambda x: x.transmission_stiffness or 0.0),
            c_t=pair(lambda x: x.transmission_damping),
            half_gap=pair(lambda x: 0.5 * x.backlash),
            tau_c=pair(lambda x: x.coulomb_friction) if actuated else (0.0, 0.0),
            b_v=pair(lambda x: x.viscous_friction) if actuated else (0.0, 0.0),
            w_eps=pair(lambda x: x.friction_velocity),
            beta=pair(lambda x: lag(x)[0]),
            gamma=pair(lambda x: lag(x)[1]),
            peak=pair(lambda x: x.peak_torque) if actuated else torque_limits,
            rated=pair(lambda x: x.rated_speed) if actuated else (math.inf, math.inf),
            no_load=pair(lambda x: x.no_load_speed) if actuated else (math.inf, math.inf),
            mit=tuple(
                (
                    x.mit_position_range,
                    x.mit_velocity_range,
                    x.mit_torque_range,
                    x.mit_kp_max,
                    x.mit_kd_max,
                )
                for x in a
            ),
            dofs=dofs,
            human=human,
            strap=strap,
            frame=frame,
        )


def _current_lag(x: ActuatorParams, dt: float) -> tuple[float, float]:
    """(β, γ) of the current loop, a first-order lag of bandwidth ``x.current_bandwidth`` [Hz]
    sampled at ``dt`` [s] (exact step response); without a bandwidth β = 1, γ = 0 (no lag)."""
    if x.current_bandwidth is None:
        return 1.0, 0.0
    r = dt * 2.0 * math.pi * x.current_bandwidth  # dt / T_c
    beta = -math.expm1(-r)
    return beta, beta / r


def _body_coordinates(
    hw: HardwareParams,
) -> tuple[
    tuple[int, ...],
    tuple[float, float, float, float, float, float],
    tuple[float, float, float, float],
    tuple[float, float],
]:
    """The moving body's coordinates (the user's vertical and pitch, then the strap's three) and
    their constants: the human (mass [kg], stiffness [N/m], damping [N·s/m], pitch inertia
    [kg·m²], pitch stiffness [N·m/rad], pitch damping [N·m·s/rad]), the strap (stiffness [N/m],
    damping [N·s/m], pitch stiffness [N·m/rad], pitch damping [N·m·s/rad]) and the frame (mass
    [kg], inertia [kg·m²]); zeros for a part that is absent."""
    dofs: list[int] = []
    human = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    strap = (0.0, 0.0, 0.0, 0.0)
    frame = (0.0, 0.0)
    if hw.human is not None:
        u = hw.human
        dofs += [Y_ZH, Y_TH]
        human = (
            u.mass,
            u.stiffness,
            u.damping,
            u.pitch_inertia,
            u.pitch_stiffness,
            u.pitch_damping,
        )
    if hw.strap is not None:
        st = hw.strap
        dofs += [Y_SX, Y_SZ, Y_ST]
        strap = (st.stiffness, st.damping, st.pitch_stiffness, st.pitch_damping)
        frame = (st.frame_mass, st.frame_inertia)
    return tuple(dofs), human, strap, frame


def plant_model(srl_model: SRLModel, setup: HardwareSetup) -> SRLModel:
    """The plant's copy of the model: the frame as the base body (massless without a strap) and the
    rotor inertia of rigid transmissions as joint armature (compliant rotors are coordinates;
    without actuator models the SRL model's own armature stays)."""
    m = copy.copy(srl_model)
    model = pin.Model(srl_model.model)
    m_f, i_f = setup.frame
    model.inertias[1] = pin.Inertia(m_f, np.zeros(3), np.eye(3) * i_f)
    if setup.actuated:
        arm = np.array(model.armature, dtype=float)
        for j, idx in enumerate((NV_B, NV_B + 1)):
            arm[idx] = 0.0 if setup.compliant[j] else setup.arm[j]
        model.armature = arm
    m.model = model
    return m


def coulomb(tau_c: float, b_v: float, w_eps: float, w: float) -> float:
    """Friction torque opposing speed ``w`` [rad/s]: ``τ_c tanh(w/ω_ε) + b w`` [N·m]."""
    return tau_c * math.tanh(w / w_eps) + b_v * w


def transmission(k: float, c: float, half: float, delta: float, rate: float) -> float:
    """Torque through a gearbox with backlash: spring ``k`` and damper ``c`` outside the dead
    band ``±half`` of the twist ``delta`` [rad] (rate ``rate`` [rad/s]); across a gap the teeth
    push, never pull. Without a gap (``half = 0``) the mesh is a linear spring–damper."""
    if half <= 0.0:
        return k * delta + c * rate
    if delta > half:
        return max(0.0, k * (delta - half) + c * rate)
    if delta < -half:
        return min(0.0, k * (delta + half) + c * rate)
    return 0.0


def envelope(peak: float, rated: float, no_load: float, tau: float, w: float) -> float:
    """``tau`` [N·m] clipped at the peak torque, and while motoring (``tau·w > 0``) at the linear
    derating from ``rated`` to ``no_load`` speed [rad/s]."""
    limit = peak
    aw = abs(w)
    if tau * w > 0.0 and aw > rated:
        limit = peak * max(0.0, (no_load - aw) / (no_load - rated))
    return min(limit, max(-limit, tau))


def _ry_t(c: float, s: float, x: Array) -> Array:
    """``R_y(θ)ᵀ x`` for ``c = cos θ``, ``s = sin θ``: a vector (3,) of the torso's axes in those
    of a frame pitched by ``θ`` about y."""
    return np.array([c * x[0] - s * x[2], x[1], s * x[0] + c * x[2]])


def quantise(x: float, quantum: float) -> float:
    """``x`` rounded to a multiple of ``quantum`` (0: unchanged)."""
    if quantum <= 0.0:
        return x
    return float(np.rint(x / quantum)) * quantum


def moved_body(
    qi: Array, vi: Array, ai: Array, R: Array, d: Array, dd: Array, ddd: Array
) -> tuple[Array, Array, Array, Array]:
    """A body moved from the intended torso sample ``(qi, vi, ai)`` (rotation ``R``) by the
    deviation ``d`` (torso-frame x, z, pitch) with rates ``dd`` and accelerations ``ddd``: its
    pose (7), its velocity (6) and acceleration (6) in its own axes — the torso's turned by the
    pitch deviation — and that acceleration without ``ddd`` (the bias)."""
    c, sn = math.cos(d[2]), math.sin(d[2])
    pos = qi[:3] + R @ np.array([d[0], 0.0, d[1]])
    quat = pin.Quaternion(qi[6], qi[3], qi[4], qi[5]) * pin.Quaternion(
        math.cos(0.5 * d[2]), 0.0, math.sin(0.5 * d[2]), 0.0
    )
    q = np.array([*pos, quat.x, quat.y, quat.z, quat.w])
    # the intended motion plus the deviation's, and the turning of the deviation's velocity,
    # d/dt(R_yᵀ) ḋ
    u = np.array([vi[0] + dd[0], vi[1], vi[2] + dd[1]])
    v = np.concatenate([_ry_t(c, sn, u), _ry_t(c, sn, vi[3:])])
    v[4] += dd[2]
    a_bias = np.concatenate([_ry_t(c, sn, ai[:3]), _ry_t(c, sn, ai[3:])])
    a_bias[0] += dd[2] * (-sn * dd[0] - c * dd[1])
    a_bias[2] += dd[2] * (c * dd[0] - sn * dd[1])
    a = a_bias.copy()
    a[:3] += _ry_t(c, sn, np.array([ddd[0], 0.0, ddd[1]]))
    a[4] += ddd[2]
    return q, v, a_bias, a


@dataclass
class HardwareState:
    """Working state of the hardware plant (SI, output side, world axes for forces)."""

    t: float = 0.0
    """Time [s]."""
    k: int = 0
    """Physics step index into the torso trajectory."""
    q_s: Array = field(default_factory=lambda: np.zeros(2))
    """Joint (link) angles [rad]."""
    v_s: Array = field(default_factory=lambda: np.zeros(2))
    """Joint rates [rad/s]."""
    a_s: Array = field(default_factory=lambda: np.zeros(2))
    """Joint accelerations of the last step [rad/s²]."""
    phi: Array = field(default_factory=lambda: np.zeros(2))
    """Rotor angles at the output ``θ_m/N`` (follow ``q_s`` when rigid) [rad]."""
    w: Array = field(default_factory=lambda: np.zeros(2))
    """Rotor rates at the output [rad/s]."""
    w_dot: Array = field(default_factory=lambda: np.zeros(2))
    """Rotor accelerations [rad/s²]."""
    y: Array = field(default_factory=lambda: np.zeros(5))
    """Body coordinates ``(z_h, θ_h, s_x, s_z, s_θ)`` [m, rad] (inactive ones stay 0)."""
    y_dot: Array = field(default_factory=lambda: np.zeros(5))
    """Their rates."""
    y_ddot: Array = field(default_factory=lambda: np.zeros(5))
    """Their accelerations."""
    tau: Array = field(default_factory=lambda: np.zeros(2))
    """Motor torque delivered by the current loop over the last physics step (its mean) [N·m]
    (what ``PlantState.tau`` is)."""
    tau_out: Array = field(default_factory=lambda: np.zeros(2))
    """Output of the current loop at the end of the last physics step (the lag's state) [N·m]."""
    tau_req: Array = field(default_factory=lambda: np.zeros(2))
    """Torque the drive asks of its current loop [N·m]."""
    f_ground: Array = field(default_factory=lambda: np.zeros(3))
    """Ground force on the foot, world [N]."""
    foot: Array = field(default_factory=lambda: np.zeros(3))
    """Foot sphere centre, world [m]."""
    foot_v: Array = field(default_factory=lambda: np.zeros(3))
    """Its velocity, world [m/s]."""
    contact: ContactState = field(default_factory=ContactState)
    """Contact state."""
    saturated: Array = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """The drive clipped its request on the last control period."""
    q_b: Array = field(default_factory=lambda: np.array([0, 0, 0, 0, 0, 0, 1.0]))
    """Frame (SRL base) pose: position [m], quaternion (x, y, z, w)."""
    v_b: Array = field(default_factory=lambda: np.zeros(6))
    """Frame spatial velocity, local [m/s, rad/s] (what the frame's IMU senses)."""
    a_b: Array = field(default_factory=lambda: np.zeros(6))
    """Frame spatial acceleration, local [m/s², rad/s²], with the last accelerations solved
    (what the frame's IMU senses)."""
    enc: Array = field(default_factory=lambda: np.zeros(2))
    """The drive's last encoder reading at the output [rad]."""
    enc_v: Array = field(default_factory=lambda: np.zeros(2))
    """The drive's velocity estimate [rad/s]."""
    q_reply: Array = field(default_factory=lambda: np.zeros(2))
    """Joint angles the host reads [rad]."""
    v_reply: Array = field(default_factory=lambda: np.zeros(2))
    """Joint rates the host reads [rad/s]."""
    q_t: Array = field(default_factory=lambda: np.array([0, 0, 0, 0, 0, 0, 1.0]))
    """The user's trunk, where the torso IMU sits: the recording moved by the user's own deviation
    (not the strap's): position [m], quaternion (x, y, z, w)."""
    v_t: Array = field(default_factory=lambda: np.zeros(6))
    """Its spatial velocity, local [m/s, rad/s]."""
    a_t: Array = field(default_factory=lambda: np.zeros(6))
    """Its spatial acceleration, local [m/s², rad/s²]."""


class HardwarePlant:
    """The SRL with actuators, drives, sensing and a moving user (see the module docstring).

    Args:
        srl_model: the true SRL.
        torso: the intended torso trajectory (the recording), on the physics grid.
        hardware: what the hardware is.
        ground, params: as for :class:`srlvic.sim.plant.Plant`.
        backend: ``pinocchio`` (this reference), ``kernel`` (compiled) or ``auto`` (the kernel
            when it applies to the model).
    """

    def __init__(
        self,
        srl_model: SRLModel,
        torso: TorsoTrajectory,
        hardware: HardwareParams,
        ground: GroundParams | None = None,
        params: PlantParams | None = None,
        backend: Literal["auto", "pinocchio", "kernel"] = "auto",
    ) -> None:
        self.params = params or PlantParams()
        if abs(torso.dt - self.params.dt_physics) > 1e-12:
            raise ValueError(
                f"torso trajectory step {torso.dt} s differs from dt_physics {self.params.dt_physics} s"
            )
        self.hardware = hardware
        lim = srl_model.torque_limits
        self.setup = HardwareSetup.build(hardware, self.params, (float(lim[0]), float(lim[1])))
        self.srl = srl_model
        self.model = plant_model(srl_model, self.setup)
        self.torso = torso
        self.ground_params = ground or GroundParams()
        self.ground = Ground(self.ground_params, srl_model.foot_radius)
        self.state = HardwareState()
        self._data = self.model.create_data()
        self._foot_id = srl_model.foot_frame_id
        self._lo = srl_model.q_lower.copy()
        self._hi = srl_model.q_upper.copy()
        self._b = srl_model.joint_damping
        self._k_stop = self.params.joint_stop_stiffness
        self._c_stop = self.params.joint_stop_damping
        self._m_total = srl_model.total_mass + self.setup.frame[0]
        self._g = float(np.linalg.norm(srl_model.gravity))
        self._tau_lim = srl_model.torque_limits.copy()
        # pending commands: (arrival physics step, p, v, kp, kd, tau_ff)
        self._queue: list[tuple[int, Array]] = []
        self._active = np.zeros((5, 2))
        self._ring = np.zeros((self.setup.window + 1, 2))
        self._ring_i = 0
        self._cache: tuple[Array, Array, Array] | None = None
        self._kernel = None
        if backend != "pinocchio":
            from srlvic.sim import hardware_kernel

            self._kernel = hardware_kernel.KernelHardware.create(self, required=backend == "kernel")
        self.backend = "kernel" if self._kernel is not None else "pinocchio"

    # -- public interface (as Plant) ----------------------------------------------------------------
    @property
    def steps_available(self) -> int:
        """Control periods the torso trajectory still covers."""
        return (self.torso.n - 1 - self.state.k) // self.setup.nsub

    def reset(
        self,
        q_s: Array,
        v_s: Array | None = None,
        k: int = 0,
        y: Array | None = None,
        y_dot: Array | None = None,
    ) -> HardwareState:
        """Start at torso sample ``k`` with joint angles ``q_s`` [rad] and rates ``v_s`` [rad/s];
        the rotors with their links, the drive's command zero.

        ``y``, ``y_dot``: body coordinates ``(z_h, θ_h, s_x, s_z, s_θ)`` [m, rad] and their rates
        to start from (inactive ones are ignored); default: the user at rest under the weight of
        frame and SRL, the strap at its pre-tension."""
        y0, yd0 = self._initial_body(y, y_dot)
        if self._kernel is not None:
            return self._kernel.reset(q_s, v_s, k, y0, yd0)
        s = self.state
        s.k = int(k)
        s.t = s.k * self.setup.dt
        s.q_s[:] = q_s
        s.v_s[:] = 0.0 if v_s is None else v_s
        s.phi[:] = s.q_s
        s.w[:] = s.v_s
        s.y[:] = y0
        s.y_dot[:] = yd0
        s.tau[:] = 0.0
        s.tau_out[:] = 0.0
        s.tau_req[:] = 0.0
        s.contact.reset()
        s.saturated[:] = False
        self._queue.clear()
        self._active[:] = 0.0
        self._read_encoder(first=True)
        self._evaluate()
        self._accelerations()
        self._full_state(with_acceleration=True)
        self._reply()
        return s

    def _initial_body(self, y: Array | None, y_dot: Array | None) -> tuple[Array, Array]:
        """Body coordinates and rates to start from: the given ones on the active coordinates,
        else the rest state (the user's static deflection ``−W/k_h``, the strap undeflected)."""
        y0 = np.zeros(5)
        yd0 = np.zeros(5)
        active = list(self.setup.dofs)
        if y is not None:
            y0[active] = np.asarray(y, dtype=float)[active]
        elif Y_ZH in active:
            y0[Y_ZH] = -self._m_total * self._g / self.setup.human[1]
        if y_dot is not None:
            yd0[active] = np.asarray(y_dot, dtype=float)[active]
        return y0, yd0

    def step(self, tau_cmd: Array, command: MotorCommand | None = None) -> HardwareState:
        """Advance one control period: the host sends ``command`` (MIT mode) or ``tau_cmd``
        [N·m] (torque mode; also the fallback when no command is given)."""
        if self._kernel is not None:
            return self._kernel.step(tau_cmd, command)
        s = self.state
        su = self.setup
        if s.k + su.nsub >= self.torso.n:
            raise IndexError("the torso trajectory is shorter than the simulated time")
        self._queue.append((s.k + su.latency, self._packed(tau_cmd, command)))
        s.saturated[:] = False
        for _ in range(su.nsub):
            self._physics_step()
        self._reply()
        return s

    def set_ground_height(self, height: float) -> None:
        """Move the ground to ``height`` [m] (world z) from the next physics step on (a hole or
        a kerb of a fault study)."""
        self.ground.set_height(height)
        if self._kernel is not None:
            self._kernel.set_ground_height(height)

    def interaction_force(self, out: Array) -> Array:
        """Force the SRL (with its frame) applies to the user, world axes, into ``out`` (3,) [N]
        (z > 0 supports the user): minus the strap's force on the frame (the mount force when the
        frame is rigid on the torso)."""
        if self._kernel is not None:
            return self._kernel.interaction_force(out)
        s = self.state
        q, v, a = self._full_state(with_acceleration=True)
        tau = pin.rnea(self.model.model, self._data, q, v, a)
        J = pin.computeFrameJacobian(self.model.model, self._data, q, self._foot_id, LWA)
        w_base = np.asarray(tau[:NV_B]) - J[:3, :NV_B].T @ s.f_ground
        R = pin.Quaternion(s.q_b[6], *s.q_b[3:6]).toRotationMatrix()
        out[:] = -(R @ w_base[:3])
        return out

    # -- the host command ---------------------------------------------------------------------------
    def _packed(self, tau_cmd: Array, command: MotorCommand | None) -> Array:
        """The command as it arrives at the drives: rows ``p, v, kp, kd, τ_ff`` (clipped to and,
        with quantisation, through the MIT fields)."""
        su = self.setup
        c = np.zeros((5, 2))
        for j in range(2):
            P, V, T, KP, KD = su.mit[j]
            if su.drive_loop and command is not None:
                vals = (
                    command.p[j], command.v[j], command.kp[j], command.kd[j], command.tau_ff[j]
                )  # fmt: skip
            else:
                vals = (0.0, 0.0, 0.0, 0.0, float(tau_cmd[j]))
            ranges = (
                (-P, P, POS_BITS),
                (-V, V, VEL_BITS),
                (0.0, KP, KP_BITS),
                (0.0, KD, KD_BITS),
                (-T, T, TAU_BITS),
            )
            for i, (x, (lo, hi, bits)) in enumerate(zip(vals, ranges, strict=True)):
                if not su.actuated:
                    c[i, j] = x
                elif su.quantise:
                    c[i, j] = field_value(float(x), lo, hi, bits)
                else:
                    c[i, j] = min(hi, max(lo, float(x)))
        return c

    # -- one physics step ---------------------------------------------------------------------------
    def _physics_step(self) -> None:
        s = self.state
        su = self.setup
        dt = su.dt
        while self._queue and self._queue[0][0] <= s.k:
            self._active[:] = self._queue.pop(0)[1]
        if s.k % su.drive_every == 0:
            self._drive_request()
        for j in range(2):  # the current loop: exact over the step for a held request
            err = s.tau_out[j] - s.tau_req[j]
            s.tau[j] = s.tau_req[j] + su.gamma[j] * err  # its mean over the step
            s.tau_out[j] = s.tau_req[j] + (1.0 - su.beta[j]) * err
        self._accelerations()
        x0 = (s.q_s.copy(), s.phi.copy(), s.y.copy())
        v0 = (s.v_s.copy(), s.w.copy(), s.y_dot.copy())
        a0 = (s.a_s.copy(), s.w_dot.copy(), s.y_ddot.copy())
        for x, v, a in zip((s.q_s, s.phi, s.y), v0, a0, strict=True):
            x += dt * v + 0.5 * dt * dt * a
        for v, vv, a in zip((s.v_s, s.w, s.y_dot), v0, a0, strict=True):
            v[:] = vv + dt * a
        self._rigid_rotors()
        s.k += 1
        s.t = s.k * dt
        self._evaluate()
        self._accelerations()
        for v, vv, a, an in zip(
            (s.v_s, s.w, s.y_dot), v0, a0, (s.a_s, s.w_dot, s.y_ddot), strict=True
        ):
            v[:] = vv + 0.5 * dt * (a + an)
        self._rigid_rotors()
        del x0
        self._full_state(with_acceleration=True)  # the frame's motion at the corrected rates
        if s.k % su.drive_every == 0:  # the drive samples at t_k (what the host then reads)
            self._read_encoder(first=False)

    def _rigid_rotors(self) -> None:
        s = self.state
        for j in range(2):
            if not self.setup.compliant[j]:
                s.phi[j] = s.q_s[j]
                s.w[j] = s.v_s[j]
                s.w_dot[j] = s.a_s[j]

    def _read_encoder(self, first: bool) -> None:
        """The drive samples its encoder and updates its moving-difference velocity."""
        s = self.state
        su = self.setup
        src = s.phi if su.rotor_side else s.q_s
        for j in range(2):
            s.enc[j] = quantise(float(src[j]), su.quantum[j])
        n = su.window + 1
        if first:
            self._ring[:] = s.enc
            self._ring_i = 0
            s.enc_v[:] = 0.0
            return
        self._ring_i = (self._ring_i + 1) % n
        self._ring[self._ring_i] = s.enc
        oldest = self._ring[(self._ring_i + 1) % n]
        span = su.window * su.drive_every * su.dt
        s.enc_v[:] = (s.enc - oldest) / span

    def _drive_request(self) -> None:
        s = self.state
        su = self.setup
        c = self._active
        for j in range(2):
            tau = c[2, j] * (c[0, j] - s.enc[j]) + c[3, j] * (c[1, j] - s.enc_v[j]) + c[4, j]
            w = float(s.w[j])
            lim = envelope(su.peak[j], su.rated[j], su.no_load[j], tau, w)
            if lim != tau:
                s.saturated[j] = True
            s.tau_req[j] = lim

    def _reply(self) -> None:
        """Position and velocity as the host reads them (through the MIT reply fields)."""
        s = self.state
        su = self.setup
        for j in range(2):
            if not su.actuated:
                s.q_reply[j] = s.q_s[j]
                s.v_reply[j] = s.v_s[j]
                continue
            P, V = su.mit[j][0], su.mit[j][1]
            if su.quantise:
                s.q_reply[j] = field_value(float(s.enc[j]), -P, P, POS_BITS)
                s.v_reply[j] = field_value(float(s.enc_v[j]), -V, V, VEL_BITS)
            else:
                s.q_reply[j] = s.enc[j]
                s.v_reply[j] = s.enc_v[j]
        self._user_trunk()

    # -- dynamics -----------------------------------------------------------------------------------
    def _T0(self, R: Array) -> Array:
        """Map of the active body coordinates to the frame deviation ``d`` (torso-frame x, z and
        pitch)."""
        cols = []
        for dof in self.setup.dofs:
            col = np.zeros(3)
            if dof == Y_ZH:
                col[0], col[1] = R[2, 0], R[2, 2]  # world z in the torso frame
            elif dof == Y_TH:
                col[2] = 1.0
            else:
                col[dof - Y_SX] = 1.0
            cols.append(col)
        return np.column_stack(cols) if cols else np.zeros((3, 0))

    def _T(self, R: Array, theta: float) -> Array:
        """Map of the body coordinates' rates to the frame's velocity in its own axes (x, z,
        pitch): the translation rotated by the frame's pitch deviation ``theta`` [rad]."""
        T = self._T0(R)
        c, sn = math.cos(theta), math.sin(theta)
        x, z = T[0].copy(), T[1].copy()
        T[0] = c * x - sn * z
        T[1] = sn * x + c * z
        return T

    def _full_state(self, with_acceleration: bool = False) -> tuple[Array, Array, Array]:
        """Free-flyer ``q, v`` of the frame + SRL (and ``a`` at the last accelerations) at the
        current step; also stores the frame's pose, velocity and acceleration in the state."""
        s = self.state
        k = min(s.k, self.torso.n - 1)
        qi, vi, ai = self.torso.q_b[k], self.torso.v_b[k], self.torso.a_b[k]
        R = pin.Quaternion(qi[6], qi[3], qi[4], qi[5]).toRotationMatrix()
        T0 = self._T0(R)
        idx = list(self.setup.dofs)
        d, dd, ddd = T0 @ s.y[idx], T0 @ s.y_dot[idx], T0 @ s.y_ddot[idx]
        q_b, v_b, a_bias, a_b = moved_body(qi, vi, ai, R, d, dd, ddd)
        s.q_b[:] = q_b
        s.v_b[:] = v_b
        s.a_b[:] = a_b
        q = np.concatenate([s.q_b, s.q_s])
        v = np.concatenate([s.v_b, s.v_s])
        a = np.concatenate(
            [s.a_b if with_acceleration else a_bias, s.a_s if with_acceleration else np.zeros(2)]
        )
        return q, v, a

    def _user_trunk(self) -> None:
        """The user's trunk, where the torso IMU sits: the recording moved by the user's own
        deviation ``(z_h, θ_h)``, not by the strap's (into ``q_t, v_t, a_t``)."""
        s = self.state
        k = min(s.k, self.torso.n - 1)
        qi, vi, ai = self.torso.q_b[k], self.torso.v_b[k], self.torso.a_b[k]
        R = pin.Quaternion(qi[6], qi[3], qi[4], qi[5]).toRotationMatrix()

        def dev(y: Array) -> Array:
            return np.array([R[2, 0] * y[Y_ZH], R[2, 2] * y[Y_ZH], y[Y_TH]])

        q_t, v_t, _, a_t = moved_body(qi, vi, ai, R, dev(s.y), dev(s.y_dot), dev(s.y_ddot))
        s.q_t[:] = q_t
        s.v_t[:] = v_t
        s.a_t[:] = a_t

    def _stop(self, qi: float, vi: float, i: int) -> float:
        return joint_stop(qi, vi, self._lo[i], self._hi[i], self._k_stop, self._c_stop)

    def _evaluate(self) -> None:
        """Kinematics, ground force and the torque-independent part of the equations of motion
        at the current positions and (predicted) rates; cached for :meth:`_accelerations`."""
        s = self.state
        su = self.setup
        model, data = self.model.model, self._data
        q, v, a = self._full_state()
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(model, data, q, v, a)
        J = pin.computeFrameJacobian(model, data, q, self._foot_id, LWA)
        s.foot[:] = data.oMf[self._foot_id].translation
        s.foot_v[:] = J[:3, :] @ v
        self.ground.force(s.t, s.foot, s.foot_v, s.contact, s.f_ground)
        Qg = J[:3, :].T @ s.f_ground
        B, S = list(BASE_ROWS), [NV_B, NV_B + 1]
        qi = self.torso.q_b[min(s.k, self.torso.n - 1)]
        Ri = pin.Quaternion(qi[6], qi[3], qi[4], qi[5]).toRotationMatrix()
        T0 = self._T0(Ri)
        T = self._T(Ri, float(T0[2] @ s.y[list(su.dofs)]))
        ny = T.shape[1]
        A = np.zeros((ny + 2, ny + 2))
        rhs = np.zeros(ny + 2)
        A[:ny, :ny] = T.T @ M[np.ix_(B, B)] @ T
        A[:ny, ny:] = T.T @ M[np.ix_(B, S)]
        A[ny:, :ny] = A[:ny, ny:].T
        A[ny:, ny:] = M[np.ix_(S, S)]
        rhs[:ny] = T.T @ (Qg[B] - h[B])
        mh, kh, ch, ih, kth, cth = su.human
        K, C, Kth, Cth = su.strap
        w_pre = self._m_total * self._g * np.array([Ri[2, 0], Ri[2, 2], 0.0])
        for r, dof in enumerate(su.dofs):
            if dof == Y_ZH:
                A[r, r] += mh
                rhs[r] += -kh * s.y[dof] - ch * s.y_dot[dof]
            elif dof == Y_TH:
                A[r, r] += ih
                rhs[r] += -kth * s.y[dof] - cth * s.y_dot[dof]
            else:
                kk, cc = (Kth, Cth) if dof == Y_ST else (K, C)
                rhs[r] += w_pre[dof - Y_SX] - kk * s.y[dof] - cc * s.y_dot[dof]
        for j in range(2):
            qj, vj = float(s.q_s[j]), float(s.v_s[j])
            rhs[ny + j] = Qg[S[j]] - h[S[j]] - self._b * vj + self._stop(qj, vj, j)
        self._cache = (A, rhs, T)

    def _joint_torques(self) -> tuple[Array, Array]:
        """Torque on each link from its actuator and the rotor's net torque (compliant joints)."""
        s = self.state
        su = self.setup
        tau_j = np.zeros(2)
        rotor = np.zeros(2)
        for j in range(2):
            if su.compliant[j]:
                t_t = transmission(
                    su.k_t[j], su.c_t[j], su.half_gap[j],
                    float(s.phi[j] - s.q_s[j]), float(s.w[j] - s.v_s[j]),
                )  # fmt: skip
                tau_j[j] = t_t
                rotor[j] = (
                    s.tau[j] - t_t - coulomb(su.tau_c[j], su.b_v[j], su.w_eps[j], float(s.w[j]))
                )
            else:
                tau_j[j] = s.tau[j] - coulomb(su.tau_c[j], su.b_v[j], su.w_eps[j], float(s.v_s[j]))
        return tau_j, rotor

    def _accelerations(self) -> None:
        """Solve the cached equations of motion with the present motor torques."""
        s = self.state
        su = self.setup
        assert self._cache is not None
        A, rhs, _ = self._cache
        tau_j, rotor = self._joint_torques()
        ny = len(su.dofs)
        b = rhs.copy()
        b[ny:] += tau_j
        x = np.linalg.solve(A, b)
        s.y_ddot[:] = 0.0
        for r, dof in enumerate(su.dofs):
            s.y_ddot[dof] = x[r]
        s.a_s[:] = x[ny:]
        for j in range(2):
            s.w_dot[j] = rotor[j] / su.arm[j] if su.compliant[j] else s.a_s[j]


__all__ = [
    "HardwarePlant",
    "HardwareSetup",
    "HardwareState",
    "coulomb",
    "envelope",
    "plant_model",
    "quantise",
    "transmission",
]
