"""The fault matrix: faults × controllers × recordings, each cell judged against its clean run.

Every cell runs one controller on one recording with one fault (:mod:`srlvic.sim.faults`) and
the safety supervisor (re-arming, so that a run can show recovery), and the same run without the
fault (the *clean* run: same recording, controller, supervisor and seed). A cell is **stable**
when the faulted run is

- **finite**: every true quantity of the log (joint state, torques, forces, foot, frame);
- **within its stops**: no joint beyond its limits by more than :data:`STOP_MARGIN` (2°);
- **force-bounded**: its largest vertical foot force at most :data:`FORCE_BOUND` (2) times the
  clean run's;
- **recovered**: from :data:`RECOVERY_DELAY` (1 s) after the fault's window closed to the end of
  the run, the tracking error of each joint exceeds the clean run's at the same tick by less
  than :data:`RECOVERY_TOLERANCE` (5°). (The clean error itself reaches 10–14° at the knee in
  swing on the default design, so the criterion is the excess over it; at least
  :data:`MIN_CHECK_SPAN` of run must remain to judge it.)

Other numbers of a cell: torque-limit violations (ticks with an applied torque beyond a motor's
limit), the largest applied torque, the supervisor's trips, the time from the fault's onset
until the torque at every joint the host still reaches is at most :data:`SAFE_TORQUE` under a
safe stop or a controller fault (``None`` when neither happened), and the change of the peak
foot force and of the tracking RMSE over the window and the second after it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import TypeAdapter

from srlvic.control.supervisor import SupervisorParams
from srlvic.errors import ConfigError
from srlvic.sim.faults import Fault, MotorSilent
from srlvic.sim.runner import RunLog

STOP_MARGIN = math.radians(2.0)
"""How far beyond its limit a joint may go in a stable run [rad]."""
FORCE_BOUND = 2.0
"""Largest vertical foot force of a stable run, relative to its clean run's [-]."""
RECOVERY_DELAY = 1.0
"""Time after the fault within which the tracking error must be back [s]."""
RECOVERY_TOLERANCE = math.radians(5.0)
"""Largest excess of the tracking error over the clean run's once recovered [rad]."""
MIN_CHECK_SPAN = 0.25
"""Shortest span of run after the recovery delay that can tell recovery [s]."""
SAFE_TORQUE = 0.5
"""Torque at or below which a joint counts as stopped [N·m]."""
DEFAULT_ONSET = 2.5
"""Start of every fault of the default matrix [s] (the reference estimator has settled)."""
DEFAULT_DURATION = 6.5
"""Run length of the matrix [s]: room for a one-stride ground step and the recovery check. A
cell whose window closes too late for that check (a kerb on a slow walk) runs, with its clean
twin, as long as :func:`needed_ticks` says."""
REARM_AFTER = SupervisorParams().zero_torque_time
"""The supervisor re-arms after this long without a failed check in the matrix [s]: its own
zero-torque time (50 ms, 2.5 × the longest watchdog timeout), so a safe stop ends as soon as its
zero-torque phase is over and every check has passed for as long (a robot keeps the latch
instead). The ramp after it is the supervisor's ``rearm_ramp`` (0.2 s)."""
PLACED_AT_TOUCHDOWN: dict[str, float] = {"torso_jolt": 0.0, "phase_ST_before_touchdown": 0.1}
"""Rows of the default matrix that :func:`run_case` places on the clean run's first touchdown
at or after their start, this long before it [s]: the stumble at touchdown, and the phase
source answering ST for the last 100 ms of a swing (the hip would go towards HI before the
impact)."""
TRUTH_FIELDS = ("q", "v", "tau", "grf", "f_int", "foot", "base")
"""Log fields that must stay finite (what the plant did, not what a faulty sensor said)."""

_FAULT = TypeAdapter(Fault)


def default_faults(at: float = DEFAULT_ONSET) -> tuple[Any, ...]:
    """The rows of the default matrix (``label`` names a row). Each opens at the first
    touchdown at or after ``at`` [s], when the SRL takes the load, except the ground steps (the
    first swing after ``at``) and the rows of :data:`PLACED_AT_TOUCHDOWN` (:func:`run_case`
    moves them to that touchdown of the clean run: a jolt is applied to the recording before
    the run, and a window that closes at a touchdown cannot wait for it)."""
    rows: list[dict[str, Any]] = [
        {"kind": "encoder_noise", "duration": 0.5},
        {"kind": "encoder_quantisation", "duration": 0.5, "bits": 8},
        {"kind": "encoder_stuck", "duration": 0.2, "joint": "knee"},
        {"kind": "encoder_jump", "duration": 0.2, "joint": "knee", "jump": 0.1},
        {"kind": "imu_bias", "duration": 0.5},
        {"kind": "imu_noise", "duration": 0.5},
        {"kind": "imu_dropout", "duration": 0.2},
        {"kind": "force_offset", "duration": 0.5, "bias": 30.0},
        {"kind": "force_noise", "duration": 0.5},
        {"kind": "force_saturation", "duration": 0.5, "limit": 50.0},
        {"kind": "force_loss", "duration": 0.2},
        {"kind": "non_finite", "duration": 0.02, "label": "nan_encoder"},
        {"kind": "non_finite", "duration": 0.02, "channel": "force", "label": "nan_force"},
        {"kind": "delay_spike", "duration": 0.2, "ticks": 1, "label": "delay_1"},
        {"kind": "delay_spike", "duration": 0.2, "ticks": 5, "label": "delay_5"},
        {"kind": "delay_spike", "duration": 0.2, "ticks": 10, "label": "delay_10"},
        {"kind": "dropped_ticks", "duration": 0.005, "label": "dropped_5"},
        {"kind": "dropped_ticks", "duration": 0.02, "label": "dropped_20"},
        {"kind": "dropped_ticks", "duration": 0.05, "label": "dropped_50"},
        {"kind": "motor_silent", "duration": 0.2, "joint": "hip", "label": "silent_hip"},
        {"kind": "motor_silent", "duration": 0.2, "joint": "knee", "label": "silent_knee"},
        {"kind": "motor_partial", "duration": 0.5, "joint": "hip", "label": "partial_hip"},
        {"kind": "torso_jolt", "duration": 0.2},
        {"kind": "ground_step", "duration": 3.0, "height": -0.03, "label": "hole_3cm"},
        {"kind": "ground_step", "duration": 3.0, "height": 0.03, "label": "kerb_3cm"},
        {
            "kind": "phase_wrong",
            "duration": 0.1,
            "phase": "ST",
            "label": "phase_ST_at_touchdown",
        },
        {
            "kind": "phase_wrong",
            "duration": 0.1,
            "phase": "SW",
            "after": 0.15,
            "label": "phase_SW_in_stance",
        },
        {
            "kind": "phase_wrong",
            "duration": 0.1,
            "phase": "ST",
            "label": "phase_ST_before_touchdown",
        },
    ]
    out = []
    for r in rows:
        placed = r["kind"] == "ground_step" or r.get("label", r["kind"]) in PLACED_AT_TOUCHDOWN
        trig = {} if placed else {"trigger": "touchdown"}
        out.append(_FAULT.validate_python({"start": at, **trig, **r}))
    return tuple(out)


@dataclass
class Cell:
    """One cell of the matrix (:meth:`to_json` gives the documented fields)."""

    fault: str
    controller: str
    gait: str
    stable: bool
    limit_violations: int
    max_abs_torque_Nm: float
    trips: int
    time_to_safe_ms: float | None
    peak_force_change: float
    rmse_change_deg: float
    reasons: list[str] = field(default_factory=list)
    """Why not stable (empty when stable); also ``not applied`` for a fault that never acted."""
    trip_causes: list[str] = field(default_factory=list)
    """``cause:channel`` of each trip."""
    onset_s: float | None = None
    end_s: float | None = None
    recovery_s: float | None = None
    """From the window's end until the excess tracking error stays under the tolerance [s]."""
    max_excess_deg: float = math.nan
    """Largest excess tracking error over the clean run, from the window's onset on [deg]."""
    notes: list[str] = field(default_factory=list)
    """What else is worth knowing (e.g. trips of the clean run itself)."""
    hip_K_max: float = math.nan
    """Largest hip stiffness in use in the window and on the tick it closes [N·m/rad]."""
    hip_K_max_clean: float = math.nan
    """The same over the clean run [N·m/rad]."""
    guard_rejections: int = 0
    """Ticks on which the stability guard changed the schedule's candidate (whole run)."""

    def to_json(self) -> dict[str, Any]:
        """The cell as ``srlvic faults --json`` prints it (a number that is not finite, from a
        run that diverged, as ``null``)."""
        return {
            "fault": self.fault,
            "controller": self.controller,
            "gait": self.gait,
            "stable": self.stable,
            "limit_violations": self.limit_violations,
            "max_abs_torque_Nm": _finite(self.max_abs_torque_Nm),
            "trips": self.trips,
            "time_to_safe_ms": _finite(self.time_to_safe_ms),
            "peak_force_change": _finite(self.peak_force_change),
            "rmse_change_deg": _finite(self.rmse_change_deg),
        }


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def cell_details(cell: Cell) -> dict[str, Any]:
    """Every field of ``cell`` (``srlvic faults --details``; not finite → ``None``)."""
    from dataclasses import asdict

    return {k: _finite(v) if isinstance(v, float) else v for k, v in asdict(cell).items()}


def _window(run: RunLog) -> tuple[float | None, float | None]:
    wins = run.meta.get("injected", [])
    if not wins:
        return None, None
    onsets = [w["onset_s"] for w in wins]
    if any(o is None for o in onsets):
        return None, None
    ends = [w["end_s"] for w in wins]
    return min(onsets), (None if any(e is None for e in ends) else max(ends))


def _time_to_safe(run: RunLog, i0: int, silent: set[int]) -> float | None:
    """[ms] from tick ``i0`` to the end of the first period at a safe torque (see the module)."""
    guard = run["safe_stop"][i0:] | run["fault"][i0:]
    if not guard.any():
        return None
    reach = [j for j in range(2) if j not in silent]
    low = np.all(np.abs(run["tau"][i0:, reach]) <= SAFE_TORQUE, axis=1)
    hits = np.flatnonzero(guard & low)
    if hits.size == 0:
        return None
    return float((hits[0] + 1) * run.dt * 1e3)


def judge(
    clean: RunLog,
    run: RunLog,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    torque_limits: np.ndarray,
    fault: Any,
    gait: str,
) -> Cell:
    """The cell of ``run`` (with ``fault``) against its ``clean`` twin (see the module)."""
    n = min(clean.n, run.n)
    cell = _whole_run_cell(run, n, torque_limits, fault, gait)
    reasons = _whole_run_reasons(clean, run, n, q_lower, q_upper, cell.limit_violations)
    if cell.onset_s is None:
        cell.reasons = ["not applied", *reasons]
    else:
        i0 = round(cell.onset_s / run.dt)
        cell.time_to_safe_ms = _time_to_safe(run, i0, _silent_joints(fault))
        reasons += _judge_from_onset(cell, clean, run, n, i0)
        cell.reasons = reasons
    cell.stable = not reasons
    return cell


def _whole_run_cell(run: RunLog, n: int, torque_limits: np.ndarray, fault: Any, gait: str) -> Cell:
    """The cell with the numbers of the run's first ``n`` ticks and its fault window (stable
    until judged; the numbers from the onset on still at their defaults)."""
    onset, end = _window(run)
    tau = run["tau"][:n]
    over = np.abs(tau) > torque_limits * (1.0 + 1e-9) + 1e-9
    return Cell(
        fault=fault.name,
        controller=run.controller,
        gait=gait,
        stable=True,
        limit_violations=int(np.count_nonzero(over.any(axis=1))),
        max_abs_torque_Nm=float(np.max(np.abs(tau))),
        trips=len(run.meta.get("trips", [])),
        time_to_safe_ms=None,
        peak_force_change=0.0,
        rmse_change_deg=0.0,
        trip_causes=[f"{t['cause']}:{t['channel']}" for t in run.meta.get("trips", [])],
        guard_rejections=int(np.count_nonzero(~run["guard_ok"][:n])),
        onset_s=onset,
        end_s=end,
    )


def _whole_run_reasons(
    clean: RunLog,
    run: RunLog,
    n: int,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    limit_violations: int,
) -> list[str]:
    """Why the run's first ``n`` ticks are not stable: not finite, a joint beyond its stop
    (``q_lower``, ``q_upper`` [rad]), the foot force against the clean run's, torque limits."""
    reasons: list[str] = []
    if not all(np.all(np.isfinite(run[k][:n])) for k in TRUTH_FIELDS):
        reasons.append("not finite")
    q = run["q"][:n]
    beyond = np.maximum(q_lower - q, q - q_upper).max()
    if beyond > STOP_MARGIN:
        reasons.append(f"a joint {math.degrees(beyond):.1f}° beyond its stop")
    f_run, f_clean = run["grf"][:n, 2], clean["grf"][:n, 2]
    if f_run.max() > FORCE_BOUND * max(f_clean.max(), 1.0):
        reasons.append(f"foot force {f_run.max():.0f} N > {FORCE_BOUND:g} × clean")
    if limit_violations:
        reasons.append(f"{limit_violations} ticks beyond a torque limit")
    return reasons


def _silent_joints(fault: Any) -> set[int]:
    """Indices (0 hip, 1 knee) of the joints a :class:`MotorSilent` fault silences (none for
    another fault)."""
    silent = set()
    if isinstance(fault, MotorSilent):
        silent = {j for j, name in enumerate(("hip", "knee")) if fault.joint in ("both", name)}
    return silent


def _tracking_error(log: RunLog, n: int) -> np.ndarray:
    """|q − q_d| of each joint over the first ``n`` ticks [rad]."""
    return np.abs(log["q"][:n] - log["q_d"][:n])


def _judge_from_onset(cell: Cell, clean: RunLog, run: RunLog, n: int, i0: int) -> list[str]:
    """Fill in the cell's numbers from the onset (tick ``i0``) on: excess tracking error,
    recovery, changes over the window and the second after it, hip stiffness; the reasons they
    give for instability."""
    e_run, e_clean = _tracking_error(run, n), _tracking_error(clean, n)
    excess = np.max(e_run - e_clean, axis=1)
    cell.max_excess_deg = float(np.degrees(np.nanmax(excess[i0:]))) if i0 < n else math.nan
    if cell.end_s is None:
        return ["the fault still acts at the end of the run"]
    dt = run.dt
    i_end = round(cell.end_s / dt)
    i_chk = math.ceil((cell.end_s + RECOVERY_DELAY) / dt - 1e-9)
    cell.recovery_s = _recovery_time(excess, i_end, dt)
    reasons = _recovery_reasons(excess, n, i_chk, dt)
    j1 = min(n, i_chk)
    cell.peak_force_change = _peak_force_change(clean, run, n, i0, j1)
    cell.rmse_change_deg = _rmse_change_deg(e_run, e_clean, i0, j1)
    k1 = min(n, i_end + 1)  # the window and the tick it closes on (a touchdown, say)
    if k1 > i0:
        cell.hip_K_max = float(np.max(run["K"][i0:k1]))
        cell.hip_K_max_clean = float(np.max(clean["K"][i0:k1]))
    return reasons


def _recovery_time(excess: np.ndarray, i_end: int, dt: float) -> float:
    """[s] from the window's end (tick ``i_end``, ticks of ``dt`` [s]) until the excess
    tracking error [rad] stays under :data:`RECOVERY_TOLERANCE`."""
    bad = np.flatnonzero(~(excess[i_end:] < RECOVERY_TOLERANCE))
    return float((bad[-1] + 1) * dt) if bad.size else 0.0


def _recovery_reasons(excess: np.ndarray, n: int, i_chk: int, dt: float) -> list[str]:
    """Why the run has not recovered from tick ``i_chk`` (:data:`RECOVERY_DELAY` after the
    window) to its end (``n`` ticks of ``dt`` [s]); ``excess`` is the excess error [rad]."""
    if n - i_chk < MIN_CHECK_SPAN / dt:
        return ["the run ends before recovery can be judged"]
    if not np.all(excess[i_chk:] < RECOVERY_TOLERANCE):
        worst = math.degrees(float(np.nanmax(excess[i_chk:])))
        return [f"tracking error {worst:.1f}° above clean 1 s after the fault"]
    return []


def _peak_force_change(clean: RunLog, run: RunLog, n: int, i0: int, j1: int) -> float:
    """Relative change [-] of the peak vertical foot force over ticks ``i0`` … ``j1`` − 1 from
    the clean run's (0 when the clean peak is at most 1 N)."""
    f_run, f_clean = run["grf"][:n, 2], clean["grf"][:n, 2]
    fr, fc = f_run[i0:j1].max(initial=0.0), f_clean[i0:j1].max(initial=0.0)
    return float((fr - fc) / fc) if fc > 1.0 else 0.0


def _rmse_change_deg(e_run: np.ndarray, e_clean: np.ndarray, i0: int, j1: int) -> float:
    """Change [deg] of the tracking RMSE over ticks ``i0`` … ``j1`` − 1 from the clean run's
    (errors ``e_run``, ``e_clean`` in [rad])."""
    rr = math.sqrt(float(np.mean(e_run[i0:j1] ** 2))) if j1 > i0 else 0.0
    rc = math.sqrt(float(np.mean(e_clean[i0:j1] ** 2))) if j1 > i0 else 0.0
    return math.degrees(rr - rc)


# -- running the matrix ----------------------------------------------------------------------
@dataclass(frozen=True)
class GaitCase:
    """One recording of the matrix: its name and its ``[gait]`` settings."""

    name: str
    settings: dict[str, Any]


def gait_cases(gaits: Sequence[str]) -> list[GaitCase]:
    """The recordings ``--gait`` names: ``normative`` (the bundled gait), ``shared`` (every walk
    of the shared folder), or a file."""
    from srlvic.gait.shared import shared_gait_dir, shared_walk_files, walk_settings

    out: list[GaitCase] = []
    for g in gaits or ["normative"]:
        if g == "normative":
            out.append(GaitCase("normative", {}))
        elif g == "shared":
            files = shared_walk_files()
            if not files:
                raise ConfigError(
                    f"--gait shared: no shared gait recordings at {shared_gait_dir()} "
                    "(set SRLVIC_SHARED_GAIT)"
                )
            out += [GaitCase(p.name, walk_settings(p)) for p in files]
        else:
            p = Path(g)
            if not p.is_file():
                raise ConfigError(f"--gait {g}: no such file")
            out.append(GaitCase(p.name, walk_settings(p)))
    return out


@dataclass(frozen=True)
class MatrixTask:
    """The matrix on one recording (what a worker process runs)."""

    config_path: str | None
    overrides: dict[str, Any]
    case: GaitCase
    faults: tuple[Any, ...]
    controllers: tuple[str, ...]
    duration: float
    at_touchdown: dict[str, float] = field(default_factory=dict)
    """Faults (by name) to move to the clean run's first touchdown at or after their start,
    this long before it [s] (:data:`PLACED_AT_TOUCHDOWN` for the default matrix)."""


def first_touchdown(log: RunLog, after: float) -> float:
    """Time of the first touchdown (true contact) at or after ``after`` [s] (``after`` itself
    when there is none)."""
    c = log["contact"].astype(np.int8)
    td = np.flatnonzero(np.diff(c) == 1) + 1
    td = td[td * log.dt >= after - 0.5 * log.dt]
    return float(td[0] * log.dt) if td.size else after


def needed_ticks(run: RunLog) -> int:
    """Ticks a run needs so that its recovery can be judged: its fault window's end, then
    :data:`RECOVERY_DELAY` and twice :data:`MIN_CHECK_SPAN` (0 when no window closed)."""
    _, end = _window(run)
    if end is None:
        return 0
    return math.ceil((end + RECOVERY_DELAY + 2.0 * MIN_CHECK_SPAN) / run.dt - 1e-9)


def run_case(task: MatrixTask, progress: Callable[[str], None] | None = None) -> list[Cell]:
    """Every cell of one recording: per controller the clean run, then one run per fault."""
    from srlvic.experiment.assemble import make_controller, prepare
    from srlvic.experiment.config import load_config, merge_dicts
    from srlvic.sim.runner import simulate

    extra = {"gait": task.case.settings, "faults": [], "simulation": {"duration": task.duration}}
    cfg = load_config(task.config_path, merge_dicts(task.overrides, extra))
    prepared = prepare(cfg)
    sc = prepared.scenario
    n = min(sc.n_ticks, round(task.duration / sc.dt))
    model = sc.srl_model
    seed = cfg.simulation.seed
    cells = []
    for kind in task.controllers:
        ctrl = make_controller(cfg, prepared.controller_model, kind)
        clean = simulate(sc, ctrl, seed=seed, n_ticks=n)
        longer = {n: clean}  # clean runs by length: a late window lengthens its cell's runs
        for f in task.faults:
            if f.name in task.at_touchdown:
                lead = task.at_touchdown[f.name]
                f = f.replace(start=max(0.0, first_touchdown(clean, f.start) - lead))
            faulted = replace(sc, faults=(f,))
            run = simulate(faulted, ctrl, seed=seed, n_ticks=n)
            n_cell = min(sc.n_ticks, max(n, needed_ticks(run)))
            if n_cell > n:
                if n_cell not in longer:
                    longer[n_cell] = simulate(sc, ctrl, seed=seed, n_ticks=n_cell)
                run = simulate(faulted, ctrl, seed=seed, n_ticks=n_cell)
            cell = judge(
                longer[n_cell],
                run,
                model.q_lower,
                model.q_upper,
                model.torque_limits,
                f,
                task.case.name,
            )
            cell.notes += [
                f"the clean run tripped: {t['cause']} {t['channel']} at {t['t']:.3f} s"
                for t in clean.meta.get("trips", [])
            ]
            cells.append(cell)
            if progress is not None:
                progress(f"{task.case.name} {kind} {f.name}")
    return cells


def run_matrix(
    tasks: Sequence[MatrixTask],
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
) -> list[Cell]:
    """Every task's cells (``jobs`` > 1: recordings in parallel worker processes)."""
    if jobs <= 1 or len(tasks) <= 1:
        out: list[Cell] = []
        for t in tasks:
            out += run_case(t, progress)
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    results: list[list[Cell]] = [[] for _ in tasks]
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
        futures = {ex.submit(run_case, t): k for k, t in enumerate(tasks)}
        for fut in futures:
            k = futures[fut]
            results[k] = fut.result()
            if progress is not None:
                progress(f"{tasks[k].case.name}: {len(results[k])} cells")
    return [c for cells in results for c in cells]


def matrix_json(cells: Sequence[Cell]) -> dict[str, Any]:
    """``srlvic faults --json``: the cells and the summary."""
    return {
        "cells": [c.to_json() for c in cells],
        "summary": {
            "cells": len(cells),
            "unstable": sum(1 for c in cells if not c.stable),
            "limit_violations": sum(c.limit_violations for c in cells),
        },
    }


def _range(xs: list[float], fmt: str) -> str:
    if not xs:
        return "–"
    lo, hi = min(xs), max(xs)
    return format(lo, fmt) if lo == hi else f"{lo:{fmt}} … {hi:{fmt}}"


def _k_max(cells: Sequence[Cell]) -> str:
    k = [c.hip_K_max for c in cells if math.isfinite(c.hip_K_max)]
    kc = [c.hip_K_max_clean for c in cells if math.isfinite(c.hip_K_max_clean)]
    return f"{max(k):.0f} ({max(kc):.0f})" if k and kc else "–"


def matrix_rows(cells: Sequence[Cell]) -> list[dict[str, str]]:
    """One row per fault × controller, over the recordings (for the text and Markdown tables)."""
    groups: dict[tuple[str, str], list[Cell]] = {}
    for c in cells:
        groups.setdefault((c.fault, c.controller), []).append(c)
    rows = []
    for (fault, ctrl), cs in groups.items():
        by_cause: dict[str, set[str]] = {}
        for c in cs:
            for x in c.trip_causes:
                cause, _, channel = x.partition(":")
                by_cause.setdefault(cause, set()).add(channel)
        causes = [f"{k} ({' '.join(sorted(v))})" for k, v in sorted(by_cause.items())]
        tts = [c.time_to_safe_ms for c in cs if c.time_to_safe_ms is not None]
        rows.append(
            {
                "fault": fault,
                "controller": ctrl,
                "stable": f"{sum(c.stable for c in cs)}/{len(cs)}",
                "limit violations": str(sum(c.limit_violations for c in cs)),
                "max |τ| N·m": f"{max(c.max_abs_torque_Nm for c in cs):.1f}",
                "trips": ", ".join(causes) or "–",
                "time to safe ms": _range(tts, ".0f"),
                "peak force Δ": _range([c.peak_force_change for c in cs], "+.2f"),
                "RMSE Δ °": _range([c.rmse_change_deg for c in cs], "+.2f"),
                "excess error °": f"{max(c.max_excess_deg for c in cs):.1f}",
                "recovery s": f"{max((c.recovery_s or 0.0) for c in cs):.2f}",
                "hip K in window (clean) N·m/rad": _k_max(cs),
                "guard rejections": str(sum(c.guard_rejections for c in cs)),
                "notes": "; ".join(sorted({r for c in cs for r in c.reasons + c.notes})),
            }
        )
    return rows


def matrix_markdown(cells: Sequence[Cell]) -> str:
    """The matrix as a Markdown table, with its summary line and the unstable cells."""
    rows = matrix_rows(cells)
    if not rows:
        return "(no cells)\n"
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(r[c] for c in cols) + " |" for r in rows]
    summary = matrix_json(cells)["summary"]
    gaits = sorted({c.gait for c in cells})
    out += [
        "",
        f"{summary['cells']} cells on {len(gaits)} recording(s): {summary['unstable']} unstable, "
        f"{summary['limit_violations']} torque-limit violations.",
    ]
    bad = [c for c in cells if not c.stable]
    if bad:
        out += ["", "Unstable cells:", ""]
        out += [f"- {c.gait} / {c.controller} / {c.fault}: {'; '.join(c.reasons)}" for c in bad]
    return "\n".join(out) + "\n"


__all__ = [
    "DEFAULT_DURATION",
    "DEFAULT_ONSET",
    "FORCE_BOUND",
    "PLACED_AT_TOUCHDOWN",
    "REARM_AFTER",
    "RECOVERY_DELAY",
    "RECOVERY_TOLERANCE",
    "SAFE_TORQUE",
    "STOP_MARGIN",
    "Cell",
    "GaitCase",
    "MatrixTask",
    "cell_details",
    "default_faults",
    "first_touchdown",
    "gait_cases",
    "judge",
    "matrix_json",
    "matrix_markdown",
    "matrix_rows",
    "run_case",
    "run_matrix",
]
