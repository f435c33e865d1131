"""Simulated sensors: what the controller sees of the plant (noise, quantisation, delay, dropout).

Levels (defaults, documented assumptions for a small SRL prototype):

- joint encoders: 14-bit absolute (2π / 2¹⁴ ≈ 0.38 mrad quantisation); rates by the drive's
  differentiation with white noise of 0.01 rad/s;
- foot force sensor (vertical): white noise σ = 1 N and a constant offset 0 N (configurable);
- torso IMU: the pose, velocity and acceleration of the torso with white noise on the velocity
  (0.005 m/s, 0.01 rad/s) and acceleration (0.05 m/s², 0.1 rad/s²);
- a delay of whole control ticks (default 0) and a dropout probability per tick (default 0):
  a dropped tick delivers NaN readings (the controller must then command zero torque).

All noise comes from one ``numpy.random.Generator`` seeded by the run's seed.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from pydantic import Field

from srlvic import numba_cache  # noqa: F401  (before any kernel is decorated: the cache stamp)
from srlvic.control.types import Measurement
from srlvic.parameters import Params


class SensorParams(Params):
    """Noise and timing of the SRL's sensors."""

    encoder_bits: int = Field(14, ge=0, le=32)
    """Encoder resolution in bits per revolution (0: no quantisation) [-]."""
    joint_rate_noise: float = Field(0.01, ge=0.0)
    """Joint rate noise, standard deviation [rad/s]."""
    force_noise: float = Field(1.0, ge=0.0)
    """Foot force noise, standard deviation [N]."""
    force_offset: float = 0.0
    """Foot force sensor offset (bias) [N]."""
    imu_velocity_noise: float = Field(0.005, ge=0.0)
    """Torso linear velocity noise [m/s]."""
    imu_rate_noise: float = Field(0.01, ge=0.0)
    """Torso angular velocity noise [rad/s]."""
    imu_acceleration_noise: float = Field(0.05, ge=0.0)
    """Torso linear acceleration noise [m/s²]."""
    imu_angular_acceleration_noise: float = Field(0.1, ge=0.0)
    """Torso angular acceleration noise [rad/s²]."""
    delay_ticks: int = Field(0, ge=0, le=100)
    """Measurement delay in control ticks [-]."""
    dropout: float = Field(0.0, ge=0.0, le=1.0)
    """Probability that a tick's readings are lost (NaN) [-]."""

    @classmethod
    def ideal(cls) -> SensorParams:
        """Perfect sensors: no noise, no quantisation, no delay."""
        return cls(
            encoder_bits=0,
            joint_rate_noise=0.0,
            force_noise=0.0,
            imu_velocity_noise=0.0,
            imu_rate_noise=0.0,
            imu_acceleration_noise=0.0,
            imu_angular_acceleration_noise=0.0,
        )


@numba.njit(cache=True, inline="always")  # type: ignore[misc]
def _read(
    quantum: float,
    noisy: bool,
    q_s: np.ndarray,
    v_s: np.ndarray,
    q_b: np.ndarray,
    v_b: np.ndarray,
    a_b: np.ndarray,
    noise: np.ndarray,
    sig: np.ndarray,
    o_q_s: np.ndarray,
    o_v_s: np.ndarray,
    o_q_b: np.ndarray,
    o_v_b: np.ndarray,
    o_a_b: np.ndarray,
) -> None:
    """One reading, in place: angles quantised to ``quantum`` (0: not quantised; rounding half to
    even, as Python's ``round``), the torso pose copied; with ``noisy``, the standard normals in
    ``noise`` scaled by ``sig`` (in place) and added to the rates and accelerations (``noise[2]``,
    the force's, is left for the caller), else those copied."""
    if quantum > 0.0:
        for i in range(q_s.shape[0]):
            o_q_s[i] = np.rint(q_s[i] / quantum) * quantum
    else:
        for i in range(q_s.shape[0]):
            o_q_s[i] = q_s[i]
    for i in range(q_b.shape[0]):
        o_q_b[i] = q_b[i]
    if noisy:
        for i in range(noise.shape[0]):
            noise[i] *= sig[i]
        o_v_s[0] = v_s[0] + noise[0]
        o_v_s[1] = v_s[1] + noise[1]
        for i in range(6):
            o_v_b[i] = v_b[i] + noise[3 + i]
            o_a_b[i] = a_b[i] + noise[9 + i]
    else:
        for i in range(v_s.shape[0]):
            o_v_s[i] = v_s[i]
        for i in range(v_b.shape[0]):
            o_v_b[i] = v_b[i]
        for i in range(a_b.shape[0]):
            o_a_b[i] = a_b[i]


class Sensors:
    """Turns the true state into a :class:`Measurement` (in place).

    Per tick: one draw of 15 standard normals (when any noise level is non-zero) and, when the
    dropout probability is non-zero, one uniform draw, in that order. Without delay the readings
    are written straight into the caller's measurement; with a delay of ``d`` ticks they go
    through a ring of ``d + 1`` preallocated measurements (the first reading is repeated until
    the line fills). Nothing is allocated per tick.
    """

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.params = params
        self.rng = rng
        p = params
        self._quantum = 2.0 * math.pi / (1 << p.encoder_bits) if p.encoder_bits > 0 else 0.0
        self._sig = np.array(
            [
                p.joint_rate_noise,
                p.joint_rate_noise,
                p.force_noise,
                *([p.imu_velocity_noise] * 3),
                *([p.imu_rate_noise] * 3),
                *([p.imu_acceleration_noise] * 3),
                *([p.imu_angular_acceleration_noise] * 3),
            ]
        )
        self._noisy = bool(np.any(self._sig > 0.0))
        self._noise = np.zeros(self._sig.shape[0])
        self._offset = float(p.force_offset)
        self._dropout = float(p.dropout)
        self._delay = p.delay_ticks
        self._ring = [Measurement() for _ in range(self._delay + 1)] if self._delay else []
        self._count = 0  # readings since reset (for the delay line)

    def reset(self) -> None:
        """Empty the delay line."""
        self._count = 0

    def measure(
        self,
        t: float,
        q_s: np.ndarray,
        v_s: np.ndarray,
        q_b: np.ndarray,
        v_b: np.ndarray,
        a_b: np.ndarray,
        f_foot: float,
        out: Measurement,
    ) -> Measurement:
        """Fill ``out`` with what the sensors report at time ``t`` of the true values given."""
        delay = self._delay
        if delay:
            count = self._count
            m = self._ring[count % (delay + 1)]
        else:
            m = out
        m.t = t
        noisy = self._noisy
        n = self._noise
        if noisy:
            self.rng.standard_normal(out=n)
        _read(
            self._quantum, noisy, q_s, v_s, q_b, v_b, a_b, n, self._sig,
            m.q_s, m.v_s, m.q_b, m.v_b, m.a_b,
        )  # fmt: skip
        m.f_foot = f_foot + n[2] + self._offset if noisy else f_foot + self._offset
        if self._dropout > 0.0 and self.rng.random() < self._dropout:
            m.q_s[:] = math.nan
            m.v_s[:] = math.nan
            m.f_foot = math.nan
        if delay:
            # the reading of ``delay`` ticks ago (the first one until the line has filled)
            old = count - delay
            out.copy_from(self._ring[old % (delay + 1)] if old > 0 else self._ring[0])
            self._count = count + 1
        return out


__all__ = ["SensorParams", "Sensors"]
