"""``srlvic train`` and ``srlvic evaluate`` as functions: data → features → network → report.

:func:`train_pipeline` generates the data set from the current configuration (or reads one),
trains, exports the model file, evaluates it on every tick of the held-out subject and writes
the output folder:

- ``rsg_ipgn.npz``: the model (see :mod:`srlvic.learn.network`);
- ``dataset.parquet``: the data set (see :mod:`srlvic.experiment.training.dataset`);
- ``report.json`` / ``report.md``: held-out metrics, delays, flips, latency, training history;
- ``confusion.png`` / ``.pdf``: the held-out confusion matrix.

:func:`evaluate_model` computes the same report for any model file, and :func:`in_loop` runs the
paper's comparison with VIC's phase from the rule and from the network.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from srlvic import __version__
from srlvic.control.phase import PhaseRuleParams
from srlvic.experiment.config import Config
from srlvic.experiment.training.dataset import (
    Dataset,
    DatasetParams,
    RecordingSpec,
    default_recordings,
    generate_dataset,
    read_dataset,
    shared_gait_dir,
    write_dataset,
)
from srlvic.experiment.training.evaluate import (
    confusion_figure,
    findings,
    latency_benchmark,
    sequence_report,
)
from srlvic.experiment.training.train import TrainParams, prepare_features, train_model
from srlvic.learn.features import SIGNALS, FeatureLayout, features_of_run
from srlvic.learn.network import (
    MLP,
    ModelFile,
    NetworkPhaseSource,
    dwell_filter,
    load_model,
    save_model,
)

Progress = Callable[[str], None]
MODEL_NAME = "rsg_ipgn.npz"
DATASET_NAME = "dataset.parquet"


def _noop(_: str) -> None:
    pass


def test_report(
    ds: Dataset, model: ModelFile, features: dict[int, np.ndarray] | None = None
) -> dict[str, Any]:
    """Held-out metrics of ``model`` on every tick of the data set's test runs, overall and per
    controller, with and without the minimum-dwell filter of 1–3 ticks."""
    mlp = MLP(model)
    runs = [r for r in ds.runs if r.split == "test"]
    seqs: list[tuple[np.ndarray, np.ndarray]] = []
    by_ctrl: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for r in runs:
        X = features[r.run] if features and r.run in features else None
        if X is None:
            X = features_of_run(ds.signals(r), model.layout)
        yp = mlp.predict(X)
        if model.min_dwell > 0:
            yp = dwell_filter(yp, model.min_dwell)
        pair = (ds.labels(r), yp)
        seqs.append(pair)
        by_ctrl.setdefault(r.controller, []).append(pair)
    rep = sequence_report(seqs, ds.dt)
    rep["subjects"] = sorted({r.subject for r in runs})
    rep["recordings"] = sorted({r.recording for r in runs})
    rep["per_controller"] = {
        k: {
            "accuracy": v["accuracy"],
            "f1": {c: x["f1"] for c, x in v["per_class"].items()},
            "delay_touchdown_median_ms": v["delay_touchdown"]["median_ms"],
            "delay_cm_st_median_ms": v["delay_cm_st"]["median_ms"],
        }
        for k, v in ((k, sequence_report(s, ds.dt)) for k, s in by_ctrl.items())
    }
    dwell = {}
    for m in (1, 2, 3):
        d = sequence_report([(a, dwell_filter(b, m)) for a, b in seqs], ds.dt)
        dwell[str(m)] = {
            "accuracy": d["accuracy"],
            "f1": {c: x["f1"] for c, x in d["per_class"].items()},
            "delay_touchdown_median_ms": d["delay_touchdown"]["median_ms"],
            "delay_cm_st_median_ms": d["delay_cm_st"]["median_ms"],
            "spurious_changes_per_s": d["flips"]["spurious_per_s"],
        }
    if model.min_dwell == 0:
        rep["min_dwell_alternatives"] = dwell
    rep["min_dwell"] = model.min_dwell
    return rep


def benchmark(model: ModelFile, ds: Dataset, ticks: int = 20000) -> dict[str, float]:
    """Inference latency of :class:`NetworkPhaseSource` on a test run's measurements."""
    run = next(r for r in ds.runs if r.split == "test")
    sig = np.column_stack([ds.signals(run)[k] for k in SIGNALS]).astype(np.float64)
    src = NetworkPhaseSource(model)
    latency_benchmark(src, sig, ds.dt, max_ticks=2000)  # warm-up
    return latency_benchmark(src, sig, ds.dt, max_ticks=ticks)


def train_pipeline(
    cfg: Config,
    out: Path,
    seed: int = 0,
    data: Path | None = None,
    dataset_params: DatasetParams | None = None,
    train_params: TrainParams | None = None,
    recordings: list[RecordingSpec] | None = None,
    progress: Progress = _noop,
) -> dict[str, Any]:
    """Data set (generated from ``cfg``, or read from ``data``) → trained model → report in
    ``out``. Returns the report."""
    t_start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dp = (dataset_params or DatasetParams()).replace(seed=seed)
    tp = (train_params or TrainParams()).replace(seed=seed)
    if data is not None:
        progress(f"reading {data}")
        ds = read_dataset(data)
    else:
        ds = generate_dataset(
            cfg, dp, recordings=recordings, progress=lambda s: progress(f"simulating {s}")
        )
        write_dataset(ds, out / DATASET_NAME)
    t_data = time.perf_counter()
    rule = PhaseRuleParams(**ds.meta["phase_rule"])
    layout = FeatureLayout.for_rule(rule, ds.dt)
    prep = prepare_features(ds, layout, tp)
    t_feat = time.perf_counter()
    model, info = train_model(prep, tp, rule, progress=progress)
    t_train = time.perf_counter()
    rep = test_report(ds, model, prep.run_features)
    lat = benchmark(model, ds)
    report: dict[str, Any] = {
        "srlvic_version": __version__,
        "seed": seed,
        "held_out": rep,
        "latency": lat,
        "training": {k: v for k, v in info.items() if k != "history"},
        "history": info["history"],
        "dataset": {
            "file": str(data if data is not None else out / DATASET_NAME),
            "summary": ds.summary(),
            "params": ds.meta.get("params"),
            "missing_recordings": ds.meta.get("missing_recordings"),
            "sensors": ds.meta.get("sensors"),
            "label_definition": ds.meta.get("label_definition"),
        },
        "network": {
            "hidden": list(model.hidden),
            "activation": model.activation,
            "inputs": list(layout.names),
            "lags_ticks": list(layout.lags),
        },
        "timing_s": {
            "data": t_data - t_start,
            "features": t_feat - t_data,
            "training": t_train - t_feat,
            "total": time.perf_counter() - t_start,
        },
    }
    model.metadata.update(
        {
            "srlvic_version": __version__,
            "seed": seed,
            "held_out": {
                "subjects": rep["subjects"],
                "accuracy": rep["accuracy"],
                "f1": {c: x["f1"] for c, x in rep["per_class"].items()},
                "delay_touchdown_median_ms": rep["delay_touchdown"]["median_ms"],
                "delay_cm_st_median_ms": rep["delay_cm_st"]["median_ms"],
            },
            "dataset": report["dataset"]["summary"],
            "config": ds.meta.get("config"),
            "training": report["training"],
        }
    )
    save_model(out / MODEL_NAME, model)
    confusion_figure(rep["confusion"], out / "confusion", f"held out: {', '.join(rep['subjects'])}")
    (out / "report.json").write_text(json.dumps(jsonable(report), indent=2) + "\n")
    (out / "report.md").write_text(report_markdown(report))
    return report


def evaluate_model(
    cfg: Config,
    model_path: Path | None,
    data: Path | None = None,
    dataset_params: DatasetParams | None = None,
    progress: Progress = _noop,
) -> tuple[dict[str, Any], Dataset]:
    """Report of a model file (``None``: the shipped one) on a data set's test subject; without
    ``data`` the test subject's runs are simulated from ``cfg``."""
    src = NetworkPhaseSource.load(model_path)
    model = src.model
    if data is not None:
        ds = read_dataset(data)
    else:
        dp = dataset_params or DatasetParams()
        specs = [s for s in default_recordings(dp) if s.subject == dp.test_subject]
        ds = generate_dataset(
            cfg,
            dp,
            recordings=specs,
            progress=lambda s: progress(f"simulating {s}"),
            splits=("test",),
        )
    rep = test_report(ds, model)
    lat = benchmark(model, ds)
    return {"held_out": rep, "latency": lat, "model": str(src.path)}, ds


IN_LOOP_RECORDINGS: tuple[tuple[str, str | None, dict[str, Any]], ...] = (
    ("default gait", None, {}),
    ("gaitprint/healthy_young", "gaitprint/healthy_young.csv", {}),
    ("gaitprint/healthy_middle", "gaitprint/healthy_middle.csv", {}),
    ("gaitprint/healthy_old", "gaitprint/healthy_old.csv", {"align_offset": "left"}),
    ("wbds/WBDS01T01", "wbds/WBDS01walkT01ang.txt", {}),
    ("opensim/subject01_walk1", "opensim/subject01_walk1_ik.mot", {}),
)
"""Walks of the in-the-loop comparison: the configuration's own gait and real recordings."""


IN_LOOP_RUNS = (
    ("iic_low", "iic_low", "rule"),
    ("iic_high", "iic_high", "rule"),
    ("vic_rule", "vic", "rule"),
    ("vic_network", "vic", "network"),
)
"""The runs of each walk in the loop: (label, controller, phase source)."""


def in_loop(
    cfg: Config,
    model_path: Path | None = None,
    duration: float = 30.0,
    shared: Path | None = None,
    progress: Progress = _noop,
) -> list[dict[str, Any]]:
    """Run LI, HI, VIC (rule) and VIC (network) on each walk; the findings for both VICs, the
    network's agreement with the true labels in the loop and its label changes."""
    from srlvic.experiment.assemble import prepare

    shared = shared or shared_gait_dir()
    rows: list[dict[str, Any]] = []
    for name, file, extra in IN_LOOP_RECORDINGS:
        g: dict[str, Any] = dict(extra)
        if file is not None:
            if not (shared / file).is_file():
                continue
            g["file"] = str(shared / file)
        rcfg = cfg.replace(
            gait=cfg.gait.replace(**g) if g else cfg.gait,
            simulation=cfg.simulation.replace(duration=duration),
        )
        progress(f"in the loop: {name}")
        prepared = prepare(rcfg)
        summaries, logs = _in_loop_runs(prepared, model_path, duration)
        rows.append(_in_loop_row(name, summaries, logs, prepared.config.controller.phase_rule))
    return rows


def _in_loop_runs(
    prepared: Any, model_path: Path | None, duration: float
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The runs of :data:`IN_LOOP_RUNS` on one prepared walk of ``duration`` [s]: summaries and
    logs by label."""
    from srlvic.experiment.assemble import make_controller
    from srlvic.experiment.metrics import summarize
    from srlvic.sim.runner import simulate

    pcfg = prepared.config
    sc = prepared.scenario
    n = min(sc.n_ticks, round(duration / sc.dt))
    summaries: dict[str, Any] = {}
    logs = {}
    for label, kind, source in IN_LOOP_RUNS:
        ccfg = pcfg.replace(
            controller=pcfg.controller.replace(
                phase_source=source,
                network=str(model_path) if model_path is not None else None,
            )
        )
        ctrl = make_controller(ccfg, prepared.controller_model, kind)
        log = simulate(sc, ctrl, seed=pcfg.simulation.seed, n_ticks=n)
        logs[label] = log
        summaries[label] = summarize(log, pcfg.simulation.step_threshold)
    return summaries, logs


def _phase_agreement(log: Any, rule: Any) -> dict[str, Any]:
    """How the run's phase labels agree with the true ones (the rule on the true ground force)."""
    from srlvic.experiment.training.dataset import label_sequence

    truth = label_sequence(log["grf"][:, 2], rule, log.dt)
    return sequence_report([(truth, log["phase"].astype(np.int8))], log.dt)


def _in_loop_row(
    name: str, summaries: dict[str, Any], logs: dict[str, Any], rule: Any
) -> dict[str, Any]:
    """One walk's row: per run the steps, support, RMSJ, swing tracking and guard; the findings
    for both VICs; both phase sources' agreement in the loop."""
    lo, hi = summaries["iic_low"], summaries["iic_high"]
    loop_rep = _phase_agreement(logs["vic_network"], rule)
    rule_rep = _phase_agreement(logs["vic_rule"], rule)
    return {
        "walk": name,
        "steps": {k: int(s["steps"]) for k, s in summaries.items()},
        "peak_force_N": {k: s["peak_force_N"]["mean"] for k, s in summaries.items()},
        "rmsj": {k: s["rmsj"]["mean"] for k, s in summaries.items()},
        "swing_rmse_deg": {
            k: [s["rmse_hip_swing_deg"], s["rmse_knee_swing_deg"]] for k, s in summaries.items()
        },
        "guard_rejections": {k: s["guard_rejections"] for k, s in summaries.items()},
        "findings_rule": findings(lo, hi, summaries["vic_rule"]),
        "findings_network": findings(lo, hi, summaries["vic_network"]),
        "network_in_loop": {
            "accuracy": loop_rep["accuracy"],
            "f1": {c: x["f1"] for c, x in loop_rep["per_class"].items()},
            "delay_touchdown_median_ms": loop_rep["delay_touchdown"]["median_ms"],
            "delay_cm_st_median_ms": loop_rep["delay_cm_st"]["median_ms"],
            "flips": loop_rep["flips"],
        },
        "rule_in_loop": {
            "accuracy": rule_rep["accuracy"],
            "f1": {c: x["f1"] for c, x in rule_rep["per_class"].items()},
            "flips": rule_rep["flips"],
        },
    }


def jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def report_markdown(report: dict[str, Any]) -> str:
    """Human-readable summary of a training or evaluation report."""
    rep = report["held_out"]
    lines = ["# RSG-IPGN report", ""]
    lines.append(f"Held-out subject(s): {', '.join(rep['subjects'])} ({rep['ticks']} ticks)")
    lines.append("")
    lines += held_out_lines(rep)
    lat = report.get("latency")
    if lat:
        lines.append(
            f"Inference latency (NetworkPhaseSource.update, {lat['ticks']} ticks): median "
            f"{lat['median_us']:.1f} µs, p99 {lat['p99_us']:.1f} µs"
        )
        lines.append("")
    if "training" in report:
        tr = report["training"]
        lines.append(
            f"Training: best epoch {tr['best_epoch']} of {tr['epochs_run']}, samples "
            f"{tr['samples']}, class weights {[round(w, 2) for w in tr['class_weights']]}, "
            f"{tr['train_seconds']:.0f} s; seed {report.get('seed')}"
        )
    if "timing_s" in report:
        t = report["timing_s"]
        lines.append(
            f"Time: data {t['data']:.0f} s, features {t['features']:.0f} s, training "
            f"{t['training']:.0f} s, total {t['total']:.0f} s"
        )
    lines.append("")
    if report.get("in_loop"):
        lines += in_loop_lines(report["in_loop"])
    return "\n".join(lines) + "\n"


def in_loop_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown table of the in-the-loop comparison."""
    from srlvic.experiment.training.evaluate import FINDINGS

    lines = ["## In the loop", ""]
    head = ["walk", "VIC phase", "peak LI/HI/VIC [N]", "RMSJ LI/HI/VIC [N/s²]"]
    head += [n for n, _ in FINDINGS] + ["labels = truth", "changes/s (truth)"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for r in rows:
        pk, rj = r["peak_force_N"], r["rmsj"]
        for src in ("rule", "network"):
            k = f"vic_{src}"
            f = r[f"findings_{src}"]
            loop = r[f"{src}_in_loop"]
            cells = [
                r["walk"],
                src,
                f"{pk['iic_low']:.0f} / {pk['iic_high']:.0f} / {pk[k]:.0f}",
                f"{rj['iic_low']:.3g} / {rj['iic_high']:.3g} / {rj[k]:.3g}",
            ]
            cells += [
                f"{f['ratios'][key]:.2f} {'✓' if f['holds'][key] else '✗'}" for _, key in FINDINGS
            ]
            cells += [
                f"{100 * loop['accuracy']:.2f} %",
                f"{loop['flips']['network_per_s']:.2f} ({loop['flips']['true_per_s']:.2f})",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    return lines


DELAYS = (("delay_touchdown", "touchdown"), ("delay_cm_st", "CM→ST"), ("delay_liftoff", "lift-off"))
"""The phase-detection delays of a report: key and name."""


def delay_lines(rep: dict[str, Any]) -> list[str]:
    """One line per phase-detection delay of a report (median, mean, p90, range, matched)."""
    out = []
    for key, name in DELAYS:
        d = rep[key]
        if d.get("matched", 0):
            out.append(
                f"Delay at {name}: median {d['median_ms']:.1f} ms, mean {d['mean_ms']:.2f}, "
                f"p90 {d['p90_ms']:.1f}, range {d['min_ms']:.0f} … {d['max_ms']:.0f} ms "
                f"({d['matched']} of {d['events']} matched, {d['missed']} missed)"
            )
        else:
            out.append(f"Delay at {name}: no event matched ({d['events']} events)")
    return out


def held_out_lines(rep: dict[str, Any]) -> list[str]:
    """Markdown lines of the held-out classification, delays and flips."""
    lines = [f"Accuracy: {100 * rep['accuracy']:.2f} %", ""]
    lines.append("| class | precision | recall | F1 | support |")
    lines.append("|---|---|---|---|---|")
    for c, x in rep["per_class"].items():
        lines.append(
            f"| {c} | {x['precision']:.4f} | {x['recall']:.4f} | {x['f1']:.4f} | {x['support']} |"
        )
    lines.append("")
    lines.append("Confusion (rows truth, columns network; SW, CM, ST):")
    lines.append("")
    for row in rep["confusion"]:
        lines.append("    " + "  ".join(f"{v:7d}" for v in row))
    lines.append("")
    lines += delay_lines(rep)
    f = rep["flips"]
    lines.append(
        f"Label changes: network {f['network_per_s']:.2f}/s, truth {f['true_per_s']:.2f}/s "
        f"(spurious {f['spurious_per_s']:.2f}/s); min_dwell {rep.get('min_dwell', 0)}"
    )
    lines.append("")
    return lines


__all__ = [
    "DATASET_NAME",
    "IN_LOOP_RECORDINGS",
    "MODEL_NAME",
    "evaluate_model",
    "in_loop",
    "jsonable",
    "load_model",
    "report_markdown",
    "test_report",
    "train_pipeline",
]
