"""The safety supervisor: one pure object between any controller and the actuators.

Each tick the runtime (or a simulated fault study) tells it when every sensor and actuator last
answered (:meth:`Supervisor.feed`) and hands it the controller's torque command
(:meth:`Supervisor.check`), which returns the torque that may be applied. It does no I/O and
allocates nothing on a normal tick.

Checks, in order, every tick:

- **non-finite input**: any NaN or infinity in the measurement or the command;
- **watchdog**: a channel (hip, knee, IMU, foot sensor by default) with no fresh answer for longer
  than its timeout;
- **actuator error**: a non-zero error code reported by a drive;
- **joint position**: an angle beyond the joint limits by more than ``position_margin``;
- **joint velocity**: a rate above the velocity limit.

Any of them *trips* the supervisor: it records the trip (cause, channel, value, time) and latches
a **safe stop** — zero torque from the tripping tick on, then, after ``zero_torque_time``, joint
damping ``τ = −b q̇`` (zero where the rate is not finite) — until :meth:`Supervisor.reset`, or,
with ``rearm_after`` set, until no check has failed for that long (and at least the zero-torque
time has passed): the supervisor then *re-arms* and scales the command up from zero over
``rearm_ramp``. A robot keeps the latch (the default); the fault studies in simulation re-arm,
so that a run shows whether the controller recovers.
Without a trip the command is only shaped: clipped at the torque limits and slew-limited to
``torque_rate_limit`` (both counted).

A drive that closes the impedance loop itself (MIT mode) is sent the controller's
:class:`~srlvic.control.types.MotorCommand`, not a torque: :meth:`Supervisor.shape_command`
applies the same decision to it (a safe stop becomes a torque-mode command of the safe torque;
a re-arm ramp scales its gains and feed-forward). The clip and the slew limit act on host
torques only (the drive clips at its own peak torque).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from srlvic.control._kernels import all_finite
from srlvic.control.types import Measurement, MotorCommand
from srlvic.model.dynamics import SRLModel
from srlvic.parameters import Params

DEFAULT_CHANNELS: tuple[str, ...] = ("hip", "knee", "imu", "foot")
"""Watchdog channels of the two-joint SRL: its two actuators, the torso IMU, the foot sensor."""


class SupervisorParams(Params):
    """Limits and timeouts of the safety supervisor (``None``: taken from the SRL model)."""

    q_lower: tuple[float, float] | None = None
    """Lowest joint angles allowed [rad] (``None``: the model's lower limits)."""
    q_upper: tuple[float, float] | None = None
    """Highest joint angles allowed [rad] (``None``: the model's upper limits)."""
    position_margin: float = Field(0.15, ge=0.0)
    """Overshoot beyond the joint limits tolerated before a trip [rad] (the plant's and the
    robot's mechanical stops are soft)."""
    velocity_limit: tuple[float, float] | None = None
    """Highest joint rates [rad/s] (``None``: the model's velocity limits)."""
    torque_limit: tuple[float, float] | None = None
    """Highest joint torques, symmetric [N·m] (``None``: the model's motor limits)."""
    torque_rate_limit: float = Field(20_000.0, gt=0.0)
    """Fastest change of the commanded torque [N·m/s] (20 N·m per 1 ms tick)."""
    actuator_timeout: float = Field(0.010, gt=0.0)
    """Watchdog timeout of each actuator: no fresh reply for this long trips [s]."""
    sensor_timeout: float = Field(0.020, gt=0.0)
    """Watchdog timeout of the IMU and the foot sensor [s]."""
    zero_torque_time: float = Field(0.05, ge=0.0)
    """How long a safe stop holds zero torque before damping the joints [s]."""
    damping: float = Field(1.0, ge=0.0)
    """Joint damping of a safe stop after the zero-torque phase [N·m·s/rad]."""
    trip_on_actuator_error: bool = True
    """A non-zero drive error code trips the supervisor."""
    rearm_after: float | None = Field(None, gt=0.0, le=60.0)
    """Release a safe stop once no check has failed for this long [s] (``None``: latched until
    :meth:`Supervisor.reset`, as on the robot)."""
    rearm_ramp: float = Field(0.2, ge=0.0, le=5.0)
    """After a release, the command is scaled up linearly from 0 to 1 over this long [s]."""


WATCHDOG_TOLERANCE = 1e-9
"""A reply exactly one timeout old is not late: silences are compared with the timeout plus
this much [s] (run times are sums of ticks, a rounding error apart)."""


@dataclass(frozen=True, slots=True)
class Trip:
    """One recorded trip."""

    t: float
    """Run time of the tick that tripped [s]."""
    cause: str
    """``non_finite``, ``watchdog``, ``actuator_error``, ``position`` or ``velocity``."""
    channel: str
    """What tripped: a watchdog channel, a joint (``hip``/``knee``), or a measurement field."""
    value: float
    """The offending value (angle [rad], rate [rad/s], silence [s], error code, or NaN)."""

    def to_dict(self) -> dict[str, float | str]:
        """Plain dictionary (for JSON)."""
        return {"t": self.t, "cause": self.cause, "channel": self.channel, "value": self.value}


_FIELDS = ("q_s", "v_s", "q_b", "v_b", "a_b")


class Supervisor:
    """Safety supervisor of a two-joint SRL (see the module docstring).

    Args:
        params: limits and timeouts.
        q_lower, q_upper: the model's joint limits [rad] (used where ``params`` leaves them open).
        velocity_limits: the model's joint speed limits [rad/s].
        torque_limits: the model's motor torque limits [N·m].
        dt: control period [s] (for the torque rate limit).
        channels: watchdog channel names; the first two are the actuators.
    """

    tripped: bool
    """A safe stop is latched."""
    t_trip: float
    """Run time of the trip that latched the current safe stop [s] (NaN: none)."""
    t_bad: float
    """Run time of the last tick on which a check failed [s]."""
    t_rearm: float
    """Run time of the last re-arm [s]."""
    gain: float
    """Scale of the command this tick (0 in a safe stop, rising after a re-arm) [-]."""
    rearms: int
    """Re-arms since the reset."""
    clipped: int
    """Times a joint's torque was clipped at its limit since the reset."""
    rate_limited: int
    """Times a joint's torque was held to the rate limit since the reset."""

    def __init__(
        self,
        params: SupervisorParams,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        velocity_limits: np.ndarray,
        torque_limits: np.ndarray,
        dt: float,
        channels: tuple[str, ...] = DEFAULT_CHANNELS,
    ) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt = {dt}: the control period must be > 0 [s]")
        if len(channels) < 2:
            raise ValueError(f"channels = {channels}: the first two must name the actuators")
        p = self.params = params
        lo = np.asarray(p.q_lower if p.q_lower is not None else q_lower, dtype=float)
        hi = np.asarray(p.q_upper if p.q_upper is not None else q_upper, dtype=float)
        self.q_min = lo - p.position_margin
        self.q_max = hi + p.position_margin
        self.v_max = np.asarray(
            p.velocity_limit if p.velocity_limit is not None else velocity_limits, dtype=float
        )
        self.tau_max = np.asarray(
            p.torque_limit if p.torque_limit is not None else torque_limits, dtype=float
        )
        self.dt = float(dt)
        self.channels = tuple(channels)
        n = len(channels)
        self.timeouts = np.array(
            [p.actuator_timeout if i < 2 else p.sensor_timeout for i in range(n)]
        )
        self._limits = [float(x) + WATCHDOG_TOLERANCE for x in self.timeouts]
        self._last = [0.0] * n
        self._error = [0] * n
        self._tau = np.zeros(2)
        self._prev = np.zeros(2)
        self._step = p.torque_rate_limit * self.dt
        self.trips: list[Trip] = []
        self._seen: set[tuple[str, str]] = set()
        self.reset(0.0)  # the state (declared on the class) as at the start of a run

    @classmethod
    def for_model(
        cls,
        params: SupervisorParams,
        srl_model: SRLModel,
        dt: float,
        channels: tuple[str, ...] = DEFAULT_CHANNELS,
    ) -> Supervisor:
        """A supervisor with the limits of an :class:`~srlvic.model.dynamics.SRLModel`."""
        v_lim = np.array(srl_model.model.velocityLimit[-2:], dtype=float)
        return cls(
            params,
            srl_model.q_lower,
            srl_model.q_upper,
            v_lim,
            srl_model.torque_limits,
            dt,
            channels,
        )

    def reset(self, t: float) -> None:
        """Clear trips and counters; every watchdog starts counting from ``t`` [s]."""
        n = len(self.channels)
        self._last[:] = [float(t)] * n
        self._error[:] = [0] * n
        self._tau[:] = 0.0
        self._prev[:] = 0.0
        self.trips.clear()
        self._seen.clear()
        self.tripped = False
        self.t_trip = math.nan
        self.t_bad = -math.inf
        self.t_rearm = -math.inf
        self.gain = 1.0
        self.rearms = 0
        self.clipped = 0
        self.rate_limited = 0

    def feed(self, channel: int, stamp: float, error: int = 0) -> None:
        """Channel ``channel`` last answered at run time ``stamp`` [s], with drive error code
        ``error`` (0: none)."""
        self._last[channel] = float(stamp)
        self._error[channel] = int(error)

    def _trip(self, t: float, cause: str, channel: str, value: float) -> None:
        key = (cause, channel)
        if key not in self._seen:
            self._seen.add(key)
            self.trips.append(Trip(float(t), cause, channel, float(value)))
        if not self.tripped:
            self.tripped = True
            self.t_trip = float(t)

    def _inspect(self, meas: Measurement, tau_cmd: np.ndarray, t: float) -> bool:
        """Run every trip check of this tick (trips are latched in ``self``); whether one failed."""
        q, v = meas.q_s, meas.v_s
        bad = False
        if not all_finite(q, v, meas.q_b, meas.v_b, meas.a_b, tau_cmd, q, q, meas.f_foot, t):
            self._non_finite(meas, tau_cmd, t)  # (the slow path names the field)
            bad = True
        last, limits, err = self._last, self._limits, self._error
        for i in range(len(limits)):
            silence = t - last[i]
            if silence > limits[i]:
                self._trip(t, "watchdog", self.channels[i], silence)
                bad = True
            if err[i] != 0 and self.params.trip_on_actuator_error:
                self._trip(t, "actuator_error", self.channels[i], float(err[i]))
                bad = True
        for j, joint in enumerate(("hip", "knee")):
            qj, vj = float(q[j]), float(v[j])
            if qj < self.q_min[j] or qj > self.q_max[j]:
                self._trip(t, "position", joint, qj)
                bad = True
            if abs(vj) > self.v_max[j]:
                self._trip(t, "velocity", joint, vj)
                bad = True
        return bad

    def _non_finite(self, meas: Measurement, tau_cmd: np.ndarray, t: float) -> None:
        for name in _FIELDS:
            if not np.isfinite(getattr(meas, name)).all():
                self._trip(t, "non_finite", name, math.nan)
        if not math.isfinite(meas.f_foot):
            self._trip(t, "non_finite", "f_foot", meas.f_foot)
        if not np.isfinite(tau_cmd).all():
            self._trip(t, "non_finite", "tau_cmd", math.nan)
        if not math.isfinite(t):
            self._trip(t, "non_finite", "t", t)

    def check(self, meas: Measurement, tau_cmd: np.ndarray, t: float) -> np.ndarray:
        """The torque that may be applied this tick [N·m] (a buffer owned by the supervisor).

        Args:
            meas: this tick's measurement (as the controller saw it).
            tau_cmd: the controller's torque command [N·m].
            t: run time of this tick [s].
        """
        if self._inspect(meas, tau_cmd, t):
            self.t_bad = t
        elif self.tripped:
            self._maybe_rearm(t)
        tau = self._tau
        if self.tripped:
            self.gain = 0.0
            if t - self.t_trip < self.params.zero_torque_time:
                tau[0] = tau[1] = 0.0
            else:
                b = self.params.damping
                for j in range(2):
                    vj = float(meas.v_s[j])
                    x = -b * vj if math.isfinite(vj) else 0.0
                    lim = float(self.tau_max[j])
                    tau[j] = min(lim, max(-lim, x))
            self._prev[:] = tau
            return tau
        ramp = self.params.rearm_ramp
        g = 1.0 if ramp <= 0.0 else min(1.0, (t - self.t_rearm) / ramp)
        self.gain = g
        step = self._step
        prev = self._prev
        for j in range(2):
            x = g * float(tau_cmd[j])
            lim = float(self.tau_max[j])
            if x > lim or x < -lim:
                x = min(lim, max(-lim, x))
                self.clipped += 1
            p = float(prev[j])
            if x > p + step:
                x = p + step
                self.rate_limited += 1
            elif x < p - step:
                x = p - step
                self.rate_limited += 1
            tau[j] = x
            prev[j] = x
        return tau

    def _maybe_rearm(self, t: float) -> None:
        """Release the safe stop when re-arming is on and every check has passed long enough."""
        after = self.params.rearm_after
        if after is None or t - self.t_trip < self.params.zero_torque_time:
            return
        if t - self.t_bad >= after - WATCHDOG_TOLERANCE:
            self.tripped = False
            self.t_trip = math.nan
            self.t_rearm = t
            self.rearms += 1
            self._seen.clear()  # a later trip is recorded again

    def shape_command(self, command: MotorCommand) -> MotorCommand:
        """Apply this tick's decision (:meth:`check`, called first) to an MIT-mode command, in
        place: in a safe stop, torque mode with the safe torque; while re-arming, gains and
        feed-forward scaled by the ramp; otherwise unchanged."""
        if self.tripped:
            command.set_torque(self._tau)
        elif self.gain < 1.0:
            g = self.gain
            for j in range(2):
                command.kp[j] *= g
                command.kd[j] *= g
                command.tau_ff[j] *= g
        return command


__all__ = ["DEFAULT_CHANNELS", "Supervisor", "SupervisorParams", "Trip"]
