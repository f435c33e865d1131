"""The paper's simulation study as a function: configuration → runs → summaries → results folder.

:func:`prepare` turns a configuration (and optionally an already loaded recording) into a
:class:`~srlvic.sim.runner.Scenario`; :func:`run_controllers` runs each controller on it. A run
given its :class:`RunInputs` (the files its configuration names, already read: the recording, a
calibration, a network) opens none of those files, and runs exactly as it would reading them;
:func:`write_results` writes the results folder atomically (into a temporary folder renamed at the
end, so an interrupted run never leaves a folder that looks complete).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from srlvic import __version__
from srlvic.control.hybrid import ControllerParams, HybridController
from srlvic.errors import ConfigError
from srlvic.experiment.config import Config, config_to_toml
from srlvic.experiment.metrics import summarize
from srlvic.gait.recording import GaitRecording
from srlvic.model.dynamics import SRLModel
from srlvic.sim.runner import LOG_FIELDS, RunLog, Scenario, column_names, simulate_many
from srlvic.sim.shaping import fit_link_scale, shape_reference
from srlvic.sim.torso import TorsoTrajectory

if TYPE_CHECKING:
    from srlvic.gait.reference.estimators import Calibration
    from srlvic.learn.network import ModelFile

FIT_SPAN_S = 10.0
RECORDING_STEP_S = 5e-4
"""Finest grid a walk is loaded on [s] (2 kHz: its content ends far below 1 kHz)."""
"""Shortest walk prepared for a run [s]: the SRL's fit to the subject uses its strides after the
reference estimator's first second."""

ProgressFn = Callable[[str, int, int], None]
"""Progress callback: ``(controller, ticks_done, ticks_total)``."""


class InputReadError(Exception):
    """Reading one of a run's inputs failed where it was read (e.g. on a study's driver).

    Stored in :class:`RunInputs` in place of the input and raised where the run uses it, so the
    run fails at the point (and with the error) it would reading the file itself.
    """

    def __init__(self, type_name: str, message: str, detail: str = "") -> None:
        super().__init__(type_name, message, detail)
        self.type_name = type_name
        """Class name of the original exception."""
        self.message = message
        """Its message."""
        self.detail = detail
        """Its traceback where it was raised."""

    def __str__(self) -> str:
        return self.message

    @classmethod
    def of(cls, exc: BaseException) -> InputReadError:
        """The record of ``exc`` (raised by the read just now)."""
        return cls(type(exc).__name__, str(exc), traceback.format_exc(limit=20))


@dataclass(frozen=True)
class RunInputs:
    """The files a configuration names, already read: a run given them opens none of them.

    ``None``: the run reads that file itself (if its configuration names one). Each may also be
    the :class:`InputReadError` of a read that failed. :func:`input_keys` says which inputs a
    configuration has, :func:`read_input` reads one.
    """

    gait: GaitRecording | InputReadError | None = None
    """``gait.file`` (and its events file) as read by :func:`srlvic.gait.config.load_source`,
    before it is looped and resampled to the run."""
    calibration: Calibration | InputReadError | None = None
    """``gait.calibration`` as read."""
    network: ModelFile | InputReadError | None = None
    """``controller.network`` as read (used by a VIC run with the network phase source)."""


INPUT_NAMES = ("gait", "calibration", "network")
"""Fields of :class:`RunInputs`."""


def input_keys(cfg: Config) -> dict[str, str]:
    """The inputs a run of ``cfg`` reads from files, by name: a text naming what is read (equal
    texts: the same content, read once)."""
    from srlvic.gait.config import source_key
    from srlvic.learn.phase_sources import uses_network

    keys: dict[str, str] = {}
    if cfg.gait.file is not None:
        keys["gait"] = source_key(cfg.gait)
    if cfg.gait.calibration is not None:
        keys["calibration"] = str(cfg.gait.calibration)
    network = cfg.controller.network
    if network is not None and any(
        uses_network(cfg.controller, k) for k in cfg.simulation.controllers
    ):
        keys["network"] = str(network)
    return keys


def read_input(cfg: Config, name: str) -> Any:
    """Read input ``name`` (one of :func:`input_keys`) of ``cfg`` as the run would, raising what
    it would raise."""
    from srlvic.gait.config import load_source
    from srlvic.gait.reference.estimators import load_calibration
    from srlvic.learn.network import load_model

    if name == "gait":
        return load_source(cfg.gait)
    if name == "calibration" and cfg.gait.calibration is not None:
        return load_calibration(cfg.gait.calibration)
    if name == "network" and cfg.controller.network is not None:
        return load_model(cfg.controller.network)
    raise ValueError(
        f"input {name!r}: not an input of this configuration ({', '.join(input_keys(cfg))})"
    )


def _given(value: Any) -> Any:
    """An input as given: raise the error of a read that failed."""
    if isinstance(value, InputReadError):
        raise value
    return value


@dataclass
class Prepared:
    """A scenario ready to run, with the recording and the models it came from."""

    recording: GaitRecording
    scenario: Scenario
    controller_model: SRLModel
    config: Config
    """The configuration as resolved for this scenario (e.g. the SRL fitted to the subject)."""


@dataclass
class Results:
    """Runs of one scenario: the logs and summaries per controller."""

    prepared: Prepared
    config: Config
    logs: dict[str, RunLog] = field(default_factory=dict)
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Simulated time of the runs [s]."""
        log = next(iter(self.logs.values()), None)
        sc = self.prepared.scenario
        return float((log.n if log is not None else sc.n_ticks) * sc.dt)

    def summary_json(self) -> dict[str, Any]:
        """The ``summary.json`` document (shape documented in the README)."""
        rec = self.prepared.recording
        sc = self.prepared.scenario
        return {
            "controllers": self.summaries,
            "gait": {
                "source": rec.provenance.source,
                "subject": rec.provenance.subject,
                "license": rec.provenance.license,
                "speed_m_s": float(rec.speed_m_s),
                "treadmill": bool(rec.treadmill),
                "duration_s": self.duration_s,
                "strides": round(self.duration_s / sc.meta["stride_time_s"])
                if np.isfinite(sc.meta.get("stride_time_s", np.nan))
                else None,
                "stride_time_s": sc.meta.get("stride_time_s"),
                "reference": sc.meta.get("reference"),
            },
            "design": sc.meta.get("design", {}),
            "config": self.config.to_dict(),
            "version": __version__,
        }


def controller_model(cfg: Config) -> SRLModel:
    """The controller's model of the SRL: the true one, or one with the configured errors."""
    err = cfg.model_error
    srl = cfg.srl
    if err.mass != 0.0 or err.length != 0.0:
        srl = srl.replace(
            thigh_mass=srl.thigh_mass * (1.0 + err.mass),
            shank_mass=srl.shank_mass * (1.0 + err.mass),
            thigh_length=srl.thigh_length * (1.0 + err.length),
            shank_length=srl.shank_length * (1.0 + err.length),
            thigh_inertia=None
            if srl.thigh_inertia is None
            else tuple(x * (1.0 + err.mass) for x in srl.thigh_inertia),
            shank_inertia=None
            if srl.shank_inertia is None
            else tuple(x * (1.0 + err.mass) for x in srl.shank_inertia),
        )
    model = SRLModel.from_params(srl, cfg.torso)
    acts = cfg.hardware.actuators()
    if acts is not None:  # a geared joint: the controller knows its rotor's inertia
        model = model.with_armature(acts[0].reflected_inertia, acts[1].reflected_inertia)
    return model


def recording_step(cfg: Config) -> float:
    """Grid of the loaded walk [s]: the physics step, or a multiple of it near 0.5 ms when the
    physics runs finer (the torso's trajectory is then interpolated onto the physics grid)."""
    dt = cfg.plant.dt_physics
    return dt * max(1, round(RECORDING_STEP_S / dt))


def load_recording(cfg: Config, inputs: RunInputs | None = None) -> GaitRecording:
    """The walk a run of ``cfg`` uses, as :func:`prepare` loads it (``inputs``: the files of
    ``cfg`` already read)."""
    from srlvic.gait.config import load_from_config

    inputs = inputs or RunInputs()
    # at least FIT_SPAN_S of walk, so that the SRL's fit to the subject sees whole strides
    # even for a short trial (the runs themselves last simulation.duration)
    span = max(cfg.simulation.duration, FIT_SPAN_S) + 4.0 * cfg.plant.dt_control
    source = _given(inputs.gait) if cfg.gait.file is not None else None
    return load_from_config(cfg.gait, span, dt=recording_step(cfg), source=source)


def prepare(
    cfg: Config, recording: GaitRecording | None = None, inputs: RunInputs | None = None
) -> Prepared:
    """Build the scenario of ``cfg`` (loading, looping and resampling the gait as configured).

    ``recording``: the walk itself, as it runs (not looped or resampled); ``inputs``: the files
    of ``cfg`` already read (:class:`RunInputs`).
    """
    inputs = inputs or RunInputs()
    rec = load_recording(cfg, inputs) if recording is None else recording
    q_d, v_d, a_d = _shaped_reference(cfg, rec, inputs)
    torso = TorsoTrajectory.from_motion(rec.t, rec.torso, cfg.plant.dt_physics)
    design: dict[str, Any] = {}
    if cfg.shaping.preload is not None:
        cfg, design = _fit_to_subject(cfg, q_d, torso, cfg.shaping.preload)
    ground = cfg.ground
    if ground.belt_speed is None:
        ground = ground.replace(belt_speed=float(rec.speed_m_s) if rec.treadmill else 0.0)
    scenario = Scenario(
        srl_model=SRLModel.from_params(cfg.srl, cfg.torso),
        torso=torso,
        q_d=q_d,
        v_d=v_d,
        a_d=a_d,
        ground=ground.resolved(),
        plant=cfg.plant,
        sensors=cfg.sensors,
        hardware=cfg.hardware,
        faults=cfg.faults,
        supervisor=cfg.runtime.supervisor if cfg.simulation.supervisor else None,
        drive_timeout=cfg.runtime.sim.command_timeout,
        meta={
            "source": rec.provenance.source,
            "stride_time_s": float(rec.stride_time),
            "reference": cfg.gait.reference,
            "design": design,
        },
    )
    return Prepared(
        recording=rec, scenario=scenario, controller_model=controller_model(cfg), config=cfg
    )


def _shaped_reference(
    cfg: Config, rec: GaitRecording, inputs: RunInputs
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The SRL's reference joint angles [rad], rates [rad/s] and accelerations [rad/s²] at the
    control rate: the configured estimator (CLME or phase, with the calibration given in
    ``inputs`` or the configuration) on ``rec``, then the stance posture and joint limits of
    ``cfg.shaping``."""
    from srlvic.gait.reference.estimators import make_estimator, reference_trajectory

    dt = cfg.plant.dt_control
    cal = _given(inputs.calibration)
    calibration = cal if cal is not None else cfg.gait.calibration
    estimator = make_estimator(cfg.gait.reference, calibration, dt=dt)
    q_d, v_d, a_d = reference_trajectory(rec, estimator, dt)
    model = SRLModel.from_params(cfg.srl, cfg.torso)
    return shape_reference(q_d, v_d, a_d, cfg.shaping, model.q_lower, model.q_upper)


def _fit_to_subject(
    cfg: Config, q_d: np.ndarray, torso: TorsoTrajectory, preload: float
) -> tuple[Config, dict[str, Any]]:
    """Both links scaled so that the reference foot reaches ``preload`` [m] below
    the ground at its deepest (the paper adjusts the rod length to each participant), the
    estimator's first second ignored: the configuration with the scaled SRL, and what was
    fitted (scale [-], link lengths [m])."""
    dt = cfg.plant.dt_control
    sub = cfg.plant.substeps
    n = min(q_d.shape[0], (torso.n - 1) // sub + 1)
    skip = min(n // 2, round(1.0 / dt))
    scale = fit_link_scale(
        q_d[skip:n],
        torso.q_b[skip * sub : n * sub : sub, :3],
        torso.q_b[skip * sub : n * sub : sub, 3:],
        np.asarray(cfg.srl.mount_offset),
        np.array([cfg.srl.thigh_length, cfg.srl.shank_length]),
        cfg.srl.foot_radius,
        preload,
    )
    srl = cfg.srl.replace(
        thigh_length=cfg.srl.thigh_length * scale, shank_length=cfg.srl.shank_length * scale
    )
    design = {
        "link_scale": scale,
        "thigh_length_m": srl.thigh_length,
        "shank_length_m": srl.shank_length,
    }
    return cfg.replace(srl=srl), design


def make_controller(
    cfg: Config,
    model: SRLModel,
    kind: str,
    network: ModelFile | InputReadError | None = None,
) -> HybridController:
    """The configured controller of ``kind`` (``iic_low``, ``iic_high`` or ``vic``).

    ``network``: ``controller.network`` as already read (:attr:`RunInputs.network`).
    """
    from srlvic.learn.phase_sources import make_phase_source, uses_network

    model_file = _given(network) if uses_network(cfg.controller, kind) else None
    params = controller_params(cfg)
    source = make_phase_source(params, kind, model_file)
    return HybridController(model, params, kind, source, cfg.plant.dt_control)


def _series(a: float, b: float) -> float:
    return a * b / (a + b) if a > 0.0 and b > 0.0 else 0.0


def controller_params(cfg: Config) -> ControllerParams:
    """The controller's settings for the run's hardware: the guard's environment stiffness with
    the strap in series (what the foot's contact is held by), and, when the drives close the
    impedance loop (MIT mode), a check that every gain fits the drives' fields."""
    c = cfg.controller
    hw = cfg.hardware
    if hw.strap is not None:
        k = hw.strap.stiffness
        c = c.replace(
            environment_stiffness=_series(c.environment_stiffness, k),
            environment_tangential_stiffness=_series(c.environment_tangential_stiffness, k),
        )
    acts = hw.actuators()
    if acts is not None and hw.mit_mode:
        hip, knee = acts
        gains = (
            ("controller.high.K", c.high.K, hip.mit_kp_max, "hip", "mit_kp_max"),
            ("controller.high.B", c.high.B, hip.mit_kd_max, "hip", "mit_kd_max"),
            ("controller.low.K", c.low.K, hip.mit_kp_max, "hip", "mit_kp_max"),
            ("controller.low.B", c.low.B, hip.mit_kd_max, "hip", "mit_kd_max"),
            ("controller.knee.kp", c.knee.kp, knee.mit_kp_max, "knee", "mit_kp_max"),
            ("controller.knee.kd", c.knee.kd, knee.mit_kd_max, "knee", "mit_kd_max"),
        )
        for key, value, limit, joint, name in gains:
            if value > limit:
                raise ConfigError(
                    f"{key} = {value:g} exceeds the {joint} drive's MIT field (hardware.{joint}."
                    f"{name} = {limit:g}): lower it, or close the loop on the host "
                    '(hardware.drive.loop = "host")'
                )
    return c


def run_controllers(
    cfg: Config,
    prepared: Prepared | None = None,
    progress: ProgressFn | None = None,
    inputs: RunInputs | None = None,
    loop: str = "auto",
) -> Results:
    """Run every configured controller on the scenario and summarise each run.

    ``inputs``: the files of ``cfg`` already read (:class:`RunInputs`; then none is opened).
    ``loop``: as for :func:`srlvic.sim.runner.simulate`; the compiled runs go as one batch,
    parallel over cores (:func:`srlvic.sim.runner.simulate_many`).
    """
    inputs = inputs or RunInputs()
    prepared = prepared or prepare(cfg, inputs=inputs)
    cfg = prepared.config
    sim = cfg.simulation
    sc = prepared.scenario
    n = min(sc.n_ticks, round(sim.duration / sc.dt))
    res = Results(prepared=prepared, config=cfg)
    ctrls = {
        kind: make_controller(cfg, prepared.controller_model, kind, inputs.network)
        for kind in sim.controllers
    }
    kinds = list(ctrls)

    def each(j: int, done: int) -> None:
        if progress is not None:
            progress(kinds[j], done, n)

    runs = [(sc, c, sim.seed) for c in ctrls.values()]
    logs = simulate_many(runs, n, loop=loop, progress=each if progress is not None else None)
    for kind, log in zip(kinds, logs, strict=True):
        res.logs[kind] = log
        res.summaries[kind] = summarize(log, sim.step_threshold)
    return res


def arrow_table(columns: dict[str, np.ndarray]) -> Any:
    """A pyarrow table of 1-D numeric or boolean NumPy ``columns``, built on their buffers
    (``pa.array`` would import pandas for its type checks: 0.6 s)."""
    import pyarrow as pa

    arrays = []
    for name, values in columns.items():
        v = np.ascontiguousarray(values)
        if v.ndim != 1 or v.dtype.kind not in "biuf":
            raise ValueError(f"column {name!r}: expected 1-D numbers or booleans, got {v.dtype}")
        if v.dtype == np.bool_:  # Arrow packs booleans to bits, least significant first
            data = pa.py_buffer(np.packbits(v, bitorder="little"))
            arrays.append(pa.Array.from_buffers(pa.bool_(), v.shape[0], [None, data]))
        else:
            arrays.append(
                pa.Array.from_buffers(
                    pa.from_numpy_dtype(v.dtype), v.shape[0], [None, pa.py_buffer(v)]
                )
            )
    return pa.Table.from_arrays(arrays, names=list(columns))


def numpy_column(table: Any, name: str, path: Path) -> np.ndarray:
    """Column ``name`` (numbers or booleans, no nulls) of the Arrow ``table`` read from ``path``
    as a NumPy array, from its buffers (``to_numpy`` would import pandas: 0.6 s)."""
    import pyarrow as pa

    column = table.column(name)
    a = column.combine_chunks() if column.num_chunks != 1 else column.chunk(0)
    if a.null_count:
        raise ValueError(f"{path}: column {name!r} has missing values")
    if len(a) == 0:  # (an empty column may have no data buffer)
        return np.zeros(0, dtype=bool if pa.types.is_boolean(a.type) else float)
    if pa.types.is_boolean(a.type):
        bits = np.unpackbits(np.frombuffer(a.buffers()[1], dtype=np.uint8), bitorder="little")
        return bits[a.offset : a.offset + len(a)].astype(bool)
    if not (pa.types.is_integer(a.type) or pa.types.is_floating(a.type)):
        raise ValueError(f"{path}: column {name!r} is {a.type}, expected numbers")
    dtype = np.dtype(a.type.to_pandas_dtype())
    return np.frombuffer(
        a.buffers()[1], dtype=dtype, count=len(a), offset=a.offset * dtype.itemsize
    )


def write_results(results: Results, out: Path, force: bool = False, figures: bool = True) -> Path:
    """Write the results folder ``out``: ``summary.json``, ``config.toml``, one Parquet time series
    per run (``timeseries_<controller>.parquet``) and the figures (PNG and PDF).

    Raises:
        FileExistsError: ``out`` exists and is not empty, and ``force`` is false.
    """
    import pyarrow.parquet as pq

    out = Path(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise FileExistsError(f"{out}: output folder exists and is not empty (use --force)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        (tmp / "summary.json").write_text(json.dumps(results.summary_json(), indent=2) + "\n")
        (tmp / "config.toml").write_text(config_to_toml(results.config))
        for kind, log in results.logs.items():
            table = arrow_table(log.columns())
            # no dictionary pages: they never pay on float signals (0.7 → 0.13 s a 120 s run)
            pq.write_table(table, tmp / f"timeseries_{kind}.parquet", use_dictionary=False)
        if figures:
            write_figures(results, tmp)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def read_log(path: Path, controller: str | None = None) -> RunLog:
    """A run's log from its ``timeseries_<controller>.parquet`` (the inverse of
    :meth:`RunLog.columns`; ``meta`` holds only ``dt``).

    Raises:
        FileNotFoundError: no such file.
        ValueError: the file is not a readable Parquet file, lacks a column of
            :data:`~srlvic.sim.runner.LOG_FIELDS`, or one of them has missing values or no
            numbers.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such time series")
    try:
        table = pq.ParquetFile(path).read()  # (pq.read_table imports pandas: 0.6 s)
    except (pa.ArrowException, OSError) as e:
        raise ValueError(f"{path}: not a readable Parquet file ({e})") from None
    names = set(table.column_names)
    data: dict[str, np.ndarray] = {}
    for name, (cols, dtype, _) in LOG_FIELDS.items():
        wanted = column_names(name)
        missing = [w for w in wanted if w not in names]
        if missing:
            raise ValueError(f"{path}: column {missing[0]!r} missing (not a srlvic time series?)")
        arrays = [numpy_column(table, w, path).astype(dtype) for w in wanted]
        data[name] = arrays[0] if cols == 1 else np.column_stack(arrays)
    t = data["t"]
    if t.shape[0] < 2:
        raise ValueError(f"{path}: fewer than 2 samples")
    dt = float(t[1] - t[0])
    kind = controller or path.stem.removeprefix("timeseries_")
    return RunLog(controller=kind, data=data, dt=dt, meta={"dt": dt})


def write_figures(results: Results, folder: Path) -> list[Path]:
    """The four figures of the study into ``folder``."""
    from srlvic.experiment import plots

    logs = list(results.logs.values())
    paths: list[Path] = []
    paths += plots.save(plots.joint_trajectories(logs), folder / "joint_trajectories")
    paths += plots.save(plots.interaction_force(logs), folder / "interaction_force")
    if "vic" in results.logs:
        paths += plots.save(plots.impedance_schedule(results.logs["vic"]), folder / "vic_impedance")
    paths += plots.save(plots.step_bars(results.summaries), folder / "step_metrics")
    return paths


__all__ = [
    "INPUT_NAMES",
    "InputReadError",
    "Prepared",
    "Results",
    "RunInputs",
    "controller_model",
    "input_keys",
    "load_recording",
    "make_controller",
    "prepare",
    "read_input",
    "read_log",
    "run_controllers",
    "write_figures",
    "write_results",
]
