"""``srlvic faults``: the fault matrix, faults × controllers × recordings, against clean runs."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from srlvic.cli.common import fail, user_errors


def _select(faults: tuple[Any, ...], names: list[str] | None) -> tuple[Any, ...]:
    if not names:
        return faults
    known = [f.name for f in faults]
    for n in names:
        if n not in known:
            raise fail(f"--fault {n}: not a row of the matrix (rows: {', '.join(known)})")
    return tuple(f for f in faults if f.name in names)


def register(app: typer.Typer) -> None:
    """Add ``faults`` to the ``srlvic`` command."""

    @app.command("faults")
    @user_errors
    def faults_cmd(
        gait: Annotated[
            list[str] | None,
            typer.Option(
                "--gait",
                help="Recording (repeatable): a gait file, 'normative' (the bundled gait, the "
                "default) or 'shared' (every walk of the shared gait folder).",
            ),
        ] = None,
        duration: Annotated[
            float | None, typer.Option(help="Length of every run [s] (default 6.5).")
        ] = None,
        at: Annotated[
            float | None,
            typer.Option(
                "--at", help="Earliest onset of the default matrix's faults [s] (default 2.5)."
            ),
        ] = None,
        fault: Annotated[
            list[str] | None,
            typer.Option("--fault", help="Only this row of the matrix (repeatable)."),
        ] = None,
        controllers: Annotated[
            str | None, typer.Option(help="Comma-separated: iic_low,iic_high,vic.")
        ] = None,
        config: Annotated[
            Path | None,
            typer.Option(
                help="TOML configuration file; its [[faults]] tables, if any, are the rows."
            ),
        ] = None,
        set_: Annotated[
            list[str] | None,
            typer.Option("--set", help="Configuration override KEY=VALUE (repeatable)."),
        ] = None,
        supervisor: Annotated[
            bool, typer.Option(help="Run the safety supervisor (runtime.supervisor).")
        ] = True,
        rearm: Annotated[
            float,
            typer.Option(
                help="The supervisor re-arms after this long without a failed check [s] "
                "(0: a safe stop stays latched, as on the robot)."
            ),
        ] = 0.05,
        rearm_ramp: Annotated[
            float,
            typer.Option(help="After a re-arm the command ramps up from zero over this long [s]."),
        ] = 0.2,
        jobs: Annotated[
            int, typer.Option(help="Worker processes (recordings run in parallel).")
        ] = 1,
        as_json: Annotated[
            bool, typer.Option("--json", help="Print the matrix as JSON to stdout, nothing else.")
        ] = False,
        markdown: Annotated[
            Path | None, typer.Option(help="Also write the matrix as a Markdown table here.")
        ] = None,
        details: Annotated[
            Path | None,
            typer.Option(
                help="Also write every cell with its window, recovery and reasons (JSON) here."
            ),
        ] = None,
    ) -> None:
        """The fault matrix: every fault × controller (× recording), each against its clean run.

        A cell is stable when its run stays finite, within 2° of the joint stops, with a foot
        force at most twice the clean run's, and with the tracking error back within 5° of the
        clean run's from 1 s after the fault on (docs/reliability.md).
        """
        from srlvic.experiment import reliability as rel
        from srlvic.experiment.config import load_config, merge_dicts, parse_set

        if duration is not None and not duration > 0:
            raise fail(f"--duration {duration}: must be > 0 [s]")
        if at is not None and not at >= 0:
            raise fail(f"--at {at}: must be >= 0 [s]")
        if not rearm >= 0:
            raise fail(f"--rearm {rearm}: must be >= 0 [s] (0: latched)")
        if not 0 <= rearm_ramp <= 5:
            raise fail(f"--rearm-ramp {rearm_ramp}: must be in [0, 5] [s]")
        if jobs < 1:
            raise fail(f"--jobs {jobs}: at least 1")
        overrides = parse_set(set_)
        sim: dict[str, Any] = {"supervisor": supervisor}
        if controllers is not None:
            sim["controllers"] = [c.strip() for c in controllers.split(",") if c.strip()]
        extra = {
            "simulation": sim,
            "runtime": {
                "supervisor": {
                    "rearm_after": rearm if rearm > 0 else None,
                    "rearm_ramp": rearm_ramp,
                }
            },
        }
        overrides = merge_dicts(overrides, extra)
        cfg = load_config(config, overrides)  # validated once, before anything runs
        run_length = duration if duration is not None else rel.DEFAULT_DURATION
        faults = cfg.faults or rel.default_faults(at if at is not None else rel.DEFAULT_ONSET)
        faults = _select(faults, fault)
        cases = rel.gait_cases(gait or ["normative"])
        tasks = [
            rel.MatrixTask(
                str(config) if config is not None else None,
                overrides,
                case,
                faults,
                cfg.simulation.controllers,
                run_length,
                at_touchdown={} if cfg.faults else rel.PLACED_AT_TOUCHDOWN,
            )
            for case in cases
        ]
        total = len(tasks) * len(faults) * len(cfg.simulation.controllers)
        done = [0]

        def progress(what: str) -> None:
            done[0] += 1 if jobs == 1 else len(faults) * len(cfg.simulation.controllers)
            print(f"srlvic: faults [{done[0]}/{total}] {what}", file=sys.stderr, flush=True)

        cells = rel.run_matrix(tasks, jobs=jobs, progress=progress)
        if markdown is not None:
            markdown.write_text(rel.matrix_markdown(cells))
        if details is not None:
            cells_out = [rel.cell_details(c) for c in cells]
            details.write_text(json.dumps(cells_out, indent=1, allow_nan=False) + "\n")
        doc = rel.matrix_json(cells)
        if as_json:
            sys.stdout.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
            return
        _print_table(rel.matrix_rows(cells), doc["summary"], len(cases))


def _print_table(rows: list[dict[str, str]], summary: dict[str, int], n_gaits: int) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"Fault matrix ({n_gaits} recording(s); each cell against its clean run)")
    hidden = ("notes", "excess error °", "recovery s", "hip K in window (clean) N·m/rad")
    cols = [c for c in rows[0] if c not in hidden] if rows else []
    for c in cols:
        t.add_column(c, justify="left" if c in ("fault", "controller", "trips") else "right")
    for r in rows:
        t.add_row(*(r[c] for c in cols))
    console = Console()
    console.print(t)
    console.print(
        f"{summary['cells']} cells: {summary['unstable']} unstable, "
        f"{summary['limit_violations']} torque-limit violations"
    )
    for r in rows:
        if r["notes"]:
            console.print(f"  {r['fault']} / {r['controller']}: {r['notes']}")


__all__ = ["register"]
