"""The whole benchmark: every measurement in order, pinned to one core, into one document."""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from srlvic.experiment.bench.anchors import PDGains, mujoco_anchor, pinocchio_anchor
from srlvic.experiment.bench.machine import (
    BUDGETS,
    SCHEMA,
    Budget,
    _load,
    _timer_overhead_ns,
    latency_stats,
    machine,
)
from srlvic.experiment.bench.measure import (
    batched,
    closed_loop,
    compile_time,
    controllers,
    default_prepared,
    end_to_end,
    measurement_stream,
    phase_source_latency,
    phase_source_name,
    plant_latency,
    synthetic_contact,
    tick_latency,
)
from srlvic.experiment.bench.report import evaluate_targets, ratios
from srlvic.experiment.bench.responsive import cli_startup, runtime_loop

Array = npt.NDArray[np.float64]


# ==================================================================================================
# The whole benchmark
# ==================================================================================================
def _pin(cpu: int | None) -> tuple[set[int] | None, int | None]:
    """Pin this process to one core (default: the last allowed); returns the old affinity."""
    if not hasattr(os, "sched_setaffinity"):
        return None, None
    old = set(os.sched_getaffinity(0))
    core = max(old) if cpu is None else int(cpu)
    if core not in old:
        raise ValueError(f"--cpu {core}: not among the allowed cores {sorted(old)}")
    os.sched_setaffinity(0, {core})
    return old, core


def _phase_mix(log: Any) -> dict[str, float]:
    counts = np.bincount(np.asarray(log["phase"], dtype=np.int64), minlength=3)[:3]
    total = max(1, int(counts.sum()))
    return {name: float(c) / total for name, c in zip(("SW", "CM", "ST"), counts, strict=True)}


def _closed_figures(log: Any, n: int, dt: float, wall: float, cpu_s: float) -> dict[str, Any]:
    """A closed-loop run's speed (``n`` ticks of ``dt`` [s] in ``wall`` / ``cpu_s`` [s]) and
    what it exercised."""
    sim_s = n * dt
    return {
        "sim_s": sim_s,
        "wall_s": wall,
        "cpu_s": cpu_s,
        "rtf": sim_s / wall,
        "rtf_cpu": sim_s / cpu_s if cpu_s > 0 else None,
        "us_per_tick": wall / n * 1e6,
        "phase_mix": _phase_mix(log),
        "contact_fraction": float(np.mean(log["contact"])),
    }


def run(
    budget: Budget | str = "full",
    cpu: int | None = None,
    e2e: bool = True,
    cold: bool = False,
    anchors: bool = True,
    say: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the benchmark and return its document (see :data:`SCHEMA`)."""
    b = BUDGETS[budget] if isinstance(budget, str) else budget
    note = say or (lambda _msg: None)
    doc: dict[str, Any] = {
        "schema": SCHEMA,
        "timestamp": datetime.now(UTC).isoformat(timespec="seconds"),
        "budget": asdict(b),
        "load_before": _load(),
    }
    doc["machine"] = machine()  # before pinning: the cores the process was given
    old_affinity, core = _pin(cpu)
    try:
        doc["machine"]["pinned_core"] = core
        _measure(doc, b, e2e, cold, anchors, note, old_affinity)
    finally:
        if old_affinity is not None:
            os.sched_setaffinity(0, old_affinity)
    doc["load_after"] = _load()
    doc["targets"] = evaluate_targets(doc)
    return doc


MAIN_PROFILE = "ideal"
"""Hardware profile of the main section: the plant the anchors model, at their time step."""
BATCH_THREADS = 2
"""Threads (cores) of the batched-throughput figures."""


def _measure(
    doc: dict[str, Any],
    b: Budget,
    e2e: bool,
    cold: bool,
    anchors: bool,
    note: Callable[[str], None],
    all_cores: set[int] | None = None,
) -> None:
    """Every measurement, in order, into ``doc``."""
    prepared, n, doc["scenario"] = _prepare_main(b, note)
    sc, cfg = prepared.scenario, prepared.config
    seed = cfg.simulation.seed
    ctrls, doc["missing"] = controllers(prepared)
    doc["controllers"] = _describe(ctrls)
    overhead = _timer_overhead_ns()
    doc["timer_overhead_ns"] = overhead

    _warm_up(sc, ctrls, n, seed)
    closed, ticks, replay_log = _python_loops(sc, ctrls, n, seed, overhead, note)
    closed.update(_compiled_loops(sc, ctrls, n, seed, b.repeats, note))
    doc["closed_loop"] = closed
    doc["tick"] = ticks

    note("plant step")
    doc["plant"] = _plant(sc, np.ascontiguousarray(replay_log["tau"]), b, overhead)
    del replay_log
    if anchors:
        doc["anchors"] = _anchors(sc, cfg, n, b, note)
    if "vic" in ctrls:
        note(f"batched: {BATCH_THREADS} threads")
        with _cores(all_cores):
            doc["batched"] = {MAIN_PROFILE: batched(sc, [ctrls["vic"]], n, seed, BATCH_THREADS)}
    del prepared, ctrls
    doc["hardware"] = _hardware(b, anchors, note, all_cores)
    _responsive(doc, b, cold, note, all_cores)
    if e2e:
        doc["end_to_end"] = _end_to_end(b, cold, note, all_cores)
    doc["ratios"] = ratios(doc)


def _prepare_main(b: Budget, note: Callable[[str], None]) -> tuple[Any, int, dict[str, Any]]:
    """The default scenario on the main profile: ``(prepared, ticks to run, its description)``
    (times in s)."""
    note("preparing the default scenario (ideal profile)")
    t0 = time.perf_counter()
    # at least 5 s of gait: the link fit of the default configuration (shaping.preload) needs a
    # few strides (on 0.3 s it picks much longer links, whose inertia fails the static guard)
    prepared = default_prepared(max(b.duration, 5.0), MAIN_PROFILE)
    sc = prepared.scenario
    cfg = prepared.config
    n = min(sc.n_ticks, round(b.duration / sc.dt))
    scenario = {
        "profile": MAIN_PROFILE,
        "prepare_s": time.perf_counter() - t0,
        "dt_control_s": sc.dt,
        "dt_physics_s": cfg.plant.dt_physics,
        "substeps": sc.plant.substeps,
        "ticks": n,
        "duration_s": n * sc.dt,
        "gait": str(sc.meta.get("source")),
        "stride_time_s": sc.meta.get("stride_time_s"),
    }
    return prepared, n, scenario


def _describe(ctrls: dict[str, Any]) -> dict[str, Any]:
    """Each controller's kind, phase source and backend."""
    return {
        name: {"kind": c.kind, "phase_source": phase_source_name(c), "backend": c.backend}
        for name, c in ctrls.items()
    }


def _warm_up(sc: Any, ctrls: dict[str, Any], n: int, seed: int) -> None:
    """Load the compiled kernels and touch every path once (up to 200 ticks per controller)."""
    for c in ctrls.values():
        closed_loop(sc, c, min(n, 200), seed)


def _python_loops(
    sc: Any,
    ctrls: dict[str, Any],
    n: int,
    seed: int,
    overhead: float,
    note: Callable[[str], None],
) -> tuple[dict[str, Any], dict[str, Any], Any]:
    """Each controller's Python closed loop of ``n`` ticks, then its ticks timed on that run's
    stream (``overhead``: the timer's [ns]): ``(closed-loop figures, tick latencies, the log
    whose torques the plant step replays)`` — VIC's, or if VIC could not be built the last
    controller's."""
    closed: dict[str, Any] = {}
    ticks: dict[str, Any] = {}
    vic_log = None
    log = None
    for name, c in ctrls.items():
        note(f"closed loop {name}: {n * sc.dt:g} s")
        gc.collect()
        log, wall, cpu_s = closed_loop(sc, c, n, seed)
        closed[name] = _closed_figures(log, n, sc.dt, wall, cpu_s)
        note(f"control tick {name}: {n} ticks")
        meas, ref = measurement_stream(sc, log, seed)
        gc.collect()
        ticks[name] = _tick_figures(c, meas, ref, overhead)
        if name == "vic":
            vic_log = log
            stride = float(sc.meta.get("stride_time_s", float("nan")))
            ticks["vic_contact"] = _contact_ticks(c, meas, ref, stride, overhead)
        del meas, ref
    return closed, ticks, vic_log if vic_log is not None else log


def _tick_figures(c: Any, meas: Array, ref: Array, overhead: float) -> dict[str, Any]:
    """Latency of ``c``'s tick and of its phase source on its closed-loop stream [µs]
    (``overhead``: the timer's [ns])."""
    stats = latency_stats(tick_latency(c, meas, ref), overhead)
    stats["stream"] = "its closed-loop run"
    ps_ns, _ = phase_source_latency(c, meas, ref)
    stats["phase_source_median_us"] = latency_stats(ps_ns, overhead)["median_us"]
    return stats


def _contact_ticks(
    c: Any, meas: Array, ref: Array, stride: float, overhead: float
) -> dict[str, Any]:
    """As :func:`_tick_figures` on the stream with a synthetic foot force (``stride`` [s]), and
    how often the phase changes."""
    gc.collect()
    synth = synthetic_contact(meas, stride)
    stats = latency_stats(tick_latency(c, synth, ref), overhead)
    stats["stream"] = "its closed-loop run with a synthetic foot force (60 % stance)"
    ps_ns, stats["phase_changes"] = phase_source_latency(c, synth, ref)
    stats["phase_source_median_us"] = latency_stats(ps_ns, overhead)["median_us"]
    return stats


def _compiled_loops(
    sc: Any, ctrls: dict[str, Any], n: int, seed: int, repeats: int, note: Callable[[str], None]
) -> dict[str, Any]:
    """The compiled closed loop of each VIC variant (``n`` ticks, after a warm-up run), the
    fastest of ``repeats`` timed runs: ``{"<name>_compiled": figures}`` (``runs_wall_s``: every
    timed run's wall time [s])."""
    closed: dict[str, Any] = {}
    for name in [k for k in ("vic", "vic_rule", "vic_network") if k in ctrls]:
        c = ctrls[name]
        closed_loop(sc, c, min(n, 200), seed, "compiled")  # load the compiled loop
        note(f"closed loop {name}, compiled: {n * sc.dt:g} s × {repeats}")
        walls: list[float] = []
        best: dict[str, Any] = {}
        for _ in range(repeats):
            gc.collect()
            log, wall, cpu_s = closed_loop(sc, c, n, seed, "compiled")
            walls.append(wall)
            if wall == min(walls):  # only the fastest run's figures are kept, not its log
                best = {**_closed_figures(log, n, sc.dt, wall, cpu_s), "loop": log.meta["loop"]}
            del log
        closed[f"{name}_compiled"] = {**best, "runs_wall_s": walls}
    return closed


def _plant(sc: Any, taus: Array, b: Budget, overhead: float) -> dict[str, Any]:
    """The plant step replaying ``taus`` on each backend: latency per control period and per
    physics step [µs] (``overhead``: the timer's [ns])."""
    plant: dict[str, Any] = {}
    for backend, periods in (("kernel", None), ("pinocchio", b.pinocchio_periods)):
        gc.collect()
        stats = latency_stats(plant_latency(sc, taus, backend, periods), overhead)
        stats["per_physics_step_us"] = stats["median_us"] / sc.plant.substeps
        plant[backend] = stats
    return plant


def _anchors(sc: Any, cfg: Any, n: int, b: Budget, note: Callable[[str], None]) -> dict[str, Any]:
    """The bare Pinocchio and the MuJoCo anchors (``b.anchor_duration`` [s] of simulated time)
    and the PD gains they use."""
    gains = PDGains.from_config(cfg)
    m = min(n, round(b.anchor_duration / sc.dt))
    note(f"anchor: bare Pinocchio loop, {m * sc.dt:g} s × {b.repeats}")
    pin_anchor = _fastest(lambda: pinocchio_anchor(sc, gains, m), b.repeats)
    note(f"anchor: MuJoCo, {m * sc.dt:g} s × {b.repeats}")
    try:
        mj_anchor = _fastest(lambda: mujoco_anchor(sc, gains, m), b.repeats)
    except Exception as exc:  # a broken MuJoCo install must not stop the benchmark
        mj_anchor = {"available": False, "reason": f"{type(exc).__name__}: {exc}"}
    return {"pinocchio": pin_anchor, "mujoco": mj_anchor, "pd_gains": asdict(gains)}


def _fastest(anchor: Callable[[], dict[str, Any]], repeats: int) -> dict[str, Any]:
    """The fastest of ``repeats`` runs of ``anchor`` (by ``wall_s``), with every run's wall time
    in ``runs_wall_s``; an unavailable anchor's answer as it is."""
    runs = []
    for _ in range(repeats):
        gc.collect()
        res = anchor()
        if not res.get("available", False):
            return res
        runs.append(res)
    best = min(runs, key=lambda r: float(r["wall_s"]))
    return {**best, "runs_wall_s": [float(r["wall_s"]) for r in runs]}


def _responsive(
    doc: dict[str, Any],
    b: Budget,
    cold: bool,
    note: Callable[[str], None],
    all_cores: set[int] | None,
) -> None:
    """Into ``doc``: the compile time (``cold``), the CLI start-up times and the real-time
    runtime loop (``b.runtime_duration`` [s], if set)."""
    if cold:
        note("compile time: empty numba cache (child process)")
        doc["compile"] = compile_time()
    note("start-up: srlvic --help and an argument error (fresh interpreters)")
    doc["startup"] = cli_startup()
    if b.runtime_duration is not None:
        note(f"runtime: srlvic run --device sim, {b.runtime_duration:g} s in real time")
        with _cores(all_cores):  # the physics runs in its own process, on the other core
            doc["runtime"] = runtime_loop(b.runtime_duration)


def _end_to_end(
    b: Budget, cold: bool, note: Callable[[str], None], all_cores: set[int] | None
) -> dict[str, Any]:
    """The default ``srlvic simulate`` end to end with a warm numba cache (and a cold one if
    ``cold``), each on every core the process was given."""
    out: dict[str, Any] = {}
    for is_cold in [False, True] if cold else [False]:
        label = "cold" if is_cold else "warm"
        note(f"end to end: srlvic simulate ({label} numba cache)")
        with _cores(all_cores):  # as a user runs it: on every core it was given
            out[label] = end_to_end(b.e2e_duration, b.e2e_figures, cold=is_cold)
    return out


class _cores:
    """Inside the block the process may use ``cores`` (the batched figures), then pinned again."""

    def __init__(self, cores: set[int] | None) -> None:
        self.cores = cores
        self.old: set[int] | None = None

    def __enter__(self) -> None:
        if self.cores and hasattr(os, "sched_setaffinity"):
            self.old = set(os.sched_getaffinity(0))
            os.sched_setaffinity(0, self.cores)

    def __exit__(self, *exc: object) -> None:
        if self.old is not None:
            os.sched_setaffinity(0, self.old)


MECHANISMS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("no user model (torso follows the recording)", {"hardware": {"human": None}}),
    ("no strap (frame rigid on the torso)", {"hardware": {"strap": None}}),
    (
        "rigid transmissions (no spring, no backlash)",
        {
            "hardware": {
                j: {"transmission_stiffness": None, "backlash": 0.0} for j in ("hip", "knee")
            }
        },
    ),
    (
        "no friction",
        {
            "hardware": {
                j: {"coulomb_friction": 0.0, "viscous_friction": 0.0} for j in ("hip", "knee")
            }
        },
    ),
    ("ideal current loop", {"hardware": {j: {"current_bandwidth": None} for j in ("hip", "knee")}}),
    ("torque mode (host closes the loop)", {"hardware": {"drive": {"loop": "host"}}}),
    ("no MIT-field quantisation", {"hardware": {"drive": {"reply_quantisation": False}}}),
    ("no command latency", {"hardware": {"drive": {"command_latency": 0.0}}}),
)
"""Variants of the hardware profile, each without one mechanism (its cost: the difference)."""


def _hardware(
    b: Budget, anchors: bool, note: Callable[[str], None], all_cores: set[int] | None
) -> dict[str, Any]:
    """The default hardware profile: the Python and compiled closed loops, the MuJoCo anchor at
    its time step, the batched throughput and what each mechanism costs."""
    from srlvic.experiment.assemble import make_controller
    from srlvic.experiment.config import DEFAULT_PROFILE

    note(f"hardware profile {DEFAULT_PROFILE}: preparing")
    prepared = default_prepared(max(b.duration, 5.0))
    sc, cfg = prepared.scenario, prepared.config
    seed = cfg.simulation.seed
    n = min(sc.n_ticks, round(b.duration / sc.dt))
    n_py = min(n, round(min(b.duration, 5.0) / sc.dt))
    vic = make_controller(cfg, prepared.controller_model, "vic")
    out: dict[str, Any] = {
        "profile": DEFAULT_PROFILE,
        "dt_physics_s": cfg.plant.dt_physics,
        "substeps": sc.plant.substeps,
    }
    closed = _hardware_loops(sc, vic, n, n_py, seed, note)
    out["closed_loop"] = closed
    if anchors:
        mj = _hardware_anchor(sc, cfg, min(n, round(b.anchor_duration / sc.dt)), note)
        out["anchor_mujoco"] = mj
        if mj.get("available"):
            out["speed_vic_compiled_over_mujoco"] = closed["vic_compiled"]["rtf"] / mj["rtf"]
    note(f"hardware: batched, {BATCH_THREADS} threads")
    with _cores(all_cores):
        out["batched"] = batched(sc, [vic], n, seed, BATCH_THREADS)
    base = closed["vic_compiled"]["us_per_tick"]
    m = min(n, round(min(b.duration, 5.0) / sc.dt))
    out["mechanisms"] = _mechanism_costs(prepared, m, base, note)
    out["mechanisms_ref_us_per_tick"] = base
    return out


def _hardware_loops(
    sc: Any, vic: Any, n: int, n_py: int, seed: int, note: Callable[[str], None]
) -> dict[str, Any]:
    """VIC's Python (``n_py`` ticks) and compiled (``n`` ticks) closed loops on the hardware
    profile, after a compiled warm-up run: simulated, wall and CPU time [s], real-time factor
    and µs per tick."""
    closed_loop(sc, vic, min(n, 200), seed, "compiled")
    closed: dict[str, Any] = {}
    for name, loop, m in (("vic", "python", n_py), ("vic_compiled", "compiled", n)):
        note(f"hardware: closed loop {name}, {m * sc.dt:g} s")
        gc.collect()
        _, wall, cpu_s = closed_loop(sc, vic, m, seed, loop)
        closed[name] = {"sim_s": m * sc.dt, "wall_s": wall, "cpu_s": cpu_s,
                        "rtf": m * sc.dt / wall, "us_per_tick": wall / m * 1e6}  # fmt: skip
    return closed


def _hardware_anchor(sc: Any, cfg: Any, m: int, note: Callable[[str], None]) -> dict[str, Any]:
    """The MuJoCo anchor at the hardware's time step (``m`` ticks), or why it is unavailable."""
    note("hardware: MuJoCo anchor at the hardware's time step (rigid SRL)")
    try:
        return mujoco_anchor(sc, PDGains.from_config(cfg), m)
    except Exception as exc:
        return {"available": False, "reason": f"{type(exc).__name__}: {exc}"}


def _mechanism_costs(
    prepared: Any, m: int, base: float, note: Callable[[str], None]
) -> dict[str, Any]:
    """Compiled VIC (``m`` ticks) on each variant of :data:`MECHANISMS` and on the ideal plant
    at the same time step: µs per tick and what it saves over ``base`` [µs per tick]."""
    from srlvic.experiment.assemble import make_controller
    from srlvic.experiment.config import merge_dicts

    sc, cfg = prepared.scenario, prepared.config
    seed = cfg.simulation.seed
    costs: dict[str, Any] = {}
    data = cfg.to_dict()
    for label, over in MECHANISMS:
        note(f"hardware: variant {label}")
        try:
            vcfg = type(cfg).model_validate(merge_dicts(data, over))
            vsc = replace(sc, hardware=vcfg.hardware)
            c = make_controller(vcfg, prepared.controller_model, "vic")
            us = _compiled_us_per_tick(vsc, c, m, seed)
            costs[label] = {"us_per_tick": us, "saves_us_per_tick": base - us}
        except Exception as exc:  # a variant the profile cannot express: say so
            costs[label] = {"error": f"{type(exc).__name__}: {exc}"[:200]}
    ideal_cfg = _ideal_config(cfg, data)
    isc = replace(sc, hardware=ideal_cfg.hardware)
    c = make_controller(ideal_cfg, prepared.controller_model, "vic")
    us = _compiled_us_per_tick(isc, c, m, seed)
    costs["ideal plant at the same time step (all of it)"] = {
        "us_per_tick": us,
        "saves_us_per_tick": base - us,
    }
    return costs


def _ideal_config(cfg: Any, data: dict[str, Any]) -> Any:
    """``cfg`` (as ``data``, its dict) on the ideal plant at its physics time step."""
    from srlvic.experiment.config import merge_dicts

    return type(cfg).model_validate(
        merge_dicts(
            {k: v for k, v in data.items() if k != "hardware"},
            {"hardware": {"profile": "ideal"}, "plant": {"dt_physics": cfg.plant.dt_physics}},
        )
    )


def _compiled_us_per_tick(sc: Any, c: Any, m: int, seed: int) -> float:
    """Wall time per tick [µs] of ``c``'s compiled closed loop of ``m`` ticks, after a warm-up
    run of up to 100 ticks."""
    closed_loop(sc, c, min(m, 100), seed, "compiled")
    _, wall, _ = closed_loop(sc, c, m, seed, "compiled")
    return wall / m * 1e6


def default_out() -> Path:
    """Where the JSON goes by default: ``srlvic-bench/<time stamp>.json``."""
    return Path("srlvic-bench") / (time.strftime("%Y%m%d-%H%M%S") + ".json")
