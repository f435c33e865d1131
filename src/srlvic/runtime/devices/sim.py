"""The ``sim`` device: the simulated SRL behind the hardware interface, stepping in real time.

The physics (:class:`~srlvic.runtime.devices.physics.PlantCore`) runs in its own process or thread
(:class:`~srlvic.runtime.devices.physics.PhysicsRunner`); the host sees only what a robot would
give it: encoder angles and rates, the torso IMU and the foot force, with the configured sensor
noise, quantisation and delay, stamped when they were published; commands reach the physics
through shared memory and take effect at its next step.
"""

from __future__ import annotations

import math

import numpy as np

from srlvic.runtime.clock import perf_counter
from srlvic.runtime.devices.physics import (
    COMMAND,
    Mailbox,
    PhysicsRunner,
    PlantCore,
    StateView,
    write_command,
)
from srlvic.runtime.interface import (
    ActuatorCapabilities,
    ActuatorState,
    CommandMode,
    DeviceCapabilities,
    ForceReading,
    ImuCapabilities,
    ImuReading,
    JointCommand,
    TruthSample,
)
from srlvic.runtime.params import SimDeviceParams
from srlvic.sim.runner import Scenario


class CommandPort:
    """The host's side of the command mailbox (one payload, one joint at a time)."""

    def __init__(self, box: Mailbox, t0: float = 0.0) -> None:
        self.box = box
        self.payload = np.full(COMMAND.size, math.nan)
        self.c = COMMAND.views(self.payload)
        self.t0 = t0

    def send(self, j: int, mode: int, p: float, v: float, kp: float, kd: float, tau: float) -> None:
        """Command joint ``j`` now."""
        write_command(self.c, j, mode, p, v, kp, kd, tau, perf_counter() - self.t0)
        self.box.write(self.payload)


class MailboxActuator:
    """Joint ``j`` of a simulated robot: readings from a :class:`StateView`, commands to a
    :class:`CommandPort`. The drive applies the MIT law itself."""

    capabilities = ActuatorCapabilities(
        torque_mode=True, mit_mode=True, reports_torque=True, zeroing=False
    )

    def __init__(self, name: str, j: int, view: StateView, port: CommandPort) -> None:
        self.name = name
        self.j = j
        self.view = view
        self.port = port
        self._seq = -1.0
        self.enabled = False

    def enable(self) -> None:
        """Drives on (they answer to commands from now on)."""
        self.enabled = True

    def disable(self) -> None:
        """Drives off: zero torque."""
        self.send_torque(0.0)
        self.enabled = False

    def set_zero(self) -> None:
        """Not supported: the simulated encoders are absolute."""
        raise NotImplementedError("the simulated joints have absolute encoders (no zeroing)")

    def read(self, out: ActuatorState) -> bool:
        """The sensed joint state of the newest snapshot."""
        v, j = self.view.v, self.j
        out.stamp = self.view.stamp
        out.position = float(v["q_s"][j])
        out.velocity = float(v["v_s"][j])
        out.torque = float(v["tau"][j])
        fresh = self.view.seq != self._seq
        self._seq = self.view.seq
        return fresh

    def send(self, cmd: JointCommand) -> None:
        """Command the drive (torque or MIT mode)."""
        self.port.send(self.j, int(cmd.mode), cmd.p, cmd.v, cmd.kp, cmd.kd, cmd.tau_ff)

    def send_mit(self, p: float, v: float, kp: float, kd: float, tau_ff: float) -> None:
        """Command MIT mode (see :meth:`srlvic.runtime.interface.Actuator.send_mit`)."""
        self.port.send(self.j, CommandMode.MIT, p, v, kp, kd, tau_ff)

    def send_torque(self, tau: float) -> None:
        """Command a joint torque [N·m]."""
        self.port.send(self.j, CommandMode.TORQUE, 0.0, 0.0, 0.0, 0.0, tau)


class MailboxImu:
    """The torso IMU of a simulated robot (pose, velocity and acceleration, with noise)."""

    capabilities = ImuCapabilities(position=True, linear_velocity=True, angular_acceleration=True)

    def __init__(self, view: StateView, name: str = "imu") -> None:
        self.name = name
        self.view = view
        self._seq = -1.0

    def read(self, out: ImuReading) -> bool:
        """The newest IMU sample."""
        v = self.view.v
        out.stamp = self.view.stamp
        qb, vb, ab = v["q_b"], v["v_b"], v["a_b"]
        out.position[:] = qb[:3]
        out.quat[:] = qb[3:]
        out.velocity[:] = vb[:3]
        out.gyro[:] = vb[3:]
        out.accel[:] = ab[:3]
        out.ang_accel[:] = ab[3:]
        fresh = self.view.seq != self._seq
        self._seq = self.view.seq
        return fresh


class MailboxForce:
    """The foot force sensor of a simulated robot."""

    def __init__(self, view: StateView, name: str = "foot") -> None:
        self.name = name
        self.view = view
        self._seq = -1.0

    def read(self, out: ForceReading) -> bool:
        """The newest force sample."""
        out.stamp = self.view.stamp
        out.fz = float(self.view.v["f_foot"][0])
        fresh = self.view.seq != self._seq
        self._seq = self.view.seq
        return fresh


def read_truth(view: StateView, out: TruthSample) -> bool:
    """The true plant state of a snapshot into ``out``."""
    v = view.v
    out.q[:] = v["q"]
    out.v[:] = v["v"]
    out.tau[:] = v["tau"]
    out.grf[:] = v["grf"]
    out.f_int[:] = v["f_int"]
    out.foot[:] = v["foot"]
    out.contact = bool(v["contact"][0])
    out.sliding = bool(v["sliding"][0])
    return True


class SimDevice:
    """The ``sim`` device (see the module docstring)."""

    name = "sim"
    capabilities = DeviceCapabilities(truth=True, command_mit=True)

    def __init__(self, scenario: Scenario, params: SimDeviceParams, seed: int = 0) -> None:
        self.params = params
        core = PlantCore(scenario, seed, params.command_timeout, params.command_delay_ticks)
        self.runner = PhysicsRunner(
            core, params.backend, params.phase, params.scheduler, params.priority, params.cpu
        )
        self.view = StateView(self.runner.state_box)
        self.port = CommandPort(self.runner.cmd_box)
        self.actuators = (
            MailboxActuator("hip", 0, self.view, self.port),
            MailboxActuator("knee", 1, self.view, self.port),
        )
        self.imu = MailboxImu(self.view)
        self.foot = MailboxForce(self.view)

    def open(self) -> None:
        """Start the physics' thread or process (it waits for :meth:`start`)."""
        self.runner.open()
        self.view.refresh()

    def start(self, t0: float) -> None:
        """Let the physics step on the run's clock (origin ``t0``)."""
        self.port.t0 = t0
        self.runner.start(t0)
        for a in self.actuators:
            a.enable()

    def poll(self) -> None:
        """Take the newest published state."""
        self.view.refresh()

    def truth(self, out: TruthSample) -> bool:
        """The true plant state of the newest snapshot."""
        return read_truth(self.view, out)

    def stop(self) -> None:
        """Zero torque, stop the physics."""
        for a in self.actuators:
            a.disable()
        self.runner.stop()

    def counters(self) -> dict[str, object]:
        """Device counters for the run summary."""
        return {
            "physics_late_steps": self.runner.late_steps,
            "physics_scheduler": self.runner.scheduling.get("scheduler", "?"),
            "physics_backend": self.runner.backend,
        }


__all__ = [
    "CommandPort",
    "MailboxActuator",
    "MailboxForce",
    "MailboxImu",
    "SimDevice",
    "read_truth",
]
