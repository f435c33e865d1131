"""``srlvic simulate`` and ``srlvic config``: the paper's simulation study from the command line."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from srlvic.cli.common import fail, user_errors
from srlvic.cli.gait import CycleOpt, RateOpt, StrideOpt, column_map


def _overrides(
    gait: Path | None,
    cmap: Any,
    gait_keys: dict[str, Any],
    speed: float | None,
    sim_keys: dict[str, Any],
) -> dict[str, Any]:
    """Command-line options as a nested override of the configuration (``None``: not given)."""
    g: dict[str, Any] = {k: v for k, v in gait_keys.items() if v is not None}
    if gait is not None:
        g["file"] = str(gait)
    if isinstance(cmap, str):
        g["preset"] = cmap
    elif cmap is not None:
        g["columns"] = cmap
    if speed is not None:
        g["speed_m_s"] = speed
        if gait is not None:
            g["use_file_speed"] = False
    s = {k: v for k, v in sim_keys.items() if v is not None}
    if "controllers" in s:
        s["controllers"] = [c.strip() for c in s["controllers"].split(",") if c.strip()]
    out: dict[str, Any] = {}
    if g:
        out["gait"] = g
    if s:
        out["simulation"] = s
    return out


ATTENTION = ("seam jump", "cut short")
"""Notes of the recording that ``srlvic simulate`` prints (on stderr): how a cycle was closed,
what was dropped from a file."""


def register(app: typer.Typer) -> None:
    """Add ``simulate`` and ``config`` to the ``srlvic`` command."""

    @app.command("simulate")
    @user_errors
    def simulate_cmd(
        gait: Annotated[
            Path | None,
            typer.Option(
                "--gait",
                help="Gait recording (OpenSim .mot/.sto, CSV, WBDS .txt); default: the bundled "
                "normative gait.",
            ),
        ] = None,
        fmt: Annotated[
            str | None,
            typer.Option("--format", help="auto, opensim, imu, wbds, gaitprint or csv."),
        ] = None,
        preset: Annotated[
            str | None, typer.Option("--preset", help="CSV column-map preset (gaitprint).")
        ] = None,
        column: Annotated[
            list[str] | None,
            typer.Option(
                "--column", help="CSV column map entry signal=column[:unit[:sign]] (repeatable)."
            ),
        ] = None,
        columns_file: Annotated[
            Path | None,
            typer.Option("--columns", help="TOML file with a column map ([columns])."),
        ] = None,
        align_offset: Annotated[
            str | None,
            typer.Option("--align-offset", help="CSV: remove a constant offset from left/right."),
        ] = None,
        start: Annotated[float | None, typer.Option(help="Trim the recording: start [s].")] = None,
        end: Annotated[float | None, typer.Option(help="Trim the recording: end [s].")] = None,
        healthy_side: Annotated[
            str | None, typer.Option(help="Healthy leg: left or right.")
        ] = None,
        speed: Annotated[
            float | None,
            typer.Option(
                help="Walking speed [m/s] (default 0.556 = 2.0 km/h for the normative gait; a "
                "file's own speed otherwise)."
            ),
        ] = None,
        leg_length: Annotated[
            float | None, typer.Option("--leg-length", help="Subject's leg length [m].")
        ] = None,
        rate: RateOpt = None,
        cycle: CycleOpt = False,
        stride_time: StrideOpt = None,
        reference: Annotated[
            str | None, typer.Option(help="Reference estimator: phase or clme.")
        ] = None,
        duration: Annotated[
            float | None, typer.Option(help="Trial length [s] (default 120).")
        ] = None,
        controllers: Annotated[
            str | None, typer.Option(help="Comma-separated: iic_low,iic_high,vic.")
        ] = None,
        config: Annotated[Path | None, typer.Option(help="TOML configuration file.")] = None,
        set_: Annotated[
            list[str] | None,
            typer.Option("--set", help="Configuration override KEY=VALUE (repeatable)."),
        ] = None,
        seed: Annotated[int | None, typer.Option(help="Seed of all randomness.")] = None,
        out: Annotated[
            Path | None, typer.Option(help="Results folder (default: srlvic-results/<time stamp>).")
        ] = None,
        force: Annotated[
            bool, typer.Option("--force", help="Replace a non-empty results folder.")
        ] = False,
        as_json: Annotated[
            bool,
            typer.Option("--json", help="Print summary.json to stdout and nothing else there."),
        ] = False,
        figures: Annotated[bool, typer.Option(help="Write the figures.")] = True,
        loop: Annotated[
            str,
            typer.Option(
                help="auto (the compiled loop when it covers the run), compiled, or python (the "
                "reference loop)."
            ),
        ] = "auto",
        report: Annotated[
            bool,
            typer.Option(help="Write report.html (findings, metrics, animation, traces, figures)."),
        ] = True,
    ) -> None:
        """Run the paper's simulation study: IIC low, IIC high and VIC through a walk."""
        # the checks that need no library first: a mistake answers before the imports (≈ 3 s)
        if duration is not None and not duration > 0:
            raise fail(f"--duration {duration}: must be > 0 [s]")
        if speed is not None and not speed > 0:
            raise fail(f"--speed {speed}: must be > 0 [m/s]")
        if loop not in ("auto", "compiled", "python"):
            raise fail(f"--loop {loop}: expected auto, compiled or python")
        if out is not None and out.exists() and any(out.iterdir()) and not force:
            raise fail(f"{out}: output folder exists and is not empty (use --force)")
        from srlvic.experiment.assemble import prepare, run_controllers
        from srlvic.experiment.config import load_config, merge_dicts, parse_set

        gait_keys = {
            "format": fmt,
            "align_offset": align_offset,
            "start": start,
            "end": end,
            "healthy_side": healthy_side,
            "leg_length": leg_length,
            "reference": reference,
            "rate": rate,
            "cycle": True if cycle else None,
            "stride_time": stride_time,
        }
        sim_keys = {"duration": duration, "controllers": controllers, "seed": seed}
        cmap = column_map(column, columns_file, preset)
        options = _overrides(gait, cmap, gait_keys, speed, sim_keys)
        cfg = load_config(config, merge_dicts(parse_set(set_), options))
        if out is None:
            out = Path("srlvic-results") / time.strftime("%Y%m%d-%H%M%S")
        if out.exists() and any(out.iterdir()) and not force:
            raise fail(f"{out}: output folder exists and is not empty (use --force)")
        # the report's animation will render in a second process: start it now, so that its
        # imports overlap the preparation (one core idles then)
        helper = report_helper(report and figures)
        try:
            prepared = prepare(cfg)
            for note in prepared.recording.notes:
                if any(word in note for word in ATTENTION):
                    print(f"srlvic: note: {note}", file=sys.stderr)
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            console = Console(stderr=True, quiet=as_json)
            with Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeRemainingColumn(),
                console=console,
                transient=as_json,
            ) as progress:
                tasks: dict[str, Any] = {}

                def on_progress(kind: str, done: int, total: int) -> None:
                    if kind not in tasks:
                        tasks[kind] = progress.add_task(f"{kind:9s}", total=total)
                    progress.update(tasks[kind], completed=done)

                results = run_controllers(cfg, prepared, on_progress, loop=loop)
            for kind, log in results.logs.items():
                if log.meta.get("loop_reason") and loop == "auto":
                    console.print(f"{kind}: Python loop ({log.meta['loop_reason']})")
            write_outputs(results, out, force, figures, report, prepared.recording, console, helper)
        finally:
            if helper is not None:
                helper.shutdown(cancel_futures=True)
        if as_json:
            sys.stdout.write(json.dumps(results.summary_json(), indent=2) + "\n")
            return
        from srlvic.experiment.tables import summary_table

        terminal = Console()
        terminal.print(summary_table(results.summaries, terminal))
        rec = prepared.recording
        Console().print(
            f"gait: {rec.provenance.source} ({rec.speed_m_s:.3f} m/s, "
            f"{'treadmill' if rec.treadmill else 'overground'}); results in {out}"
            + (f" (open {out / 'report.html'})" if report else "")
        )

    @app.command("config")
    @user_errors
    def config_cmd(
        config: Annotated[
            Path | None, typer.Option(help="Show this file merged with the defaults.")
        ] = None,
        set_: Annotated[
            list[str] | None,
            typer.Option("--set", help="Configuration override KEY=VALUE (repeatable)."),
        ] = None,
    ) -> None:
        """Print the default configuration (or a file's resolved configuration, with the
        ``--set`` overrides) as TOML."""
        from srlvic.experiment.config import config_to_toml, load_config, parse_set

        typer.echo(config_to_toml(load_config(config, parse_set(set_))), nl=False)


__all__ = ["register"]


def report_helper(wanted: bool) -> Any:
    """A worker process for the report's animation (``None`` unless ``wanted`` and two cores or
    more are there), already importing what it needs."""
    if not wanted or len(_cores()) < 2:
        return None
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"))
    pool.submit(_warm_up)
    return pool


def _warm_up() -> None:
    import srlvic.experiment.animate
    import srlvic.experiment.report  # noqa: F401


def write_outputs(
    results: Any,
    out: Path,
    force: bool,
    figures: bool,
    report: bool,
    recording: Any,
    console: Any,
    helper: Any = None,
) -> None:
    """The results folder, its figures and its report. With a ``helper`` process
    (:func:`report_helper`) the report's animation renders there while this one draws the
    figures (each takes about 10 s on a slow machine); the files are the same either way."""
    from srlvic.experiment.assemble import write_figures, write_results

    parallel = report and figures and helper is not None
    write_results(results, out, force=force, figures=figures and not parallel)
    if not report:
        return
    from srlvic.experiment.report import write_run_report

    if not parallel:
        with console.status("writing report.html"):
            write_run_report(out, recording=recording)
        return
    import shutil
    import tempfile
    from concurrent.futures.process import BrokenProcessPool

    from srlvic.experiment.animate import default_video_suffix
    from srlvic.experiment.report import render_walk

    tmp = Path(tempfile.mkdtemp(prefix="srlvic-walk-"))
    try:
        try:
            job = helper.submit(render_walk, out, tmp / f"walk{default_video_suffix()}", recording)
        except BrokenProcessPool:  # the helper died (a script without a __main__ guard …)
            job = None
        with console.status("drawing the figures (the animation renders beside)"):
            write_figures(results, out)
        with console.status("writing report.html"):
            try:
                walk = job.result() if job is not None else None
            except BrokenProcessPool:
                walk = None  # rendered here instead
            write_run_report(out, recording=recording, walk=walk)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cores() -> set[int]:
    import os

    try:
        return os.sched_getaffinity(0)
    except AttributeError:  # not Linux
        return set(range(os.cpu_count() or 1))
