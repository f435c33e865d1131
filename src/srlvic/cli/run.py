"""``srlvic run`` and ``srlvic replay``: the controllers in the 1 kHz runtime, and its logs.

``srlvic run --device sim|can [--bus virtual --emulate] --duration S [--config F] [--log FILE]
[--json]`` runs one controller on a device with a live status line on stderr; ``--json`` prints
``{"loop": {...}, "summary": {...}, "safety": {"trips": [...]}, "log": path}``.
``srlvic replay LOG [--json] [--figures DIR]`` recomputes the ``simulate`` summary (and figures)
from a run log, also from one cut short by a crash.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from srlvic.cli.common import fail, user_errors


def _summary(log: Any, threshold: float) -> dict[str, Any]:
    """The simulate summary of a runtime log; rows without an interaction force (skipped
    ticks) are interpolated, and a log with none at all (hardware without a mount force sensor)
    reports the force metrics as null."""
    import numpy as np

    from srlvic.experiment.metrics import summarize
    from srlvic.sim.runner import RunLog

    f = log["f_int"]
    good = np.isfinite(f).all(axis=1)
    if good.all():
        return summarize(log, threshold)
    data = {k: v.copy() for k, v in log.data.items()}
    t = data["t"]
    if good.any():
        for name, arr in data.items():
            if arr.dtype.kind != "f" or name == "t":
                continue
            cols = arr.reshape(arr.shape[0], -1)
            for j in range(cols.shape[1]):
                ok = np.isfinite(cols[:, j])
                if ok.any() and not ok.all():
                    cols[:, j] = np.interp(t, t[ok], cols[ok, j])
        out = summarize(RunLog(log.controller, data, log.dt, log.meta), threshold)
        out["interpolated_rows"] = int((~good).sum())
        return out
    data["f_int"][:] = 0.0
    data["foot"][:] = 0.0
    out = summarize(RunLog(log.controller, data, log.dt, log.meta), threshold)
    for key in ("peak_force_N", "rmsj", "impact_N_per_s", "rise_time_s"):
        out[key] = {"mean": None, "sd": None}
    out["note"] = "no interaction force in the log (no mount force sensor): force metrics null"
    return out


def _device(name: str, bus: str | None, emulate: bool, cfg: Any, scenario: Any) -> Any:
    """The device of ``srlvic run``."""
    rt = cfg.runtime
    seed = cfg.simulation.seed
    if name == "sim":
        if bus is not None or emulate:
            raise fail("--bus and --emulate apply to --device can only")
        from srlvic.runtime.devices.sim import SimDevice

        return SimDevice(scenario, rt.sim, seed)
    if name != "can":
        raise fail(f"--device {name!r}: expected 'sim' or 'can'")
    can_params = rt.can if bus is None else rt.can.replace(interface=bus)
    if emulate:
        if can_params.interface != "virtual":
            raise fail(f"--emulate needs --bus virtual (got {can_params.interface!r})")
        from srlvic.runtime.devices.can.emulator import EmulatedCanRobot

        can_params = can_params.replace(channel=f"srlvic-emulated-{id(scenario)}")
        return EmulatedCanRobot(scenario, can_params, rt.sim, seed).device()
    from srlvic.runtime.devices.can.driver import CanDevice

    return CanDevice(can_params)


def prepare_run(
    config: Path | None,
    duration: float,
    controller: str | None,
    seed: int | None,
    runtime: dict[str, Any] | None = None,
) -> tuple[Any, Any, Any]:
    """Configuration, prepared scenario and controller of a run (``runtime``: overrides of the
    ``[runtime]`` section)."""
    from srlvic.experiment.assemble import make_controller, prepare
    from srlvic.experiment.config import load_config, merge_dicts

    over: dict[str, Any] = {"simulation": {"duration": duration}}
    if runtime:
        over["runtime"] = dict(runtime)
    if seed is not None:
        over["simulation"]["seed"] = seed
    if controller is not None:
        over = merge_dicts(over, {"runtime": {"controller": controller}})
    cfg = load_config(config, over)
    prepared = prepare(cfg)
    cfg = prepared.config
    ctrl = make_controller(cfg, prepared.controller_model, cfg.runtime.controller)
    return cfg, prepared, ctrl


def run_command(
    device: str,
    bus: str | None,
    emulate: bool,
    duration: float,
    config: Path | None,
    log: Path | None,
    no_log: bool,
    as_json: bool,
    controller: str | None,
    seed: int | None,
    quiet: bool,
) -> dict[str, Any]:
    """``srlvic run``: returns the ``--json`` document."""
    from srlvic.control.supervisor import Supervisor
    from srlvic.experiment.config import config_to_toml
    from srlvic.runtime.session import Session, print_status

    if not duration > 0:
        raise fail(f"--duration {duration}: must be > 0 [s]")
    cfg, prepared, ctrl = prepare_run(config, duration, controller, seed)
    sc = prepared.scenario
    if log is None and not no_log:
        log = Path("srlvic-runs") / f"run-{time.strftime('%Y%m%d-%H%M%S')}.mcap"
    if log is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
    dev = _device(device, bus, emulate, cfg, sc)
    sup = Supervisor.for_model(cfg.runtime.supervisor, sc.srl_model, sc.dt)
    meta = {"config_toml": config_to_toml(cfg), "device_options": {"bus": bus, "emulate": emulate}}
    session = Session(
        sc, ctrl, dev, sup, cfg.runtime, duration, log, seed=cfg.simulation.seed, meta=meta,
        contact_threshold=cfg.simulation.step_threshold,
    )  # fmt: skip
    if not quiet:
        session.status = print_status
    out = session.run()
    if not quiet and sys.stderr.isatty():
        sys.stderr.write("\n")
    return {
        "loop": out.loop.summary(),
        "summary": _summary(out.log, cfg.simulation.step_threshold),
        "safety": {"trips": [t.to_dict() for t in out.trips]},
        "log": None if out.log_path is None else str(out.log_path),
    }


def _print_run(doc: dict[str, Any]) -> None:
    loop, s = doc["loop"], doc["summary"]
    late = loop["lateness_us"]
    pk = s["peak_force_N"]
    typer.echo(
        f"loop: {loop['rate_hz']:.2f} Hz, lateness p50 {late['p50']:.0f} / p99 {late['p99']:.0f} "
        f"/ max {late['max']:.0f} µs, {loop['overruns']} overruns"
    )
    if pk["mean"] is not None:
        typer.echo(f"steps {s['steps']}, peak force {pk['mean']:.1f} ± {pk['sd']:.1f} N")
    typer.echo(
        f"swing RMSE hip {s['rmse_hip_swing_deg']:.2f}° knee {s['rmse_knee_swing_deg']:.2f}°, "
        f"faults {s['faults']}"
    )
    trips = doc["safety"]["trips"]
    typer.echo(
        "safety: no trips"
        if not trips
        else "safety: " + "; ".join(f"{t['cause']} {t['channel']} at {t['t']:.3f} s" for t in trips)
    )
    if doc["log"]:
        typer.echo(f"log: {doc['log']}")


def replay_command(path: Path, figures: Path | None, threshold: float) -> dict[str, Any]:
    """``srlvic replay``: the summary (and figures) of a run log."""
    from srlvic.runtime.log import read_log

    log, info = read_log(path)
    if log.n < 3:
        raise fail(f"{path}: only {log.n} ticks logged; nothing to summarise")
    summary = _summary(log, threshold)
    doc: dict[str, Any] = {
        "summary": summary,
        "log": {
            "path": str(path),
            "complete": info["complete"],
            "rows": info["rows"],
            "t_last": info["t_last"],
            "controller": log.controller,
            "device": info["meta"].get("device"),
        },
    }
    if info["result"] is not None:
        doc["loop"] = info["result"].get("loop")
        doc["safety"] = info["result"].get("safety")
    if figures is not None:
        from srlvic.experiment import plots

        figures.mkdir(parents=True, exist_ok=True)
        paths = []
        paths += plots.save(plots.joint_trajectories([log]), figures / "joint_trajectories")
        paths += plots.save(plots.interaction_force([log]), figures / "interaction_force")
        if log.controller == "vic":
            paths += plots.save(plots.impedance_schedule(log), figures / "vic_impedance")
        paths += plots.save(plots.step_bars({log.controller: summary}), figures / "step_metrics")
        doc["figures"] = [str(p) for p in paths]
    return doc


def _clean(obj: Any) -> Any:
    """JSON-safe: NaN and infinities become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def register(app: typer.Typer) -> None:
    """Add ``run`` and ``replay`` to the ``srlvic`` command."""

    @app.command("run")
    @user_errors
    def run_cmd(
        device: Annotated[str, typer.Option(help="sim (the plant in real time) or can.")] = "sim",
        bus: Annotated[
            str | None,
            typer.Option(help="CAN interface for --device can (socketcan, pcan, virtual …)."),
        ] = None,
        emulate: Annotated[
            bool, typer.Option("--emulate", help="Emulated motors on the virtual bus.")
        ] = False,
        duration: Annotated[float, typer.Option(help="Run length [s].")] = 120.0,
        config: Annotated[Path | None, typer.Option(help="TOML configuration file.")] = None,
        log: Annotated[
            Path | None,
            typer.Option(help="Log file (.mcap or .csv; default srlvic-runs/run-<time>.mcap)."),
        ] = None,
        no_log: Annotated[bool, typer.Option("--no-log", help="Write no log file.")] = False,
        controller: Annotated[
            str | None, typer.Option(help="iic_low, iic_high or vic (default: the config's).")
        ] = None,
        seed: Annotated[int | None, typer.Option(help="Seed of the sensor noise.")] = None,
        as_json: Annotated[
            bool, typer.Option("--json", help="Print the result as JSON on stdout.")
        ] = False,
        quiet: Annotated[bool, typer.Option("--quiet", help="No status line.")] = False,
    ) -> None:
        """Run a controller in the 1 kHz runtime on a device (simulated robot or CAN motors)."""
        doc = run_command(
            device, bus, emulate, duration, config, log, no_log, as_json, controller, seed, quiet
        )
        if as_json:
            sys.stdout.write(json.dumps(_clean(doc), indent=2) + "\n")
        else:
            _print_run(doc)

    @app.command("replay")
    @user_errors
    def replay_cmd(
        log: Annotated[Path, typer.Argument(help="Run log (.mcap or .csv).")],
        figures: Annotated[
            Path | None, typer.Option(help="Write the figures into this folder.")
        ] = None,
        threshold: Annotated[
            float, typer.Option(help="Vertical foot force that segments steps [N].")
        ] = 10.0,
        as_json: Annotated[bool, typer.Option("--json", help="Print JSON on stdout.")] = False,
    ) -> None:
        """Recompute the simulate summary (and figures) from a run log."""
        doc = replay_command(log, figures, threshold)
        if as_json:
            sys.stdout.write(json.dumps(_clean(doc), indent=2) + "\n")
            return
        s, info = doc["summary"], doc["log"]
        state = "complete" if info["complete"] else "cut short (no closing record)"
        typer.echo(f"{info['path']}: {info['rows']} ticks to t = {info['t_last']:.3f} s, {state}")
        pk = s["peak_force_N"]
        if pk["mean"] is not None:
            typer.echo(f"steps {s['steps']}, peak force {pk['mean']:.1f} ± {pk['sd']:.1f} N")
        typer.echo(
            f"swing RMSE hip {s['rmse_hip_swing_deg']:.2f}° knee {s['rmse_knee_swing_deg']:.2f}°"
        )


def bench_default(
    duration: float = 120.0, device: str = "sim", runtime: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The runtime benchmark on the default configuration (for ``srlvic bench``): the run's
    timing, and its peak force and swing tracking against ``srlvic simulate``. ``runtime``
    overrides the ``[runtime]`` section (e.g. ``{"loop": {"scheduler": "other"}}``)."""
    from srlvic.experiment.assemble import make_controller
    from srlvic.runtime.bench import bench_run
    from srlvic.sim.runner import simulate

    cfg, prepared, ctrl = prepare_run(None, duration, None, None, runtime)
    sc = prepared.scenario
    kind = cfg.runtime.controller
    ref = simulate(sc, ctrl, seed=cfg.simulation.seed, n_ticks=round(duration / sc.dt))
    return bench_run(
        sc,
        lambda: make_controller(cfg, prepared.controller_model, kind),
        duration,
        cfg.runtime,
        device,
        lambda log: _summary(log, cfg.simulation.step_threshold),
        ref,
        cfg.simulation.seed,
    )


__all__ = ["bench_default", "prepare_run", "register", "replay_command", "run_command"]
