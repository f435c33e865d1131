"""Training data for RSG-IPGN from closed-loop simulations with realistic sensors.

Every recording (the real walks in ``../shared/gait`` and the normative gait at several speeds) is
run under each controller (LI, HI and rule-based VIC; the VIC runs use the rule-based source on
the *measured* force) with the current configuration's SRL design. Each run's sensors add:

- joint encoders: the configuration's quantisation (default 14 bit, 0.38 mrad) and rate noise
  (default 0.01 rad/s);
- foot force sensor: white noise of standard deviation drawn per run from ``force_noise``
  (default 0.5–2 N) and a constant offset drawn per run from ``±force_offset`` (default ±3 N);
- the torso IMU as configured (it does not enter the features).

Per tick the data set keeps what the controller measured (the signals of
:data:`~srlvic.learn.features.SIGNALS`: measured force, hip and knee tracking errors
``q_d − q_s`` from the encoders and their rates ``v_d − v_s``), the true vertical ground force and
the label. **Labels** come from the plant's ground truth: the rule labeler
:meth:`~srlvic.control.phase.RulePhaseSource.label` applied to the *true* vertical GRF —

- SW: no contact (force not yet above ``contact_on``, or back below ``contact_off``);
- CM: contact moment, from the touchdown tick until the contact has lasted ``cm_min`` and the force
  has reached ``stance_force``, or until it has lasted ``cm_max`` (the first, force-rising part of
  contact);
- ST: the rest of contact.

The file (:func:`write_dataset`) is one Parquet table, one row per tick, with the run's
recording, subject, controller and split as columns and a JSON description (runs, sensor levels,
label definition, configuration) in the schema metadata under ``srlvic``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt
from pydantic import Field

from srlvic import __version__
from srlvic.control.hybrid import CONTROLLER_KINDS, HybridController
from srlvic.control.phase import PhaseRuleParams, PhaseSource, RulePhaseSource
from srlvic.control.types import Measurement, Phase, Reference
from srlvic.errors import SrlvicError
from srlvic.experiment.config import Config
from srlvic.gait.shared import shared_gait_dir
from srlvic.learn.features import SIGNALS
from srlvic.parameters import Params

if TYPE_CHECKING:
    from srlvic.experiment.assemble import Prepared
    from srlvic.sim.scenario import RunLog, Scenario

DATASET_FORMAT = "srlvic-rsg-ipgn-dataset/1"
SPLITS = ("train", "val", "test")


class DatasetParams(Params):
    """What the data set is made of and how it is split."""

    duration: float = Field(30.0, gt=1.0, le=600.0)
    """Length of each recording × controller run [s]."""
    controllers: tuple[str, ...] = CONTROLLER_KINDS
    """Controllers run on each recording."""
    normative_speeds: tuple[float, ...] = (0.4, 2.0 / 3.6, 0.8, 1.1, 1.4)
    """Speeds of the normative gait [m/s]."""
    normative_variability: float = Field(0.02, ge=0.0, le=0.2)
    """Stride-to-stride variability of the normative gait (relative SD)."""
    wbds_trials: tuple[str, ...] = ("T01", "T04", "T08")
    """WBDS treadmill trials used per subject (slow, middle, fast)."""
    force_noise: tuple[float, float] = (0.5, 2.0)
    """Range of the foot-force noise SD drawn per run [N]."""
    force_offset: float = Field(3.0, ge=0.0)
    """Foot-force offset drawn per run uniformly in ±this [N]."""
    test_subject: str = "gaitprint-middle"
    """Subject held out for the test metrics."""
    val_subject: str = "WBDS03"
    """Subject used for validation (early stopping)."""
    seed: int = Field(0, ge=0)
    """Seed of the sensor levels and noise of the runs."""


@dataclass(frozen=True)
class RecordingSpec:
    """One walk of the data set."""

    name: str
    """Short name (e.g. ``gaitprint/healthy_young``)."""
    subject: str
    """Subject identifier (the unit of the train/validation/test split)."""
    file: str | None = None
    """Path relative to the shared gait folder (``None``: the normative gait)."""
    speed: float | None = None
    """Normative gait speed [m/s]."""
    gait: dict[str, Any] = field(default_factory=dict)
    """Extra ``[gait]`` settings (e.g. ``align_offset``)."""


def default_recordings(params: DatasetParams | None = None) -> list[RecordingSpec]:
    """The walks of the default data set (real ones are used only where the file exists)."""
    p = params or DatasetParams()
    out: list[RecordingSpec] = []
    for i, v in enumerate(p.normative_speeds):
        out.append(
            RecordingSpec(
                name=f"normative/{v:.3f}",
                subject="normative",
                speed=float(v),
                gait={"variability": p.normative_variability, "seed": i},
            )
        )
    for age in ("young", "middle", "old"):
        out.append(
            RecordingSpec(
                name=f"gaitprint/healthy_{age}",
                subject=f"gaitprint-{age}",
                file=f"gaitprint/healthy_{age}.csv",
                gait={"align_offset": "left"} if age == "old" else {},
            )
        )
    for s in range(1, 6):
        for trial in p.wbds_trials:
            out.append(
                RecordingSpec(
                    name=f"wbds/WBDS{s:02d}{trial}",
                    subject=f"WBDS{s:02d}",
                    file=f"wbds/WBDS{s:02d}walk{trial}ang.txt",
                )
            )
    out.append(
        RecordingSpec(
            name="opensim/subject01_walk1",
            subject="opensim-subject01",
            file="opensim/subject01_walk1_ik.mot",
        )
    )
    out.append(
        RecordingSpec(
            name="opensim/walking_orientations",
            subject="opensim-imu",
            file="opensim/walking_orientations.sto",
        )
    )
    return out


def split_of(subject: str, params: DatasetParams) -> str:
    """``train``, ``val`` or ``test`` for a subject."""
    if subject == params.test_subject:
        return "test"
    if subject == params.val_subject:
        return "val"
    return "train"


def label_sequence(f_true: np.ndarray, phase_rule: PhaseRuleParams, dt: float) -> np.ndarray:
    """Ground-truth labels (int8: 0 SW, 1 CM, 2 ST) of a true vertical force sequence [N]."""
    lab = RulePhaseSource(phase_rule)
    lab.reset()
    out = np.empty(f_true.shape[0], dtype=np.int8)
    label = lab.label
    for i, f in enumerate(np.asarray(f_true, dtype=np.float64).tolist()):
        out[i] = label(f, dt)
    return out


class SignalRecorder:
    """A phase source that records what the controller measured each tick and delegates the
    phase to another source (the rule-based one for data generation)."""

    def __init__(self, inner: PhaseSource, n: int, dt: float) -> None:
        self.inner = inner
        self.dt = dt
        self.data = np.full((n, len(SIGNALS)), np.nan)
        self._n = n

    def reset(self) -> None:
        """Forget the recording and reset the inner source."""
        self.data[:] = np.nan
        self.inner.reset()

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Phase:
        """Record this tick's signals, then ask the inner source."""
        i = round(meas.t / self.dt)
        if 0 <= i < self._n:
            row = self.data[i]
            qd, vd, q, v = ref.q_d, ref.v_d, meas.q_s, meas.v_s
            row[0] = meas.f_foot
            row[1] = qd[0] - q[0]
            row[2] = vd[0] - v[0]
            row[3] = qd[1] - q[1]
            row[4] = vd[1] - v[1]
        return self.inner.update(meas, ref, dt)


@dataclass
class RunInfo:
    """One recording × controller run of the data set."""

    run: int
    recording: str
    subject: str
    controller: str
    split: str
    speed_m_s: float
    force_noise: float
    force_offset: float
    seed: int
    n: int
    start: int
    """First row of the run in the table."""
    design: dict[str, Any] = field(default_factory=dict)


@dataclass
class Dataset:
    """The data set in memory: per-tick columns and the table of runs."""

    columns: dict[str, np.ndarray]
    runs: list[RunInfo]
    meta: dict[str, Any]
    dt: float

    @property
    def n(self) -> int:
        """Rows (ticks)."""
        return int(self.columns["label"].shape[0])

    def run_rows(self, run: RunInfo) -> slice:
        """Rows of a run."""
        return slice(run.start, run.start + run.n)

    def signals(self, run: RunInfo) -> dict[str, np.ndarray]:
        """The measured signals of one run (for :func:`~srlvic.learn.features.features_of_run`)."""
        s = self.run_rows(run)
        return {k: self.columns[k][s] for k in SIGNALS}

    def labels(self, run: RunInfo) -> npt.NDArray[np.int8]:
        """Ground-truth labels of one run."""
        return self.columns["label"][self.run_rows(run)]

    def summary(self) -> dict[str, Any]:
        """Rows and class counts per split, and the subjects of each split."""
        out: dict[str, Any] = {}
        lab = self.columns["label"]
        for sp in SPLITS:
            rr = [r for r in self.runs if r.split == sp]
            idx = np.concatenate(
                [np.arange(r.start, r.start + r.n) for r in rr] or [np.zeros(0, int)]
            )
            counts = np.bincount(lab[idx], minlength=3)
            out[sp] = {
                "runs": len(rr),
                "ticks": len(idx),
                "subjects": sorted({r.subject for r in rr}),
                "class_counts": {c.name: int(counts[c]) for c in Phase},
            }
        return out


ProgressFn = Callable[[str], None]


def _run_config(cfg: Config, spec: RecordingSpec, shared: Path, duration: float) -> Config:
    """The configuration of a recording's runs: its gait (file or normative speed) and
    ``duration`` [s]."""
    g: dict[str, Any] = dict(spec.gait)
    if spec.file is not None:
        g["file"] = str(shared / spec.file)
    else:
        g["file"] = None
        if spec.speed is not None:
            g["speed_m_s"] = spec.speed
    gait = cfg.gait.replace(**g)
    sim = cfg.simulation.replace(duration=duration)
    return cfg.replace(gait=gait, simulation=sim)


_COLUMNS = ("run", "t", *SIGNALS, "f_true", "contact", "label")
"""The per-tick columns of the data set."""


class _SensorLevels(NamedTuple):
    """The foot-force sensor levels and simulation seed drawn for one run."""

    force_noise: float
    """White-noise SD [N]."""
    force_offset: float
    """Constant offset [N]."""
    seed: int
    """Seed of the simulation (sensor noise)."""


def _is_missing(spec: RecordingSpec, shared: Path) -> bool:
    """Whether the recording's file is not in the shared gait folder (never for normative gaits)."""
    return spec.file is not None and not (shared / spec.file).is_file()


def _draw_sensor_levels(rng: np.random.Generator, p: DatasetParams) -> _SensorLevels:
    """Draw one run's force-noise SD [N], force offset [N] and seed (in this order)."""
    noise = float(rng.uniform(*p.force_noise))
    offset = float(rng.uniform(-p.force_offset, p.force_offset))
    seed = int(rng.integers(0, 2**31 - 1))
    return _SensorLevels(noise, offset, seed)


def _setup_run(
    prepared: Prepared, kind: str, levels: _SensorLevels, n: int, dt: float
) -> tuple[Scenario, HybridController, SignalRecorder]:
    """The scenario with the run's foot-force sensor levels, and the ``kind`` controller whose
    rule-based phase source records the measured signals of ``n`` ticks of ``dt`` [s]."""
    pcfg = prepared.config
    sensors = pcfg.sensors.replace(force_noise=levels.force_noise, force_offset=levels.force_offset)
    scenario = dataclasses.replace(prepared.scenario, sensors=sensors)
    rec = SignalRecorder(RulePhaseSource(pcfg.controller.phase_rule), n, dt)
    ctrl = HybridController(prepared.controller_model, pcfg.controller, kind, rec, dt)
    return scenario, ctrl, rec


def _fill_faults(sig: np.ndarray) -> np.ndarray:
    """Carry the last reading forward over fault ticks (rows with no reading; zeros at the
    start), in place; return ``sig``."""
    for i in np.flatnonzero(~np.all(np.isfinite(sig), axis=1)):
        sig[i] = sig[i - 1] if i > 0 else 0.0
    return sig


def _append_columns(
    cols: dict[str, list[np.ndarray]],
    run_id: int,
    n: int,
    log: RunLog,
    sig: np.ndarray,
    rule: PhaseRuleParams,
    dt: float,
) -> None:
    """Append one run's ``n`` ticks to the columns: run id, time [s], measured signals, true
    vertical force [N], contact and the labels of the true force."""
    f_true = log["grf"][:, 2]
    cols["run"].append(np.full(n, run_id, dtype=np.int32))
    cols["t"].append(log["t"].astype(np.float64))
    for j, k in enumerate(SIGNALS):
        cols[k].append(sig[:, j].astype(np.float32))
    cols["f_true"].append(f_true.astype(np.float32))
    cols["contact"].append(log["contact"].astype(bool))
    cols["label"].append(label_sequence(f_true, rule, dt))


def _run_info(
    runs: list[RunInfo],
    spec: RecordingSpec,
    kind: str,
    p: DatasetParams,
    prepared: Prepared,
    levels: _SensorLevels,
    n: int,
) -> RunInfo:
    """The table entry of a run of ``n`` ticks that follows ``runs`` (its id and first row)."""
    return RunInfo(
        run=len(runs),
        recording=spec.name,
        subject=spec.subject,
        controller=kind,
        split=split_of(spec.subject, p),
        speed_m_s=float(prepared.recording.speed_m_s),
        force_noise=levels.force_noise,
        force_offset=levels.force_offset,
        seed=levels.seed,
        n=n,
        start=sum(r.n for r in runs),
        design=dict(prepared.scenario.meta.get("design", {})),
    )


def _check_ground_contact(labels: np.ndarray) -> None:
    """Raise :class:`SrlvicError` if no tick is labelled CM or none ST."""
    if not np.any(labels == Phase.CM) or not np.any(labels == Phase.ST):
        raise SrlvicError(
            "the SRL never touched the ground in the simulations with this design "
            f"(labels: {np.bincount(labels, minlength=3).tolist()} SW/CM/ST ticks): nothing to "
            "learn; check the [shaping] and [srl] settings"
        )


def _check_splits(runs: list[RunInfo], splits: tuple[str, ...], p: DatasetParams) -> None:
    """Raise :class:`SrlvicError` if a split of ``splits`` has no run."""
    for sp in splits:
        if not any(r.split == sp for r in runs):
            raise SrlvicError(
                f"no {sp} data (test subject {p.test_subject!r}, validation subject "
                f"{p.val_subject!r}; simulated: {sorted({r.subject for r in runs})})"
            )


def _dataset_meta(
    cfg: Config, p: DatasetParams, dt: float, missing: list[str], shared: Path
) -> dict[str, Any]:
    """The data set's description: format, settings, label definition and signal units."""
    return {
        "format": DATASET_FORMAT,
        "srlvic_version": __version__,
        "dt": dt,
        "params": p.to_dict(),
        "phase_rule": cfg.controller.phase_rule.to_dict(),
        "sensors": cfg.sensors.to_dict(),
        "config": cfg.to_dict(),
        "missing_recordings": missing,
        "shared_gait": str(shared),
        "label_definition": (
            "RulePhaseSource(phase_rule).label on the true vertical GRF: SW no contact; CM from "
            "touchdown until contact has lasted cm_min and the force reached stance_force, or "
            "lasted cm_max; ST the rest of contact"
        ),
        "signals": {
            "f_meas": "measured vertical foot force [N] (noise, offset)",
            "e_hip": "q_d - q_s hip, encoder reading [rad]",
            "ed_hip": "v_d - v_s hip, measured rate [rad/s]",
            "e_knee": "q_d - q_s knee [rad]",
            "ed_knee": "v_d - v_s knee [rad/s]",
            "f_true": "true vertical ground force [N]",
            "contact": "foot in contact (plant truth)",
            "label": "0 SW, 1 CM, 2 ST (from f_true)",
        },
    }


def generate_dataset(
    cfg: Config,
    params: DatasetParams | None = None,
    recordings: list[RecordingSpec] | None = None,
    shared: Path | None = None,
    progress: ProgressFn | None = None,
    splits: tuple[str, ...] = SPLITS,
) -> Dataset:
    """Simulate every recording under every controller and collect signals and labels.

    Recordings whose file is not in ``shared`` are left out (and listed in
    ``meta["missing_recordings"]``). Each split of ``splits`` must receive data.

    Raises:
        SrlvicError: no run touched the ground, or no training/validation/test data is left.
    """
    from srlvic.experiment.assemble import prepare
    from srlvic.sim.runner import simulate

    p = params or DatasetParams()
    shared = shared or shared_gait_dir()
    specs = recordings if recordings is not None else default_recordings(p)
    rule = cfg.controller.phase_rule
    dt = cfg.plant.dt_control
    cols: dict[str, list[np.ndarray]] = {k: [] for k in _COLUMNS}
    runs: list[RunInfo] = []
    missing: list[str] = []
    rng = np.random.default_rng(p.seed)
    for spec in specs:
        if _is_missing(spec, shared):
            missing.append(spec.name)
            continue
        prepared = prepare(_run_config(cfg, spec, shared, p.duration))
        n = min(prepared.scenario.n_ticks, round(p.duration / prepared.scenario.dt))
        for kind in p.controllers:
            levels = _draw_sensor_levels(rng, p)
            scenario, ctrl, rec = _setup_run(prepared, kind, levels, n, dt)
            if progress is not None:
                progress(f"{spec.name} {kind}")
            log = simulate(scenario, ctrl, seed=levels.seed, n_ticks=n)
            sig = _fill_faults(rec.data)
            _append_columns(cols, len(runs), n, log, sig, rule, dt)
            runs.append(_run_info(runs, spec, kind, p, prepared, levels, n))
    if not runs:
        raise SrlvicError("no recording could be simulated (is the shared gait folder there?)")
    columns = {k: np.concatenate(v) for k, v in cols.items()}
    _check_ground_contact(columns["label"])
    _check_splits(runs, splits, p)
    return Dataset(
        columns=columns, runs=runs, meta=_dataset_meta(cfg, p, dt, missing, shared), dt=dt
    )


def write_dataset(ds: Dataset, path: str | Path) -> Path:
    """Write the data set as one Parquet table (see the module docstring)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    run = ds.columns["run"]
    data: dict[str, Any] = {}
    data["run"] = pa.array(run)
    for key in ("recording", "subject", "controller", "split"):
        values = [getattr(r, key) for r in ds.runs]
        dictionary = pa.array(values)
        data[key] = pa.DictionaryArray.from_arrays(pa.array(run, type=pa.int32()), dictionary)
    for k, v in ds.columns.items():
        if k != "run":
            data[k] = pa.array(v)
    meta = dict(ds.meta)
    meta["runs"] = [dataclasses.asdict(r) for r in ds.runs]
    table = pa.table(data).replace_schema_metadata({"srlvic": json.dumps(meta)})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    pq.write_table(table, tmp, compression="zstd")
    tmp.replace(path)
    return path


def read_dataset(path: str | Path) -> Dataset:
    """Read a data set written by :func:`write_dataset`.

    Raises:
        SrlvicError: the file is missing, not Parquet or not an RSG-IPGN data set.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise SrlvicError(f"{path}: no such data set file")
    try:
        table = pq.read_table(path)
    except (pa.ArrowInvalid, OSError) as exc:
        raise SrlvicError(f"{path}: not a readable Parquet file ({exc})") from None
    raw = (table.schema.metadata or {}).get(b"srlvic")
    if raw is None:
        raise SrlvicError(f"{path}: not an RSG-IPGN data set (no 'srlvic' metadata)")
    meta = json.loads(raw)
    if meta.get("format") != DATASET_FORMAT:
        raise SrlvicError(
            f"{path}: data set format {meta.get('format')!r}, expected {DATASET_FORMAT!r}"
        )
    runs = [RunInfo(**r) for r in meta.pop("runs")]
    columns: dict[str, np.ndarray] = {}
    for k in ("run", "t", *SIGNALS, "f_true", "contact", "label"):
        if k not in table.column_names:
            raise SrlvicError(f"{path}: column {k!r} missing")
        columns[k] = table.column(k).to_numpy()
    return Dataset(columns=columns, runs=runs, meta=meta, dt=float(meta["dt"]))


__all__ = [
    "DATASET_FORMAT",
    "Dataset",
    "DatasetParams",
    "RecordingSpec",
    "RunInfo",
    "SignalRecorder",
    "default_recordings",
    "generate_dataset",
    "label_sequence",
    "read_dataset",
    "shared_gait_dir",
    "split_of",
    "write_dataset",
]
