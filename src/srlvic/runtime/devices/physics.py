"""The simulated robot in real time: the plant and its sensors stepping on the wall clock.

:class:`PlantCore` wraps :class:`~srlvic.sim.plant.Plant` and :class:`~srlvic.sim.sensors.Sensors`
(the compiled kernel whenever it applies) with the drives' side of the commands: per joint, the
latest command (torque or MIT mode), the MIT law ``τ = kp (p − q) + kd (v − q̇) + τ_ff`` evaluated on
the drive's own encoder once per control period, and the firmware's torque timeout.

:func:`serve` runs it in real time: at ``t0 + (n + phase) · dt`` it takes the newest command, steps
the plant one control period and publishes the sensed and the true state. It runs in a thread or
in a forked process (:class:`PhysicsRunner`); the two sides talk through :class:`Mailbox` es, small
float64 arrays guarded by a sequence counter (a seqlock: the writer makes the counter odd while
writing, the reader retries until it copied a stable even one), in anonymous shared memory for
the process.

Stepping at ``phase`` of the period after the control tick reproduces the simulator's order: the
host's tick ``i`` reads the state at ``t_i`` and its command is held over ``[t_i, t_{i+1})``. A host
that is late misses the step and the previous command is held, as on hardware.
"""

from __future__ import annotations

import gc
import math
import mmap
import os
import signal
import threading
import time
from collections.abc import Callable

import numpy as np

from srlvic.control.types import Measurement, MotorCommand
from srlvic.runtime.clock import die_with_parent, perf_counter, sleep_until, try_realtime
from srlvic.runtime.interface import CommandMode
from srlvic.sim.hardware import HardwarePlant
from srlvic.sim.runner import Scenario, make_plant
from srlvic.sim.sensors import Sensors


class Layout:
    """Named float64 fields of a mailbox payload."""

    def __init__(self, fields: tuple[tuple[str, int], ...]) -> None:
        self.fields = fields
        self.offsets: dict[str, tuple[int, int]] = {}
        at = 0
        for name, n in fields:
            self.offsets[name] = (at, at + n)
            at += n
        self.size = at

    def views(self, arr: np.ndarray) -> dict[str, np.ndarray]:
        """Views of ``arr`` (a payload) per field."""
        return {k: arr[a:b] for k, (a, b) in self.offsets.items()}


STATE = Layout(
    (
        ("stamp", 1),  # run time of publication [s]
        ("tick", 1),  # control periods stepped
        ("q_s", 2),
        ("v_s", 2),
        ("q_b", 7),
        ("v_b", 6),
        ("a_b", 6),
        ("f_foot", 1),
        ("q", 2),
        ("v", 2),
        ("tau", 2),
        ("grf", 3),
        ("f_int", 3),
        ("foot", 3),
        ("contact", 1),
        ("sliding", 1),
    )
)
"""What the physics publishes: sensed values (``q_s`` … ``f_foot``), then the truth."""

COMMAND = Layout(
    (
        ("mode", 2),  # CommandMode per joint; NaN: no command yet
        ("p", 2),
        ("v", 2),
        ("kp", 2),
        ("kd", 2),
        ("tau_ff", 2),
        ("stamp", 2),  # run time of the command per joint [s]
    )
)
"""What the host (or the CAN emulator's frame handler) commands, per joint."""


def write_command(
    c: dict[str, np.ndarray],
    j: int,
    mode: int,
    p: float,
    v: float,
    kp: float,
    kd: float,
    tau: float,
    stamp: float,
) -> None:
    """Joint ``j``'s command into the :data:`COMMAND` views ``c``: its mode, MIT fields
    ``p`` [rad], ``v`` [rad/s], ``kp`` [N·m/rad], ``kd`` [N·m·s/rad], ``tau`` (feed-forward or
    torque) [N·m], and its run time ``stamp`` [s]."""
    c["mode"][j] = mode
    c["p"][j] = p
    c["v"][j] = v
    c["kp"][j] = kp
    c["kd"][j] = kd
    c["tau_ff"][j] = tau
    c["stamp"][j] = stamp


class Mailbox:
    """One writer, any readers: a payload behind a sequence counter in ``buf[0]``."""

    def __init__(self, layout: Layout, buf: np.ndarray | None = None) -> None:
        self.layout = layout
        self.buf = np.zeros(layout.size + 1) if buf is None else buf
        self._seq = self.buf[:1]
        self._payload = self.buf[1:]

    def write(self, src: np.ndarray) -> None:
        """Publish ``src`` (a payload)."""
        seq = self._seq
        seq[0] += 1.0  # odd: writing
        np.copyto(self._payload, src)
        seq[0] += 1.0

    def read(self, dst: np.ndarray, tries: int = 100_000) -> float:
        """Copy the newest stable payload into ``dst``; returns its sequence number.

        Raises:
            RuntimeError: no stable payload after ``tries`` attempts (the writer died while
                writing; a live writer holds the counter odd for a microsecond).
        """
        seq = self._seq
        for _ in range(tries):
            s1 = float(seq[0])
            if int(s1) & 1:
                continue
            np.copyto(dst, self._payload)
            if float(seq[0]) == s1:
                return s1
        raise RuntimeError("mailbox: the writer stopped in the middle of a write")


class PlantCore:
    """The plant, its sensors and the drives' command handling (one control period a step)."""

    def __init__(self, scenario: Scenario, seed: int, command_timeout: float, delay: int) -> None:
        self.scenario = scenario
        self.plant = make_plant(scenario)
        self._hw = isinstance(self.plant, HardwarePlant)
        """The hardware plant: its drives close MIT commands themselves (at their own rate, with
        their latency); the ideal plant gets the drives' torque once per period."""
        self._mc = MotorCommand()
        self.seed = seed
        self.sensors = Sensors(scenario.sensors, np.random.default_rng(seed))
        self.meas = Measurement()
        self.out = np.zeros(STATE.size)
        self.o = STATE.views(self.out)
        self.cmd = np.full(COMMAND.size, math.nan)
        self.c = COMMAND.views(self.cmd)
        self._ring = np.full((delay + 1, COMMAND.size), math.nan)
        self._delay = delay
        self._timeout = float(command_timeout)
        self._tau = np.zeros(2)
        self.n_max = scenario.n_ticks
        self.n = 0

    def reset(self) -> None:
        """Start of the run: the plant at the reference's first sample, no command, the sensor
        noise from the start of its seeded sequence."""
        sc = self.scenario
        self.plant.reset(sc.q_d[0], sc.v_d[0])
        self.sensors.reset()
        self.sensors.rng = np.random.default_rng(self.seed)
        self.cmd[:] = math.nan
        self._ring[:] = math.nan
        self.n = 0
        self._sense()

    def warm_up(self) -> None:
        """Run every code path of a step once, then reset: the compiled kernels load from
        their cache here, not in the first real-time periods (that costs tens of ms)."""
        self.reset()
        self.set_joint_command(0, CommandMode.MIT, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0)
        self.set_joint_command(1, CommandMode.TORQUE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.take_command(self.cmd.copy())
        self.step(0.0)
        self.step(0.0)
        box = Mailbox(STATE)
        self.publish(box, 0.0)
        box.read(np.zeros(STATE.size))
        self.reset()

    def take_command(self, cmd: np.ndarray) -> None:
        """The newest command payload (applied after ``delay`` periods)."""
        if self._delay:
            ring = self._ring
            ring[self.n % (self._delay + 1)] = cmd
            np.copyto(self.cmd, ring[(self.n + 1) % (self._delay + 1)])
        else:
            np.copyto(self.cmd, cmd)

    def set_joint_command(
        self, j: int, mode: int, p: float, v: float, kp: float, kd: float, tau: float, t: float
    ) -> None:
        """Command joint ``j`` directly (the CAN emulator's frame handler)."""
        write_command(self.c, j, mode, p, v, kp, kd, tau, t)

    def joint_torque(self, j: int, now: float) -> float:
        """Torque drive ``j`` applies at run time ``now`` [N·m]: 0 without a command or after the
        command timeout, else the command at the drive's encoder reading."""
        c = self.c
        mode = float(c["mode"][j])
        if not math.isfinite(mode) or now - float(c["stamp"][j]) > self._timeout:
            return 0.0
        ps = self.plant.state
        tau = float(c["tau_ff"][j])
        if int(mode) == CommandMode.MIT:
            tau += float(c["kp"][j]) * (float(c["p"][j]) - float(ps.q_s[j]))
            tau += float(c["kd"][j]) * (float(c["v"][j]) - float(ps.v_s[j]))
        return tau if math.isfinite(tau) else 0.0

    def _hardware_command(self, now: float) -> MotorCommand:
        """The commands in force as the hardware plant's drives take them (zero when there is
        none or it timed out, as the firmware's limp mode)."""
        c, mc = self.c, self._mc
        for j in range(2):
            mode = float(c["mode"][j])
            live = math.isfinite(mode) and now - float(c["stamp"][j]) <= self._timeout
            mit = live and int(mode) == CommandMode.MIT
            mc.p[j] = float(c["p"][j]) if mit else 0.0
            mc.v[j] = float(c["v"][j]) if mit else 0.0
            mc.kp[j] = float(c["kp"][j]) if mit else 0.0
            mc.kd[j] = float(c["kd"][j]) if mit else 0.0
            tau = float(c["tau_ff"][j]) if live else 0.0
            mc.tau_ff[j] = tau if math.isfinite(tau) else 0.0
        return mc

    def step(self, now: float) -> bool:
        """One control period under the drives' torques at ``now``; false past the scenario."""
        if self.n + 1 >= self.n_max:
            return False
        tau = self._tau
        plant = self.plant
        if isinstance(plant, HardwarePlant):
            mc = self._hardware_command(now)
            hs = plant.state
            mc.torque(hs.q_reply, hs.v_reply, tau)  # what a torque-mode drive would be sent
            plant.step(tau, mc)
        else:
            tau[0] = self.joint_torque(0, now)
            tau[1] = self.joint_torque(1, now)
            plant.step(tau)
        self.n += 1
        self._sense()
        return True

    def _sense(self) -> None:
        """Read the sensors and the truth at the current state into the payload ``out``."""
        plant, o, m = self.plant, self.o, self.meas
        ps = plant.state
        t = self.n * self.scenario.dt
        if isinstance(plant, HardwarePlant):  # what the drives reply and the frame's IMU sees
            hs = plant.state
            self.sensors.measure(
                t, hs.q_reply, hs.v_reply, hs.q_t, hs.v_t, hs.a_t, float(hs.f_ground[2]), m
            )
        else:
            tq, tv, ta = plant.torso.q_b, plant.torso.v_b, plant.torso.a_b
            k = ps.k
            self.sensors.measure(t, ps.q_s, ps.v_s, tq[k], tv[k], ta[k], float(ps.f_ground[2]), m)
        o["tick"][0] = self.n
        o["q_s"][:] = m.q_s
        o["v_s"][:] = m.v_s
        o["q_b"][:] = m.q_b
        o["v_b"][:] = m.v_b
        o["a_b"][:] = m.a_b
        o["f_foot"][0] = m.f_foot
        o["q"][:] = ps.q_s
        o["v"][:] = ps.v_s
        o["tau"][:] = ps.tau
        o["grf"][:] = ps.f_ground
        plant.interaction_force(o["f_int"])
        o["foot"][:] = ps.foot
        o["contact"][0] = ps.contact.in_contact
        o["sliding"][0] = ps.contact.sliding

    def publish(self, box: Mailbox, stamp: float) -> None:
        """Publish the payload with the run time ``stamp`` [s]."""
        self.o["stamp"][0] = stamp
        box.write(self.out)


def serve(
    core: PlantCore,
    state_box: Mailbox,
    cmd_box: Mailbox | None,
    control: np.ndarray,
    t0: float,
    phase: float,
    on_idle: Callable[[float], None] | None = None,
) -> None:
    """Step ``core`` in real time until ``control[0]`` is set (the physics' loop).

    At run time ``(n + phase) · dt`` it reads the newest command from ``cmd_box`` (if given),
    steps, and publishes; when it wakes late it steps as many periods as it owes. ``on_idle``,
    if given, is called with the next step's deadline instead of sleeping (the CAN emulator
    answers frames there). ``control[1]`` counts late steps (more than a period late).
    """
    dt = core.scenario.dt
    cmd = np.zeros(COMMAND.size)
    while control[0] == 0.0:
        deadline = t0 + (core.n + phase) * dt
        if on_idle is not None:
            on_idle(deadline)
            if perf_counter() < deadline:
                continue
        else:
            sleep_until(deadline)
        now = perf_counter() - t0
        if cmd_box is not None:
            cmd_box.read(cmd)
            core.take_command(cmd)
        owed = math.floor(now / dt - phase) + 1 - core.n
        if owed > 1:
            control[1] += 1
        stepped = False
        for _ in range(max(1, owed)):
            stepped = core.step(now) or stepped
        if not stepped:
            time.sleep(dt)  # past the end of the scenario: hold the last state
        core.publish(state_box, perf_counter() - t0)


class PhysicsRunner:
    """Runs :func:`serve` in a thread or a forked process, with mailboxes in shared memory.

    Args:
        core: the plant core.
        backend: ``thread`` or ``process``.
        phase: when in each period the plant steps [fraction of the period].
        scheduler, priority, cpu: scheduling of the physics (:func:`try_realtime`); under
            SCHED_FIFO without a ``cpu`` it is pinned to the first allowed CPU (the control loop
            takes the last).
    """

    def __init__(
        self,
        core: PlantCore,
        backend: str,
        phase: float,
        scheduler: str = "other",
        priority: int = 79,
        cpu: int | None = None,
    ) -> None:
        if backend not in ("thread", "process"):
            raise ValueError(f"sim backend {backend!r} (expected 'thread' or 'process')")
        self.core = core
        self.backend = backend
        self.phase = phase
        self.scheduler, self.priority, self.cpu = scheduler, priority, cpu
        self.scheduling: dict[str, object] = {}
        n_state, n_cmd = STATE.size + 1, COMMAND.size + 1
        self._mem = mmap.mmap(-1, 8 * (n_state + n_cmd + 5))  # anonymous, MAP_SHARED
        arr = np.frombuffer(self._mem, dtype=np.float64)
        self.state_box = Mailbox(STATE, arr[:n_state])
        self.cmd_box = Mailbox(COMMAND, arr[n_state : n_state + n_cmd])
        self.control = arr[n_state + n_cmd :]
        self._thread: threading.Thread | None = None
        self._pid: int | None = None

    def open(self, timeout: float = 5.0) -> None:
        """Reset the plant, publish its first state, start the thread or process and wait until
        it is ready (it then waits for :meth:`start`)."""
        self.core.warm_up()
        self.core.reset()
        self.core.publish(self.state_box, 0.0)
        self.control[:] = 0.0
        args = (self.core, self.state_box, self.cmd_box, self.control, self.phase)
        if self.backend == "thread":
            self._thread = threading.Thread(
                target=self._main, args=args, name="srlvic-physics", daemon=True
            )
            self._thread.start()
        else:
            gc.collect()
            gc.freeze()  # fewer pages copied on write after the fork (reference counts)
            pid = os.fork()
            if pid == 0:  # the child: physics only, then leave without the parent's cleanup
                code = 0
                try:
                    gc.disable()
                    die_with_parent()
                    signal.signal(signal.SIGINT, signal.SIG_IGN)
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    self._main(*args)
                except BaseException:
                    code = 1
                finally:
                    os._exit(code)
            self._pid = pid
        end = perf_counter() + timeout
        while self.control[2] == 0.0:
            if perf_counter() > end:
                self.stop()
                raise RuntimeError(
                    f"the simulated robot's physics did not start within {timeout} s"
                )
            time.sleep(1e-3)
        self.scheduling = {"scheduler": "SCHED_FIFO" if self.control[3] else "SCHED_OTHER"}

    def start(self, t0: float) -> None:
        """Step from ``t0 + phase · dt`` on (``t0``: the run's clock origin, perf_counter)."""
        self.control[4] = t0

    def _main(self, *args: object) -> None:
        got: dict[str, object] = {"scheduler": "SCHED_OTHER"}
        try:
            got = try_realtime(self.scheduler, self.priority, self.cpu, default_cpu=0)
        except PermissionError:  # 'fifo' not permitted: reported as SCHED_OTHER
            pass
        control = args[3]
        control[3] = 1.0 if got["scheduler"] == "SCHED_FIFO" else 0.0  # type: ignore[index]
        control[2] = 1.0  # type: ignore[index]  # ready
        while control[4] == 0.0 and control[0] == 0.0:  # type: ignore[index]
            time.sleep(1e-4)
        core, state_box, cmd_box, _, phase = args
        serve(core, state_box, cmd_box, control, float(control[4]), phase)  # type: ignore[index, arg-type]

    @property
    def late_steps(self) -> int:
        """Physics periods that started more than a period late."""
        return int(self.control[1])

    def stop(self) -> None:
        """Stop stepping and wait for the thread or process."""
        self.control[0] = 1.0
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._pid is not None:
            try:
                os.waitpid(self._pid, 0)
            except ChildProcessError:
                pass
            self._pid = None


class StateView:
    """The host's snapshot of a state mailbox, refreshed once per tick (:meth:`refresh`)."""

    def __init__(self, box: Mailbox) -> None:
        self.box = box
        self.snap = np.zeros(STATE.size)
        self.v = STATE.views(self.snap)
        self.seq = -1.0

    def refresh(self) -> float:
        """Copy the newest published state; returns its sequence number."""
        self.seq = self.box.read(self.snap)
        return self.seq

    @property
    def stamp(self) -> float:
        """Run time of the snapshot's publication [s]."""
        return float(self.snap[0])


__all__ = [
    "COMMAND",
    "STATE",
    "Layout",
    "Mailbox",
    "PhysicsRunner",
    "PlantCore",
    "StateView",
    "serve",
    "write_command",
]
