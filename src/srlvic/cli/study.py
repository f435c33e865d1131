"""``srlvic study FILE``: expand a study file into runs, run them (locally or on Ray), aggregate."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from srlvic.cli.common import fail, user_errors


def _progress_columns() -> list[Any]:
    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return [
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn(
            "[green]{task.fields[ok]} done[/] [red]{task.fields[failed]} failed[/] "
            "{task.fields[remaining]} remaining"
        ),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    ]


def _comparisons_table(agg: Any) -> Any:
    """The paired comparisons with two or more subjects (all in report.md / comparisons.csv)."""
    from rich.table import Table

    from srlvic.experiment.study.report import fmt

    t = Table(
        title="Paired comparisons across subjects (Wilcoxon signed-rank)",
        caption="a lower: subjects with a < b; r_rb: rank-biserial (−1: a lower for all)",
    )
    short = {"iic_low": "LI", "iic_high": "HI", "vic": "VIC"}
    metric = {"rmsj": "RMSJ", "peak_force_N": "peak force"}
    for col in ("experiment", "condition", "metric", "a vs b", "N", "a lower", "p", "r_rb"):
        t.add_column(col, justify="left" if col in ("experiment", "condition") else "right")
    rows = [r for r in agg.comparisons.rows if r["metric"] in ("rmsj", "peak_force_N")]
    tested = [r for r in rows if r["n_subjects"] >= 2]
    if not tested:
        return None
    for r in tested:
        t.add_row(
            r["experiment"],
            r["condition"],
            metric[r["metric"]],
            f"{short.get(r['a'], r['a'])} vs {short.get(r['b'], r['b'])}",
            str(r["n_subjects"]),
            f"{r['a_lower']}/{r['n_subjects']}",
            fmt(r["p"]),
            fmt(r["r_rb"], 2),
        )
    return t


def _check_options(workers: int | None, attempts: int, loop: str) -> None:
    """Refuse out-of-range option values (``srlvic: error: ...``, status 2)."""
    if workers is not None and workers < 0:
        raise fail(f"--workers {workers}: must be >= 0")
    if attempts < 1:
        raise fail(f"--attempts {attempts}: must be >= 1")
    if loop not in ("compiled", "python"):
        raise fail(f"--loop {loop}: expected compiled or python")


def _print_dry_run(plan: Any, out: Path, force: bool, console: Any) -> None:
    """``--dry-run``: each experiment's grid on the console, the run counts on stdout."""
    from srlvic.experiment.study.execute import pending_runs

    todo, done = pending_runs(plan, out, force)
    for e in plan.experiments:
        rows = [r for r in plan.rows if r.experiment == e.name]
        points = {json.dumps(r.variation, sort_keys=True) for r in rows}
        seeds = {r.seed for r in rows}
        console.print(
            f"{e.name}: {len(rows)} runs = {len(e.subjects)} subjects × "
            f"{len(e.controllers)} controllers × {len(points)} variation points × "
            f"{len(seeds)} seeds; varied: {', '.join(e.variation_keys) or 'nothing'}"
        )
    typer.echo(
        f"{plan.name}: {len(plan.runs)} runs ({len(plan.rows)} table rows); "
        f"{len(done)} done, {len(todo)} to do in {out}"
    )


class _ProgressBar:
    """``run_study``'s callbacks: a progress task made on start, updated on each result."""

    def __init__(self, progress: Any, console: Any, name: str) -> None:
        self.progress = progress
        self.console = console
        self.name = name
        self.task_id: Any = None
        self.report: Any = None

    def on_start(self, report: Any) -> None:
        """Say what is skipped and shipped, then add the task."""
        n = len(report.todo)
        if report.skipped:
            self.console.print(
                f"{len(report.skipped)} of {report.total} runs already done "
                f"(skipped; --force reruns them)"
            )
        if report.inputs:
            self.console.print(
                f"read {report.inputs} input files here, shipped to the cluster "
                f"({report.input_bytes / 1e6:.1f} MB)"
            )
        self.task_id = self.progress.add_task(
            f"{self.name} [{report.backend}]", total=n, ok=0, failed=0, remaining=n
        )
        self.report = report

    def on_result(self, rec: dict[str, Any]) -> None:
        """Advance the bar; print a failed run's error."""
        report = self.report
        done = len(report.ok) + len(report.failed)
        self.progress.update(
            self.task_id,
            completed=done,
            ok=len(report.ok),
            failed=len(report.failed),
            remaining=len(report.todo) - done,
        )
        if rec["status"] != "ok":
            self.progress.console.print(f"[red]run {rec['hash']} failed:[/] {rec['error']}")

    def finished(self) -> int:
        """Runs finished so far (0 before the start)."""
        rep = self.report
        return 0 if rep is None else len(rep.ok) + len(rep.failed)


def _run_with_progress(plan: Any, out: Path, console: Any, **options: Any) -> Any:
    """Run the study under a progress bar; its report. Ctrl-C: say how to resume, status 130."""
    from rich.progress import Progress

    from srlvic.experiment.study.execute import run_study

    with Progress(*_progress_columns(), console=console, transient=False) as progress:
        bar = _ProgressBar(progress, console, plan.name)
        try:
            return run_study(plan, out, on_start=bar.on_start, on_result=bar.on_result, **options)
        except KeyboardInterrupt:
            print(
                f"srlvic: interrupted after {bar.finished()} runs (their results are kept): run "
                "the same command again to resume",
                file=sys.stderr,
            )
            raise typer.Exit(130) from None


def _aggregate_and_summarise(
    plan: Any,
    out: Path,
    report: Any,
    console: Any,
    figures: bool,
    html_report: bool,
    quiet: bool,
) -> None:
    """Write the tables, report and figures; print the comparisons and a summary line. Status 1
    if a table row has no result."""
    from rich.console import Console

    from srlvic.experiment.study.outputs import aggregate

    agg = aggregate(plan, out, figures=figures, html=html_report)
    if not quiet:
        table = _comparisons_table(agg)
        if table is not None:
            Console().print(table)
        else:
            console.print("no paired comparison with two or more subjects (see report.md)")
    failed = sum(1 for r in agg.table.rows if r["status"] != "ok")
    typer.echo(
        f"{plan.name}: {len(report.ok)} runs done now, {len(report.skipped)} before, "
        f"{len(report.failed)} failed, in {report.elapsed_s:.1f} s; results in {out}"
    )
    if failed:
        print(
            f"srlvic: {failed} table rows without a result (see {out / 'report.md'})",
            file=sys.stderr,
        )
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add ``study`` to the ``srlvic`` command."""

    @app.command("study")
    @user_errors
    def study_cmd(
        file: Annotated[Path, typer.Argument(help="Study file (TOML; see docs/studies.md).")],
        out: Annotated[
            Path | None,
            typer.Option(help="Output folder (default: srlvic-studies/<study name>)."),
        ] = None,
        workers: Annotated[
            int | None,
            typer.Option(
                "--workers",
                "-j",
                help="Local worker processes (default: all cores; 0: in this process).",
            ),
        ] = None,
        ray: Annotated[
            str | None,
            typer.Option(
                "--ray",
                help="Run as Ray tasks: a cluster ADDRESS, 'auto' (the running cluster) or "
                "'local' (start Ray here). Needs pip install 'srlvic[cluster]'.",
            ),
        ] = None,
        attempts: Annotated[
            int,
            typer.Option(
                help="Times a run is started when its worker process or Ray node dies, before "
                "it is recorded as failed.",
            ),
        ] = 3,
        force: Annotated[
            bool, typer.Option("--force", help="Rerun the runs already done.")
        ] = False,
        loop: Annotated[
            str,
            typer.Option(
                help="compiled (scenarios prepared by the workers, runs stepped in batches "
                "parallel over cores) or python (each run on the reference loop in a worker)."
            ),
        ] = "compiled",
        dry_run: Annotated[
            bool,
            typer.Option("--dry-run", help="Validate and expand the study, print it, run nothing."),
        ] = False,
        figures: Annotated[bool, typer.Option(help="Write the figures.")] = True,
        html_report: Annotated[
            bool, typer.Option("--report/--no-report", help="Write report.html.")
        ] = True,
        quiet: Annotated[
            bool, typer.Option("--quiet", "-q", help="No progress bar or tables.")
        ] = False,
    ) -> None:
        """Run a study: every run of a grid of gait sources, controllers and parameter variations.

        Runs already done in the output folder are skipped (resume); each run's record is written
        as it finishes; a failing run is recorded and the others go on. At the end: table.csv /
        table.parquet, conditions.csv, comparisons.csv, report.md and figures/. Exit status 1 if a
        run failed.
        """
        from rich.console import Console

        from srlvic.experiment.study.spec import load_study

        _check_options(workers, attempts, loop)
        plan = load_study(file)
        out = out if out is not None else Path("srlvic-studies") / plan.name
        console = Console(stderr=True, quiet=quiet)
        if dry_run:
            _print_dry_run(plan, out, force, console)
            return
        report = _run_with_progress(
            plan, out, console, workers=workers, ray=ray, force=force, attempts=attempts, loop=loop
        )
        _aggregate_and_summarise(plan, out, report, console, figures, html_report, quiet)


__all__ = ["register"]
