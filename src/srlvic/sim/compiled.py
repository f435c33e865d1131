"""The closed loop compiled (numba): sensors → controller → phase source → plant → log, over a run.

:func:`srlvic.sim.runner.simulate` (Python objects, tick by tick) is the reference and the
runtime's API; this module runs the same loop in one compiled call per chunk of ticks, for one run
(:func:`run`) or many in parallel over cores (:func:`run_many`, ``numba.prange``). Both plants are
covered — the ideal one (:func:`srlvic.sim.kernel.plant_steps`) and the hardware one
(:func:`srlvic.sim.hardware_kernel.control_period`, with the controller's MIT command) — with the
compiled controller (:mod:`srlvic.control.compiled`) and the rule, constant or network phase
source (:data:`srlvic.learn.network.network_tick`).

**Random streams.** The sensors draw from the run's ``numpy.random.Generator`` exactly what
:class:`srlvic.sim.sensors.Sensors` draws, in the same order (per tick 15 standard normals when any
noise is on, then one uniform when dropout is on): :func:`draw` fills a chunk of ticks ahead with
numba's implementation of the same generator, which is NumPy's bit for bit; the loop then reads
them. The readings (quantisation, noise, offset, dropout, delay line) are those of ``Sensors``.

**What runs.** :func:`pack` turns a scenario, a controller and a seed into a :class:`Packed` run
(plain arrays: the plant's configuration and state vectors, the torso trajectory, the reference,
the sensors', controller's and network's vectors, the log), or raises :class:`NotCompiled` saying
why the configuration is not covered (:func:`why_not`): a model the closed-form kernels do not
cover (a user URDF), a phase source that exists only in Python, a controller on Pinocchio.

**Log.** One float64 matrix per run, a row per tick, columns :data:`COLUMNS` (the fields of
:data:`srlvic.sim.runner.LOG_FIELDS` except time and reference, which the runner fills).

**Cache.** The loop functions are cached on disk by numba; their cache key includes a fingerprint
of the source of every module they compile in (:data:`FINGERPRINT`), so that editing a kernel
elsewhere recompiles the loop instead of loading a stale one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
import numpy.typing as npt
from numba import prange

from srlvic import numba_cache  # first: the cache stamp of every compiled source
from srlvic.control import compiled as cc
from srlvic.errors import ConfigError
from srlvic.learn.network import NetworkPhaseSource, network_tick
from srlvic.model import closed_form
from srlvic.sim import hardware_kernel as hk
from srlvic.sim import kernel as pk
from srlvic.sim.hardware import HardwarePlant
from srlvic.sim.plant import plant_config
from srlvic.sim.scenario import python_only
from srlvic.sim.sensors import _read

Array = npt.NDArray[np.float64]

MEAS_SIZE = 25
"""A measurement row: ``t, q_s(2), v_s(2), q_b(7), v_b(6), a_b(6), f_foot``."""
N_NOISE = 15
"""Standard normals a noisy sensor reading draws."""

# -- sensor configuration vector ---------------------------------------------------------------------
SC_QUANTUM, SC_NOISY, SC_OFFSET, SC_DROPOUT, SC_DELAY = 0, 1, 2, 3, 4
SC_SIG = 5  # (15) noise levels in the order of the draws
SC_SIZE = SC_SIG + N_NOISE

PLANT_IDEAL, PLANT_HARDWARE = 0, 1

COLUMNS: dict[str, tuple[int, int]] = {
    "q": (0, 2),
    "v": (2, 2),
    "tau": (4, 2),
    "grf": (6, 3),
    "f_int": (9, 3),
    "foot": (12, 3),
    "f_meas": (15, 1),
    "phase": (16, 1),
    "K": (17, 1),
    "B": (18, 1),
    "K_cand": (19, 1),
    "B_cand": (20, 1),
    "K_e": (21, 1),
    "guard_ok": (22, 1),
    "contact": (23, 1),
    "sliding": (24, 1),
    "saturated": (25, 2),
    "fault": (27, 1),
    "z_user": (28, 1),
    "strap": (29, 3),
    "twist": (32, 2),
    "base": (34, 7),
}
"""Log matrix columns: field → (first column, columns)."""
N_COLUMNS = 41

CHUNK = 4096
"""Ticks per compiled call when nothing asks for progress (the noise is drawn this far ahead)."""


def _fingerprint() -> int:
    """A number from the hash of srlvic's compiled sources (:mod:`srlvic.numba_cache`)."""
    return int(numba_cache.sources_hash()[:14], 16) + 1


FINGERPRINT = _fingerprint()
"""Fingerprint of the kernels' sources, part of the cached loop's key (never 0)."""


class NotCompiled(ConfigError):
    """The configuration is not covered by the compiled loop (the message says why)."""


# ==================================================================================================
# Compiled parts
# ==================================================================================================
@numba.njit(cache=True)
def draw(rng: Any, noise: Array, unif: Array, n: int, noisy: bool, dropout: bool) -> None:
    """The sensors' draws of ``n`` ticks from ``rng``, in the order :class:`Sensors` draws them:
    per tick 15 standard normals into ``noise[i]`` (when ``noisy``), then a uniform into
    ``unif[i]`` (when ``dropout``)."""
    for i in range(n):
        if noisy:
            for j in range(N_NOISE):
                noise[i, j] = rng.standard_normal()
        if dropout:
            unif[i] = rng.random()


@numba.njit(cache=True)
def _sense(
    scfg: Array,
    sst: Array,
    ring: Array,
    noise: Array,
    u: float,
    t: float,
    q_s: Array,
    v_s: Array,
    q_b: Array,
    v_b: Array,
    a_b: Array,
    f: float,
    out: Array,
) -> None:
    """:meth:`srlvic.sim.sensors.Sensors.measure` into the measurement row ``out``."""
    delay = int(scfg[SC_DELAY])
    count = int(sst[0])
    m = ring[count % (delay + 1)] if delay else out
    m[0] = t
    noisy = scfg[SC_NOISY] != 0.0
    _read(
        scfg[SC_QUANTUM], noisy, q_s, v_s, q_b, v_b, a_b, noise, scfg[SC_SIG : SC_SIG + N_NOISE],
        m[1:3], m[3:5], m[5:12], m[12:18], m[18:24],
    )  # fmt: skip
    m[24] = f + noise[2] + scfg[SC_OFFSET] if noisy else f + scfg[SC_OFFSET]
    dropout = scfg[SC_DROPOUT]
    if dropout > 0.0 and u < dropout:
        for j in range(1, 5):
            m[j] = math.nan
        m[24] = math.nan
    if delay:
        old = count - delay
        src = ring[old % (delay + 1)] if old > 0 else ring[0]
        for j in range(MEAS_SIZE):
            out[j] = src[j]
        sst[0] = count + 1


@numba.njit(cache=True)
def _controller(
    cp: Array,
    ccfg: Array,
    cst: Array,
    nbuf: Array,
    nmeta: npt.NDArray[np.int64],
    meas: Array,
    qd: Array,
    vd: Array,
    ad: Array,
) -> None:
    """:meth:`HybridController.compute` with its phase source: the torque into ``cst``."""
    if not cc.measurement_ok(meas, qd, vd, ad):
        cc.fault(cst)
        return
    kind = int(ccfg[cc.C_PHASE])
    if kind == cc.PHASE_RULE:
        phase = cc.rule_phase(ccfg, cst, meas[24], ccfg[cc.C_DT])
    elif kind == cc.PHASE_NETWORK:
        phase = network_tick(nbuf, nmeta, qd, vd, meas[1:3], meas[3:5], meas[24])
    else:
        phase = int(ccfg[cc.C_CONST])
    cc.control_law(cp, ccfg, cst, phase, meas, qd, vd, ad)


@numba.njit(cache=True)
def _log_controller(row: Array, cst: Array) -> None:
    row[16] = cst[cc.S_I_PHASE]
    row[17] = cst[cc.S_I_K]
    row[18] = cst[cc.S_I_B]
    row[19] = cst[cc.S_I_KC]
    row[20] = cst[cc.S_I_BC]
    row[21] = cst[cc.S_I_KE]
    row[22] = cst[cc.S_I_OK]
    row[27] = cst[cc.S_I_FAULT]


@numba.njit(cache=True)
def _tick_ideal(
    i: int, dt: float, pp: Array, cfg: Array, st: Array, tq: Array, tv: Array, ta: Array,
    scfg: Array, sst: Array, sring: Array, noise: Array, u: float, cp: Array, ccfg: Array,
    cst: Array, nbuf: Array, nmeta: npt.NDArray[np.int64], q_d: Array, v_d: Array, a_d: Array,
    row: Array, meas: Array, tau: Array,
) -> int:  # fmt: skip
    """One tick of :func:`srlvic.sim.runner.simulate` on the ideal plant."""
    k = int(st[pk.ST_K])
    q, v = st[pk.ST_Q : pk.ST_Q + 2], st[pk.ST_V : pk.ST_V + 2]
    f = st[pk.ST_F : pk.ST_F + 3]
    _sense(scfg, sst, sring, noise, u, i * dt, q, v, tq[k], tv[k], ta[k], f[2], meas)
    for j in range(7):
        row[34 + j] = tq[k, j]
    _controller(cp, ccfg, cst, nbuf, nmeta, meas, q_d[i], v_d[i], a_d[i])
    km = min(k, tq.shape[0] - 1)
    closed_form.mount_force(
        pp, tq[km], tv[km], ta[km], q, v, st[pk.ST_A : pk.ST_A + 2], f, row[9:12]
    )
    row[0], row[1], row[2], row[3] = q[0], q[1], v[0], v[1]
    for j in range(3):
        row[6 + j] = f[j]
        row[12 + j] = st[pk.ST_FOOT + j]
    row[15] = meas[24]
    _log_controller(row, cst)
    row[23] = st[pk.ST_IN_CONTACT]
    row[24] = st[pk.ST_SLIDING]
    tau[0] = cst[cc.S_TAU]
    tau[1] = cst[cc.S_TAU + 1]
    if pk.plant_steps(pp, cfg, tq, tv, ta, tau, st):
        return -1
    row[25] = cst[cc.S_I_SAT]  # the controller clips at the motor limits before the plant
    row[26] = cst[cc.S_I_SAT + 1]
    row[4] = st[pk.ST_TAU]
    row[5] = st[pk.ST_TAU + 1]
    return 0


@numba.njit(cache=False)
def _tick_hardware(
    i: int, dt: float, pp: Array, cfg: Array, st: Array, ring: Array, queue: Array, work: Array,
    tq: Array, tv: Array, ta: Array, scfg: Array, sst: Array, sring: Array, noise: Array,
    u: float, cp: Array, ccfg: Array, cst: Array, nbuf: Array, nmeta: npt.NDArray[np.int64],
    q_d: Array, v_d: Array, a_d: Array, row: Array, meas: Array, tau: Array, cmd: Array,
) -> int:  # fmt: skip
    """One tick of :func:`srlvic.sim.runner.simulate` on the hardware plant (drive replies and
    the torso IMU on the user's trunk sensed; the MIT command sent)."""
    _sense(
        scfg, sst, sring, noise, u, i * dt, st[hk.S_Q_REPLY : hk.S_Q_REPLY + 2],
        st[hk.S_V_REPLY : hk.S_V_REPLY + 2], st[hk.S_QT : hk.S_QT + 7], st[hk.S_VT : hk.S_VT + 6],
        st[hk.S_AT : hk.S_AT + 6], st[hk.S_F + 2], meas,
    )  # fmt: skip
    for j in range(7):  # the frame's pose, where the plant moved it
        row[34 + j] = st[hk.S_QB + j]
    _controller(cp, ccfg, cst, nbuf, nmeta, meas, q_d[i], v_d[i], a_d[i])
    hk.interaction_force(pp, cfg, tq, tv, ta, st, row[9:12])
    row[0], row[1] = st[hk.S_Q], st[hk.S_Q + 1]
    row[2], row[3] = st[hk.S_V], st[hk.S_V + 1]
    for j in range(3):
        row[6 + j] = st[hk.S_F + j]
        row[12 + j] = st[hk.S_FOOT + j]
        row[29 + j] = st[hk.S_Y + 2 + j]
    row[15] = meas[24]
    _log_controller(row, cst)
    row[23] = st[hk.S_CONTACT]
    row[24] = st[hk.S_CONTACT + 2]
    row[28] = st[hk.S_Y]
    row[32] = st[hk.S_PHI] - st[hk.S_Q]
    row[33] = st[hk.S_PHI + 1] - st[hk.S_Q + 1]
    tau[0] = cst[cc.S_TAU]
    tau[1] = cst[cc.S_TAU + 1]
    for r in range(5):
        cmd[r, 0] = cst[cc.S_CMD + 2 * r]
        cmd[r, 1] = cst[cc.S_CMD + 2 * r + 1]
    if hk.control_period(pp, cfg, tq, tv, ta, st, ring, queue, work, tau, cmd):
        return -1
    for j in range(2):  # the controller's clip, or the drive's
        row[25 + j] = 1.0 if (cst[cc.S_I_SAT + j] != 0.0 or st[hk.S_SAT + j] != 0.0) else 0.0
    row[4] = st[hk.S_TAU]
    row[5] = st[hk.S_TAU + 1]
    return 0


def _make_ticks(fp: int) -> Any:
    """The loop over ticks of one run (``fp``: :data:`FINGERPRINT`, a closure variable, so part
    of numba's cache key)."""

    @numba.njit(cache=True)
    def run_ticks(
        i0: int, i1: int, j0: int, kind: int, dt: float, pp: Array, icfg: Array, ist: Array,
        hcfg: Array, hst: Array, ring: Array, queue: Array, work: Array, tq: Array, tv: Array,
        ta: Array, scfg: Array, sst: Array, sring: Array, noise: Array, unif: Array, cp: Array,
        ccfg: Array, cst: Array, nbuf: Array, nmeta: npt.NDArray[np.int64], q_d: Array,
        v_d: Array, a_d: Array, L: Array, meas: Array, tau: Array, cmd: Array,
    ) -> int:  # fmt: skip
        """Ticks ``i0 … i1 − 1`` of one run; the draws of tick ``i`` are row ``i − j0`` of
        ``noise``/``unif``. Returns the first tick not done (``i1``: all done)."""
        if fp == 0:
            return i0
        noisy = scfg[SC_NOISY] != 0.0
        drops = scfg[SC_DROPOUT] > 0.0
        for i in range(i0, i1):
            nrow = noise[i - j0] if noisy else noise[0]
            u = unif[i - j0] if drops else 1.0
            if kind == PLANT_IDEAL:
                s = _tick_ideal(
                    i, dt, pp, icfg, ist, tq, tv, ta, scfg, sst, sring, nrow, u, cp, ccfg, cst,
                    nbuf, nmeta, q_d, v_d, a_d, L[i], meas, tau,
                )  # fmt: skip
            else:
                s = _tick_hardware(
                    i, dt, pp, hcfg, hst, ring, queue, work, tq, tv, ta, scfg, sst, sring, nrow,
                    u, cp, ccfg, cst, nbuf, nmeta, q_d, v_d, a_d, L[i], meas, tau, cmd,
                )  # fmt: skip
            if s != 0:
                return i
        return i1

    return run_ticks


run_ticks = _make_ticks(FINGERPRINT)


def _make_batch(fp: int) -> Any:
    """The batch over runs (``fp`` as for :func:`_make_ticks`). It calls :data:`run_ticks` as a
    module global: numba's cache key hashes a closure's cell contents, and a dispatcher in a
    cell pickles differently in every process (the batch then recompiled on every start)."""

    @numba.njit(cache=True, parallel=True)
    def run_batch(
        i0: npt.NDArray[np.int64], i1: npt.NDArray[np.int64], j0: npt.NDArray[np.int64],
        kind: npt.NDArray[np.int64], dt: Array, pp: Array, icfg: Array, ist: Array, hcfg: Array,
        hst: Array, ring: Array, ring_n: npt.NDArray[np.int64], queue: Array,
        queue_n: npt.NDArray[np.int64], work: Array, t_off: npt.NDArray[np.int64],
        t_n: npt.NDArray[np.int64], tq: Array, tv: Array, ta: Array, scfg: Array, sst: Array,
        sring: Array, sring_n: npt.NDArray[np.int64], noise: Array, unif: Array, cp: Array,
        ccfg: Array, cst: Array, nbuf: Array, nb_off: npt.NDArray[np.int64],
        nb_n: npt.NDArray[np.int64], nmeta: npt.NDArray[np.int64], nm_off: npt.NDArray[np.int64],
        nm_n: npt.NDArray[np.int64], r_off: npt.NDArray[np.int64], q_d: Array, v_d: Array,
        a_d: Array, l_off: npt.NDArray[np.int64], L: Array, meas: Array, tau: Array, cmd: Array,
        done: npt.NDArray[np.int64], order: npt.NDArray[np.int64],
    ) -> None:  # fmt: skip
        """:func:`run_ticks` of the runs ``r = order[k]`` (their ticks ``i0[r] … i1[r] − 1``) in
        parallel (numba splits ``k`` evenly over the threads); the per-run arrays are rows of
        the 2-D ones or slices of the concatenated ones."""
        if fp == 0:
            return
        for k in prange(order.shape[0]):
            r = order[k]
            a, b = t_off[r], t_off[r] + t_n[r]
            ro, lo = r_off[r], l_off[r]
            n_ref = l_off[r + 1] - lo
            done[r] = run_ticks(
                i0[r], i1[r], j0[r], kind[r], dt[r], pp[r], icfg[r], ist[r], hcfg[r], hst[r],
                ring[r, : ring_n[r]], queue[r, : queue_n[r]], work[r], tq[a:b], tv[a:b], ta[a:b],
                scfg[r], sst[r], sring[r, : sring_n[r]], noise[r], unif[r], cp[r], ccfg[r],
                cst[r], nbuf[nb_off[r] : nb_off[r] + nb_n[r]],
                nmeta[nm_off[r] : nm_off[r] + nm_n[r]], q_d[ro : ro + n_ref],
                v_d[ro : ro + n_ref], a_d[ro : ro + n_ref], L[lo : lo + n_ref], meas[r], tau[r],
                cmd[r],
            )  # fmt: skip

    return run_batch


run_batch = _make_batch(FINGERPRINT)


# ==================================================================================================
# Python side: packing a run, running one or many
# ==================================================================================================
@dataclass
class Packed:
    """One run as the compiled loop reads it: plain arrays, and the run's random generator."""

    n: int
    """Ticks to run."""
    dt: float
    """Control period [s]."""
    kind: int
    """:data:`PLANT_IDEAL` or :data:`PLANT_HARDWARE`."""
    pp: Array
    """Closed-form parameters of the plant's model."""
    icfg: Array
    ist: Array
    """Ideal plant's configuration and state (zeros for the hardware plant)."""
    hcfg: Array
    hst: Array
    ring: Array
    queue: Array
    work: Array
    """Hardware plant's configuration, state, encoder ring, command queue, scratch."""
    tq: Array
    tv: Array
    ta: Array
    """Torso trajectory on the physics grid."""
    scfg: Array
    sst: Array
    sring: Array
    """Sensors: configuration, state (readings since reset), delay ring."""
    cp: Array
    ccfg: Array
    cst: Array
    """Controller: its model's parameters, configuration, state."""
    nbuf: Array
    nmeta: npt.NDArray[np.int64]
    """The network's arrays (one-element placeholders without a network)."""
    q_d: Array
    v_d: Array
    a_d: Array
    """Reference on the control grid (at least ``n`` rows)."""
    rng: np.random.Generator
    """The sensors' generator (seeded by the run's seed)."""
    L: Array = field(default_factory=lambda: np.zeros((0, N_COLUMNS)))
    """The log (``n`` × :data:`N_COLUMNS`)."""
    meas: Array = field(default_factory=lambda: np.zeros(MEAS_SIZE))
    """The last measurement the controller received."""
    tau: Array = field(default_factory=lambda: np.zeros(2))
    cmd: Array = field(default_factory=lambda: np.zeros((5, 2)))
    done: int = 0
    """Ticks run so far."""
    batch: Any = None
    """The :class:`Batch` stepping this run (set when it starts)."""

    @property
    def noisy(self) -> bool:
        return bool(self.scfg[SC_NOISY] != 0.0)

    @property
    def dropout(self) -> bool:
        return bool(self.scfg[SC_DROPOUT] > 0.0)


def _sensor_config(params: Any) -> Array:
    """The sensors' vector (as :class:`srlvic.sim.sensors.Sensors` derives its numbers)."""
    p = params
    c = np.zeros(SC_SIZE)
    c[SC_QUANTUM] = 2.0 * math.pi / (1 << p.encoder_bits) if p.encoder_bits > 0 else 0.0
    sig = np.array(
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
    c[SC_SIG:] = sig
    c[SC_NOISY] = 1.0 if np.any(sig > 0.0) else 0.0
    c[SC_OFFSET] = float(p.force_offset)
    c[SC_DROPOUT] = float(p.dropout)
    c[SC_DELAY] = p.delay_ticks
    return c


def why_not(scenario: Any, controller: Any) -> str | None:
    """``None`` when the compiled loop covers ``scenario`` (a :class:`srlvic.sim.runner.Scenario`)
    with ``controller``, else why not (one line)."""
    why = python_only(scenario)
    if why is not None:
        return why
    if closed_form.kernel_params(scenario.srl_model) is None:
        return "the plant's model is not the topology the closed-form kernels cover (a user URDF?)"
    why = cc.supported(controller)
    if why is not None:
        return why
    src = controller.phase_source
    if isinstance(src, NetworkPhaseSource):
        dt = controller.dt
        if dt != src.layout.dt and not math.isclose(dt, src.layout.dt, rel_tol=1e-9):
            return f"the network was trained for dt = {src.layout.dt} s, not {dt} s"
    return None


def pack(scenario: Any, controller: Any, seed: int, n_ticks: int) -> Packed:
    """The run of ``controller`` on ``scenario`` for ``n_ticks`` ticks with sensor seed ``seed``,
    reset as :func:`srlvic.sim.runner.simulate` resets it (the controller object is not used
    further: the compiled run carries its own copies of every state).

    Raises:
        NotCompiled: the compiled loop does not cover it (:func:`why_not`).
    """
    why = why_not(scenario, controller)
    if why is not None:
        raise NotCompiled(why)
    sc = scenario
    tq = np.ascontiguousarray(sc.torso.q_b, dtype=float)
    tv = np.ascontiguousarray(sc.torso.v_b, dtype=float)
    ta = np.ascontiguousarray(sc.torso.a_b, dtype=float)
    q_d, v_d, a_d = (np.ascontiguousarray(x, dtype=float) for x in (sc.q_d, sc.v_d, sc.a_d))
    pp = closed_form.kernel_params(sc.srl_model)
    assert pp is not None
    icfg = np.zeros(pk.CONFIG_SIZE)
    ist = pk.new_state()
    hcfg = np.zeros(hk.CONFIG_SIZE)
    hst = np.zeros(hk.STATE_SIZE)
    ring, queue, work = np.zeros((1, 2)), np.zeros((1, hk.QUEUE_ROW)), np.zeros(130)
    if sc.hardware.ideal:
        kind = PLANT_IDEAL
        if abs(sc.torso.dt - sc.plant.dt_physics) > 1e-12:
            raise ValueError(
                f"torso trajectory step {sc.torso.dt} s differs from dt_physics "
                f"{sc.plant.dt_physics} s"
            )
        icfg = plant_config(sc.srl_model, sc.plant, sc.ground)
        pk.reset_state(ist, 0, sc.plant.dt_physics, q_d[0], v_d[0])
        pk.plant_evaluate(pp, icfg, tq, tv, ta, ist)
    else:
        kind = PLANT_HARDWARE
        plant = HardwarePlant(
            sc.srl_model, sc.torso, sc.hardware, sc.ground, sc.plant, backend="pinocchio"
        )
        hp = closed_form.kernel_params(plant.model)
        if hp is None:
            raise NotCompiled("the hardware plant's model is not covered by the kernels")
        kh = hk.KernelHardware(plant, hp)
        y0, yd0 = plant._initial_body(None, None)
        kh.reset(q_d[0], v_d[0], 0, y0, yd0)
        pp, hcfg, hst, ring, queue, work = kh.p, kh.cfg, kh.st, kh.ring, kh.queue, kh.work
        tq, tv, ta = kh.tq, kh.tv, kh.ta
    # only the rows the run reads (views, not copies): a batch concatenates what it is given
    sub = sc.plant.substeps if kind == PLANT_IDEAL else int(hcfg[hk.H_NSUB])
    rows = min(tq.shape[0], int(n_ticks) * sub + 2)
    tq, tv, ta = tq[:rows], tv[:rows], ta[:rows]
    q_d, v_d, a_d = q_d[: n_ticks + 1], v_d[: n_ticks + 1], a_d[: n_ticks + 1]
    cp, ccfg, cst = cc.pack(controller)
    src = controller.phase_source
    if isinstance(src, NetworkPhaseSource):
        nbuf, nmeta = src.kernel_arrays()
    else:
        nbuf, nmeta = np.zeros(1), np.zeros(1, dtype=np.int64)
    scfg = _sensor_config(sc.sensors)
    d = int(scfg[SC_DELAY])
    return Packed(
        n=int(n_ticks), dt=float(sc.dt), kind=kind, pp=pp, icfg=icfg, ist=ist, hcfg=hcfg,
        hst=hst, ring=ring, queue=queue, work=work, tq=tq, tv=tv, ta=ta, scfg=scfg,
        sst=np.zeros(1), sring=np.zeros((d + 1, MEAS_SIZE)), cp=cp, ccfg=ccfg, cst=cst,
        nbuf=nbuf, nmeta=nmeta, q_d=q_d, v_d=v_d, a_d=a_d, rng=np.random.default_rng(seed),
        L=np.zeros((int(n_ticks), N_COLUMNS)),
    )  # fmt: skip


def advance(run: Packed, n: int) -> int:
    """Run the next ``n`` ticks of ``run`` (at most to its end); returns the ticks run so far.

    Raises:
        IndexError: the torso trajectory is shorter than the simulated time.
    """
    if run.batch is None:
        run.batch = Batch([run])
    run.batch.advance(n)
    return run.done


def run(
    packed: Packed, progress: Callable[[int], None] | None = None, progress_every: int = 1000
) -> Packed:
    """Run ``packed`` to its end (``progress`` called with the ticks done every
    ``progress_every`` ticks, as :func:`srlvic.sim.runner.simulate` calls it)."""
    every = max(1, int(progress_every)) if progress is not None else CHUNK
    while packed.done < packed.n:
        done = advance(packed, every - packed.done % every)
        if progress is not None and done % every == 0:
            progress(done)
    if packed.batch is not None and len(packed.batch.runs) == 1:
        packed.batch.release()
    return packed


def _stack(runs: Sequence[Packed], name: str, rows: int | None = None) -> Array:
    items = [getattr(r, name) for r in runs]
    if rows is None:
        return np.stack(items)
    shape = (len(items), rows, *items[0].shape[1:])
    out = np.zeros(shape, dtype=items[0].dtype)
    for j, x in enumerate(items):
        out[j, : x.shape[0]] = x
    return out


def _concat(
    runs: Sequence[Packed], name: str, share: bool = False
) -> tuple[Any, npt.NDArray[np.int64], Any]:
    """The arrays ``name`` of ``runs`` one after the other, their offsets and lengths; with
    ``share`` (arrays the kernel only reads) a single one is used as it is, not copied."""
    items = [getattr(r, name) for r in runs]
    n = np.array([x.shape[0] for x in items], dtype=np.int64)
    off = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
    if share and len(items) == 1:
        return np.ascontiguousarray(items[0]), off, n
    return np.ascontiguousarray(np.concatenate(items)), off, n


def _flatten(runs: Sequence[Packed]) -> dict[str, Any]:
    a: dict[str, Any] = {}
    a["kind"] = np.array([r.kind for r in runs], dtype=np.int64)
    a["dt"] = np.array([r.dt for r in runs])
    for name in ("pp", "icfg", "ist", "hcfg", "hst", "work", "scfg", "sst", "cp", "ccfg",
                 "cst", "meas", "tau", "cmd"):  # fmt: skip
        a[name] = _stack(runs, name)
    for name in ("ring", "queue", "sring"):
        n = np.array([getattr(r, name).shape[0] for r in runs], dtype=np.int64)
        a[name] = _stack(runs, name, int(n.max()))
        a[name + "_n"] = n
    # one copy of each distinct torso trajectory: runs of one scenario read the same memory
    # (each through its own view of the rows it needs), so they share the longest view
    seen: dict[tuple[int, ...], int] = {}
    parts: list[Packed] = []
    index = []
    for r in runs:
        key = tuple(
            v for x in (r.tq, r.tv, r.ta) for v in (x.__array_interface__["data"][0], *x.strides)
        )
        if key not in seen:
            seen[key] = len(parts)
            parts.append(r)
        elif r.tq.shape[0] > parts[seen[key]].tq.shape[0]:
            parts[seen[key]] = r
        index.append(seen[key])
    for name in ("tq", "tv", "ta"):  # (a 120 s torso at 10 kHz: 182 MB, not copied)
        a[name], off, _ = _concat(parts, name, share=True)
    a["t_off"] = off[np.array(index)].astype(np.int64)
    a["t_n"] = np.array([r.tq.shape[0] for r in runs], dtype=np.int64)
    a["nbuf"], nb_off, a["nb_n"] = _concat(runs, "nbuf")
    a["nb_off"] = nb_off[:-1].copy()
    a["nmeta"], nm_off, a["nm_n"] = _concat(runs, "nmeta")
    a["nm_off"] = nm_off[:-1].copy()
    n = np.array([r.n for r in runs], dtype=np.int64)
    off = np.concatenate([[0], np.cumsum(n)]).astype(np.int64)
    a["r_off"] = off[:-1].copy()
    a["l_off"] = off
    for name in ("q_d", "v_d", "a_d"):
        a[name] = np.ascontiguousarray(np.concatenate([getattr(r, name)[: r.n] for r in runs]))
    a["L"] = np.zeros((int(off[-1]), N_COLUMNS))
    return a


class Batch:
    """Runs stepped together by :data:`run_batch`: their arrays stacked (per-run rows) or
    concatenated (with offsets) once; each :class:`Packed` then sees its own rows as views
    (its state, log, last measurement), so it can be read or changed between calls. A run
    already under way (another batch's) goes on from where it is."""

    def __init__(self, runs: Sequence[Packed]) -> None:
        self.runs = list(runs)
        if not self.runs:
            raise ValueError("a batch needs at least one run")
        a = _flatten(self.runs)
        self.arrays = a
        self.n = np.array([r.n for r in self.runs], dtype=np.int64)
        self.done = np.array([r.done for r in self.runs], dtype=np.int64)
        lo = a["l_off"]
        for j, r in enumerate(self.runs):  # a run under way goes on where it is
            a["L"][lo[j] : lo[j] + r.done] = r.L[: r.done]
        for j, r in enumerate(self.runs):  # the runs' arrays become views of the batch's
            for name in ("ist", "hst", "sst", "cst", "ccfg", "meas", "tau", "cmd", "work"):
                setattr(r, name, a[name][j])
            r.L = a["L"][lo[j] : lo[j + 1]]
            r.batch = self
        noisy = any(r.noisy for r in self.runs)
        drops = any(r.dropout for r in self.runs)
        self._m = 0
        self._noisy, self._drops = noisy, drops
        self._noise = np.zeros((len(self.runs), 1, N_NOISE))
        self._unif = np.ones((len(self.runs), 1))

    def release(self) -> None:
        """Unlink this batch from its runs, so that reference counting frees it (and its copies
        of the torso trajectories) once nothing else holds it: a run and its batch refer to
        each other, a cycle only Python's cyclic collector would break, late, while a study's
        runs pile up. The runs keep their state and logs (views of the batch's arrays); a
        released run advanced again starts a batch of its own, from where it is."""
        for r in self.runs:
            if r.batch is self:
                r.batch = None
        self.runs = []

    def _buffers(self, m: int) -> tuple[Array, Array]:
        if m > self._m:
            R = len(self.runs)
            self._noise = np.zeros((R, m if self._noisy else 1, N_NOISE))
            self._unif = np.ones((R, m if self._drops else 1))
            self._m = m
        return self._noise, self._unif

    def advance(
        self, n: int, threads: int | None = None, only: npt.NDArray[np.int64] | None = None
    ) -> None:
        """Every run's (``only``: these runs') next ``n`` ticks (at most to its end), in one
        compiled call.

        Raises:
            IndexError: a torso trajectory is shorter than its run's simulated time.
            RuntimeError: the batch was released (:meth:`release`); advance its runs instead.
        """
        if not self.runs:
            raise RuntimeError("this batch was released: advance its runs (compiled.advance)")
        a = self.arrays
        i0 = self.done.copy()
        i1 = np.minimum(self.n, i0 + max(0, int(n)))
        if only is not None:
            held = np.ones(i0.shape[0], dtype=bool)
            held[only] = False
            i1[held] = i0[held]
        order = np.flatnonzero(i1 > i0).astype(np.int64)
        if not np.any(i1 > i0):
            return
        noise, unif = self._buffers(int(np.max(i1 - i0)))
        for r, pr in enumerate(self.runs):
            k = int(i1[r] - i0[r])
            if k > 0 and (pr.noisy or pr.dropout):
                draw(pr.rng, noise[r], unif[r], k, pr.noisy, pr.dropout)
        j0 = i0 - 0  # the draws of run r's tick i are row i − i0[r]
        done = np.zeros_like(i0)
        old = numba.get_num_threads()
        if threads is not None:
            numba.set_num_threads(_threads(threads))
        try:
            run_batch(
                i0, i1, j0, a["kind"], a["dt"], a["pp"], a["icfg"], a["ist"], a["hcfg"],
                a["hst"], a["ring"], a["ring_n"], a["queue"], a["queue_n"], a["work"], a["t_off"],
                a["t_n"], a["tq"], a["tv"], a["ta"], a["scfg"], a["sst"], a["sring"],
                a["sring_n"], noise, unif, a["cp"], a["ccfg"], a["cst"], a["nbuf"], a["nb_off"],
                a["nb_n"], a["nmeta"], a["nm_off"], a["nm_n"], a["r_off"], a["q_d"], a["v_d"],
                a["a_d"], a["l_off"], a["L"], a["meas"], a["tau"], a["cmd"], done, order,
            )  # fmt: skip
        finally:
            numba.set_num_threads(old)
        done[i1 == i0] = i0[i1 == i0]  # the runs held (or at their end) stay where they were
        self.done = done
        for r, pr in enumerate(self.runs):
            pr.done = int(done[r])
        bad = np.flatnonzero(done < i1)
        if bad.size:
            raise IndexError(
                f"run {int(bad[0])}: the torso trajectory is shorter than the simulated time"
            )


def run_many(
    runs: Sequence[Packed],
    chunk: int = CHUNK,
    threads: int | None = None,
    progress: Callable[[npt.NDArray[np.int64]], None] | None = None,
) -> list[Packed]:
    """Run every run of ``runs`` to its end in compiled calls parallel over runs (``numba.prange``
    on ``threads`` threads, default numba's), ``chunk`` ticks of each per call; each run's log
    ends up in its :attr:`Packed.L`. ``progress(done)`` after each chunk (ticks done per run)."""
    runs = list(runs)
    if not runs:
        return runs
    batch = Batch(runs)
    width = _threads(threads)
    while np.any(batch.done < batch.n):
        batch.advance(chunk, threads, turn(batch.done, batch.n, width))
        if progress is not None:
            progress(batch.done.copy())
    batch.release()
    return runs


def _threads(threads: int | None) -> int:
    """``threads`` held to 1 … numba's thread count (``None``: the number now in use)."""
    most = int(getattr(numba.config, "NUMBA_NUM_THREADS", 1))
    return max(1, min(int(threads), most)) if threads is not None else numba.get_num_threads()


def turn(done: npt.NDArray[np.int64], n: npt.NDArray[np.int64], threads: int) -> Any:
    """The runs to advance in the next call of :func:`run_many` (``None``: every unfinished
    one). When the unfinished runs do not fill the threads evenly (3 runs on 2 cores), only
    the ``threads`` runs furthest behind go on, one per thread, so that no core waits while
    another steps two runs: 3 equal runs on 2 cores take 1.5 run-times, not 2."""
    left = np.flatnonzero(done < n)
    if left.size <= threads or left.size % threads == 0:
        return None
    behind = left[np.argsort(done[left], kind="stable")]
    return np.sort(behind[:threads]).astype(np.int64)


__all__ = [
    "CHUNK",
    "COLUMNS",
    "FINGERPRINT",
    "MEAS_SIZE",
    "N_COLUMNS",
    "Batch",
    "NotCompiled",
    "Packed",
    "advance",
    "draw",
    "pack",
    "run",
    "run_many",
    "turn",
    "why_not",
]
