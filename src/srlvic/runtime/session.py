"""One run on a device: device → measurement → controller → supervisor → actuators, every tick.

:class:`Session` ties the pieces together on a :class:`~srlvic.runtime.loop.RealtimeLoop`. Per tick
``i`` (due at run time ``t_i = i · dt``):

1. ``device.poll()``, then the readings of both actuators, the IMU and the foot sensor are put
   into the controller's :class:`~srlvic.control.types.Measurement` (the same object it sees in
   simulation; quantities an IMU backend does not measure are zero);
2. the controller computes its torque from the measurement and the reference row ``i``;
3. the supervisor is fed every channel's reply time and error code, and checks the torque;
4. the checked torque, times the loop's stop fade, goes to the actuators; when the drives close
   the impedance loop (``hardware.drive.loop = "drive"``, MIT mode), the controller's MIT
   command instead, shaped by the supervisor (a safe stop sends its torque) and with its gains
   and feed-forward times the fade;
5. row ``i`` of the log is filled (the truth, where the device has it, else the measurement)
   and the log writer is told.

The reference is the scenario's (the healthy leg's recording through the configured estimator,
as in ``srlvic simulate``). Nothing is allocated in a tick.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from srlvic.control.hybrid import HybridController
from srlvic.control.supervisor import Supervisor, Trip
from srlvic.control.types import Measurement, Reference
from srlvic.runtime.clock import perf_counter
from srlvic.runtime.interface import (
    ActuatorState,
    Device,
    ForceReading,
    ImuReading,
    TruthSample,
)
from srlvic.runtime.log import allocate, open_writer
from srlvic.runtime.loop import LoopStats, RealtimeLoop
from srlvic.runtime.params import RuntimeParams
from srlvic.sim.runner import RunLog, Scenario

StatusFn = Callable[["Session", int], None]


@dataclass
class RunOutcome:
    """What a finished run leaves."""

    log: RunLog
    """The columns of every executed tick (the simulator's plus the runtime's)."""
    loop: LoopStats
    trips: list[Trip]
    log_path: Path | None
    counters: dict[str, Any] = field(default_factory=dict)
    """Device and supervisor counters (CAN frames rejected, torque clips …)."""


class Session:
    """A run of ``controller`` on ``device`` (see the module docstring).

    Args:
        scenario: the reference (and, for simulated devices, the plant) of the run.
        controller: any controller with ``compute(meas, ref) -> tau`` and ``info``; unchanged.
        device: the backend.
        supervisor: the safety supervisor (reset at the start).
        params: runtime settings.
        duration: run length [s] (at most the scenario's).
        log_path: write the log here (``.mcap`` or ``.csv``); ``None``: keep it in memory only.
        seed: recorded in the log.
        meta: extra metadata for the log's start record (configuration, gait …).
        contact_threshold: on hardware (no true contact), the measured foot force above which
            the log marks contact [N] (``simulation.step_threshold``, as the metrics use it).
    """

    def __init__(
        self,
        scenario: Scenario,
        controller: HybridController,
        device: Device,
        supervisor: Supervisor,
        params: RuntimeParams,
        duration: float,
        log_path: str | Path | None = None,
        seed: int = 0,
        meta: dict[str, Any] | None = None,
        contact_threshold: float = 10.0,
    ) -> None:
        if not contact_threshold > 0.0:
            raise ValueError(f"contact_threshold = {contact_threshold}: must be > 0 [N]")
        self._contact_threshold = float(contact_threshold)
        dt = scenario.dt
        n = min(scenario.n_ticks, round(duration / dt))
        if n < 1:
            raise ValueError(f"duration = {duration} s: shorter than one period of {dt} s")
        self.scenario, self.controller, self.device = scenario, controller, device
        self.supervisor, self.params = supervisor, params
        self.n, self.dt, self.seed = n, dt, seed
        self.data = allocate(n)
        self.loop = RealtimeLoop(dt, n, params.loop)
        self.log_path = None if log_path is None else Path(log_path)
        self.writer = None if log_path is None else open_writer(log_path, self.data, params.log)
        if self.writer is not None:
            self.writer.max_backlog = max(1, round(params.log.flush_interval / dt))
        self.meta = dict(meta or {})
        self.meas = Measurement()
        self.ref = Reference()
        self._act = (ActuatorState(), ActuatorState())
        self._imu = ImuReading()
        self._force = ForceReading()
        self._truth = TruthSample()
        caps = device.imu.capabilities
        self._imu_pos, self._imu_vel = caps.position, caps.linear_velocity
        self._imu_alpha = caps.angular_acceleration
        self._has_truth = device.capabilities.truth
        self._mit = scenario.hardware.mit_mode
        """The drives close the impedance loop (the hardware's ``drive.loop = "drive"``): they
        are sent the controller's MIT command, shaped by the supervisor; else its torque."""
        if self._mit and not all(a.capabilities.mit_mode for a in device.actuators):
            raise ValueError(
                "hardware.drive.loop = 'drive' needs MIT-mode actuators; this device's take "
                "torque commands only (set hardware.drive.loop = 'host')"
            )
        self._command = controller.command
        self._q_d, self._v_d, self._a_d = (
            np.ascontiguousarray(x, dtype=float) for x in (scenario.q_d, scenario.v_d, scenario.a_d)
        )
        self._last_row = -1
        self._writer_started = False
        self.status: StatusFn | None = None
        self.on_tick: Callable[[Session, int], None] | None = None
        """Called at the end of every tick (tests inject faults here)."""

    # -- one tick ---------------------------------------------------------------------------
    def _read(self, t: float) -> None:
        dev, meas = self.device, self.meas
        dev.poll()
        a0, a1 = self._act
        dev.actuators[0].read(a0)
        dev.actuators[1].read(a1)
        imu, fr = self._imu, self._force
        dev.imu.read(imu)
        dev.foot.read(fr)
        meas.t = t
        q_s, v_s, q_b, v_b, a_b = meas.q_s, meas.v_s, meas.q_b, meas.v_b, meas.a_b
        q_s[0], q_s[1] = a0.position, a1.position
        v_s[0], v_s[1] = a0.velocity, a1.velocity
        if self._imu_pos:
            q_b[:3] = imu.position
        q_b[3:] = imu.quat
        if self._imu_vel:
            v_b[:3] = imu.velocity
        v_b[3:] = imu.gyro
        a_b[:3] = imu.accel
        if self._imu_alpha:
            a_b[3:] = imu.ang_accel
        meas.f_foot = fr.fz
        sup = self.supervisor
        sup.feed(0, a0.stamp, a0.error)
        sup.feed(1, a1.stamp, a1.error)
        sup.feed(2, imu.stamp)
        sup.feed(3, fr.stamp)

    def _log(self, i: int, tau: np.ndarray, sent0: float, sent1: float, late: float) -> None:
        d, info, meas = self.data, self.controller.info, self.meas
        if i > self._last_row + 1:  # ticks skipped to catch up: mark their rows
            for arr in d.values():
                if arr.dtype.kind == "f":
                    arr[self._last_row + 1 : i] = math.nan
            d["t"][self._last_row + 1 : i] = np.arange(self._last_row + 1, i) * self.dt
        d["t"][i] = i * self.dt
        d["q_d"][i] = self.ref.q_d
        d["v_d"][i] = self.ref.v_d
        tr = self._truth
        if self._has_truth and self.device.truth(tr):
            d["q"][i] = tr.q
            d["v"][i] = tr.v
            d["grf"][i] = tr.grf
            d["f_int"][i] = tr.f_int
            d["foot"][i] = tr.foot
            d["contact"][i] = tr.contact
            d["sliding"][i] = tr.sliding
            d["tau_plant"][i] = tr.tau
        else:  # hardware: what the sensors say (no interaction force sensor: NaN)
            d["q"][i] = meas.q_s
            d["v"][i] = meas.v_s
            d["grf"][i, 2] = meas.f_foot
            d["f_int"][i] = math.nan
            d["foot"][i] = math.nan
            d["contact"][i] = meas.f_foot > self._contact_threshold
            d["tau_plant"][i] = math.nan
        d["tau"][i, 0] = sent0
        d["tau"][i, 1] = sent1
        d["tau_ctrl"][i] = tau
        d["f_meas"][i] = meas.f_foot
        d["phase"][i] = info.phase
        d["K"][i] = info.K
        d["B"][i] = info.B
        d["K_cand"][i] = info.K_candidate
        d["B_cand"][i] = info.B_candidate
        d["K_e"][i] = info.K_e
        d["guard_ok"][i] = info.guard_ok
        d["saturated"][i] = info.saturated
        d["fault"][i] = info.fault
        d["late"][i] = late
        d["safe_stop"][i] = self.supervisor.tripped
        self._last_row = i

    def _tick(self, i: int, t: float, gain: float) -> None:
        late = perf_counter() - self._t0 - t
        self._read(t)
        ref = self.ref
        ref.q_d = self._q_d[i]  # views of the reference rows (read only)
        ref.v_d = self._v_d[i]
        ref.a_d = self._a_d[i]
        tau = self.controller.compute(self.meas, ref)
        safe = self.supervisor.check(self.meas, tau, t)
        s0, s1 = float(safe[0]) * gain, float(safe[1]) * gain
        acts = self.device.actuators
        if self._mit:  # the drives close K, B: send the controller's MIT command
            c = self.supervisor.shape_command(self._command)
            p, v, kp, kd, ff = c.p, c.v, c.kp, c.kd, c.tau_ff
            acts[0].send_mit(p[0], v[0], gain * kp[0], gain * kd[0], gain * ff[0])
            acts[1].send_mit(p[1], v[1], gain * kp[1], gain * kd[1], gain * ff[1])
        else:
            acts[0].send_torque(s0)
            acts[1].send_torque(s1)
        self._log(i, tau, s0, s1, late)
        if self.on_tick is not None:
            self.on_tick(self, i)
        if self.status is not None and i % self._status_every == 0:
            self.status(self, i)
        w = self.writer
        if w is not None:
            w.rows_done = i + 1
            w.pump(self._t0 + t + self._window)

    def _warm_up(self) -> None:
        """One dry tick without commands (the compiled kernels load from their cache here, not
        in the first real-time ticks), then reset; and every page of the log touched."""
        for arr in self.data.values():
            arr.fill(0)
        self._read(0.0)
        ref = self.ref
        ref.q_d, ref.v_d, ref.a_d = self._q_d[0], self._v_d[0], self._a_d[0]
        tau = self.controller.compute(self.meas, ref)
        self.supervisor.check(self.meas, tau, 0.0)
        self._log(0, tau, 0.0, 0.0, 0.0)
        self._last_row = -1
        self.controller.reset()
        self.supervisor.reset(0.0)

    # -- the run ------------------------------------------------------------------------------
    def start_meta(self, t_unix: float) -> dict[str, Any]:
        """The log's start record."""
        return {
            "format": "srlvic-runtime-log/1",
            "dt": self.dt,
            "controller": self.controller.kind,
            "device": self.device.name,
            "seed": self.seed,
            "start_unix": t_unix,
            "start_unix_ns": int(t_unix * 1e9),
            "ticks_planned": self.n,
            "scenario_meta": {k: v for k, v in self.scenario.meta.items() if _jsonable(v)},
            **self.meta,
        }

    def run(self, realtime: bool = True) -> RunOutcome:
        """Start the device, run the loop, stop everything cleanly (also on errors)."""
        self.controller.reset()
        self._status_every = max(1, round(self.params.loop.status_interval / self.dt))
        p = self.params
        self._window = min(p.log.window * self.dt, self.dt - p.loop.spin - 1e-4)
        stats: LoopStats | None = None
        n_rows = 0
        try:
            self.device.open()
            self._warm_up()
            self.loop.prepare()
            lead = 0.02  # the first deadline, after the device is up [s]
            t_unix = time.time() + lead
            self._t0 = perf_counter() + lead
            if self.writer is not None:
                self.writer.start(self.start_meta(t_unix))
                self._writer_started = True
            self.device.start(self._t0)
            self.supervisor.reset(0.0)
            stats = self.loop.run(self._tick, self._t0, realtime=realtime)
        finally:
            try:
                for a in self.device.actuators:
                    a.send_torque(0.0)
            finally:
                self.device.stop()
            n_rows = self._last_row + 1
            result = self._result(stats or self.loop.stats)
            if self.writer is not None and self._writer_started:
                self.writer.rows_done = n_rows
                self.writer.close(result)
        data = {k: v[:n_rows] for k, v in self.data.items()}
        info = self.controller.info
        meta = dict(self.scenario.meta)
        meta.update(
            rejections=int(info.rejections),
            faults=int(info.fault_count),
            seed=self.seed,
            dt=self.dt,
        )
        log = RunLog(controller=self.controller.kind, data=data, dt=self.dt, meta=meta)
        return RunOutcome(
            log=log,
            loop=stats or self.loop.stats,
            trips=list(self.supervisor.trips),
            log_path=self.log_path,
            counters=self.counters(),
        )

    def counters(self) -> dict[str, Any]:
        """Supervisor and device counters."""
        sup = self.supervisor
        out: dict[str, Any] = {
            "torque_clipped": sup.clipped,
            "torque_rate_limited": sup.rate_limited,
        }
        dev_counters = getattr(self.device, "counters", None)
        if callable(dev_counters):
            out.update(dev_counters())
        return out

    def _result(self, stats: LoopStats) -> dict[str, Any]:
        return {
            "loop": stats.summary(),
            "loop_details": stats.details(),
            "safety": {"trips": [t.to_dict() for t in self.supervisor.trips]},
            "counters": self.counters(),
            "rows": self._last_row + 1,
        }


def _jsonable(v: Any) -> bool:
    import json

    try:
        json.dumps(v)
    except (TypeError, ValueError):
        return False
    return True


def print_status(session: Session, i: int, stream: Any = None) -> None:
    """A live status line on stderr: time, rate, lateness, overruns, trips, phase, impedance."""
    out = stream or sys.stderr
    st = session.loop.stats
    n = st.ticks
    if n < 2:
        return
    recent = st.lateness[max(0, n - 1000) : n] * 1e6
    p99 = float(np.percentile(recent, 99))
    info = session.controller.info
    line = (
        f"t {i * session.dt:7.2f}/{session.n * session.dt:.0f} s | {n / max(st.elapsed, 1e-9):7.1f} Hz"
        f" | late p99 {p99:6.0f} µs | overruns {st.overruns} | trips {len(session.supervisor.trips)}"
        f" | {['SW', 'CM', 'ST'][int(info.phase)]} K {info.K:5.0f}"
    )
    if getattr(out, "isatty", lambda: False)():
        out.write("\r" + line)
    elif i % max(1, round(5.0 / session.dt)) == 0:
        out.write(line + "\n")
    out.flush()


__all__ = ["RunOutcome", "Session", "print_status"]
