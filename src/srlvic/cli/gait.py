"""Command line of the gait module: ``srlvic gait show``, ``srlvic gait compare``, ``srlvic calibrate``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from srlvic.cli.common import user_errors

if TYPE_CHECKING:
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from srlvic.gait.io.load import LoadOptions
    from srlvic.gait.reference.clme import CLMECalibration

gait_app = typer.Typer(
    help="Gait recordings: show what a file holds, compare reference estimators.",
    no_args_is_help=True,
)

FileArg = Annotated[Path | None, typer.Argument(help="Gait file (omit for the normative gait).")]
FormatOpt = Annotated[
    str, typer.Option("--format", help="auto, opensim, imu, wbds, gaitprint or csv.")
]
PresetOpt = Annotated[
    str | None, typer.Option("--preset", help="CSV column-map preset (gaitprint).")
]
ColumnOpt = Annotated[
    list[str] | None,
    typer.Option("--column", help="CSV column map entry signal=column[:unit[:sign]] (repeatable)."),
]
ColumnsFileOpt = Annotated[
    Path | None,
    typer.Option("--columns", help="TOML file with a column map ([columns] or [gait.columns])."),
]
OffsetOpt = Annotated[
    str | None,
    typer.Option("--align-offset", help="CSV: remove a constant offset from 'left' or 'right'."),
]
SideOpt = Annotated[str, typer.Option("--healthy-side", help="left or right.")]
StartOpt = Annotated[float, typer.Option("--start", help="Start of the part used [s].")]
EndOpt = Annotated[float | None, typer.Option("--end", help="End of the part used [s].")]
SpeedOpt = Annotated[
    float | None, typer.Option("--speed", help="Walking speed [m/s] (default: the file's).")
]
LegOpt = Annotated[float | None, typer.Option("--leg-length", help="Leg length [m] (default 0.9).")]
RateOpt = Annotated[
    float | None,
    typer.Option("--rate", help="Samples per second [Hz] of a table without a time column."),
]
CycleOpt = Annotated[
    bool,
    typer.Option(
        "--cycle",
        help="The file (or its --start/--end part) is one gait cycle, heel strike to heel "
        "strike: loop it as a cycle.",
    ),
]
StrideOpt = Annotated[
    float | None,
    typer.Option(
        "--stride-time",
        help="Duration [s] of the one gait cycle a table without time holds (default: from "
        "the walking speed and the leg length, as for WBDS).",
    ),
]


def column_map(column: list[str] | None, columns_file: Path | None, preset: str | None) -> Any:
    from srlvic.gait.io.csvfile import ColumnMap, parse_column_options

    if column and columns_file:
        raise ValueError("give --column entries or --columns FILE, not both")
    if columns_file is not None:
        import tomllib

        from srlvic.errors import read_text_file

        text = read_text_file(columns_file)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{columns_file}: not valid TOML ({exc})") from None
        table = data.get("gait", {}).get("columns") or data.get("columns") or data
        return ColumnMap.model_validate(table)
    if column:
        return ColumnMap.model_validate(parse_column_options(column))
    return preset


def _load(
    file: Path | None,
    fmt: str,
    columns: Any,
    align_offset: str | None,
    opts: Any,
    duration: float = 10.0,
) -> Any:
    """The file through ``load_gait`` with load options ``opts``, or the normative gait."""
    if file is None:
        from srlvic.gait.reference.normative import DEFAULT_SPEED, normative_gait

        return normative_gait(
            speed_m_s=opts.speed if opts.speed is not None else DEFAULT_SPEED,
            duration=duration,
            leg_length=opts.leg_length,
            healthy_side=opts.healthy_side,
            rate=200.0,
        )
    from srlvic.gait.io.load import load_gait

    return load_gait(file, opts, format=fmt, columns=columns, align_offset=align_offset)


def _stats(x: np.ndarray) -> str:
    import numpy as np

    d = np.degrees(x)
    return f"{d.min():6.1f} … {d.max():6.1f}"


@gait_app.command("show")
@user_errors
def show(
    file: FileArg = None,
    fmt: FormatOpt = "auto",
    preset: PresetOpt = None,
    column: ColumnOpt = None,
    columns_file: ColumnsFileOpt = None,
    align_offset: OffsetOpt = None,
    healthy_side: SideOpt = "left",
    start: StartOpt = 0.0,
    end: EndOpt = None,
    speed: SpeedOpt = None,
    leg_length: LegOpt = None,
    rate: RateOpt = None,
    cycle: CycleOpt = False,
    stride_time: StrideOpt = None,
    figure: Annotated[
        Path | None,
        typer.Option("--figure", help="Save a figure of both legs and the torso (PNG, PDF, SVG)."),
    ] = None,
) -> None:
    """Print what a gait file holds (signals, duration, rate, strides, speed, torso method)."""
    from rich.console import Console

    opts = _load_options(
        healthy_side=healthy_side,
        start=start,
        end=end,
        speed=speed,
        leg_length=leg_length,
        rate=rate,
        cycle=cycle,
        stride_time=stride_time,
    )
    rec = _load(file, fmt, column_map(column, columns_file, preset), align_offset, opts)
    con = Console()
    _print_provenance(con, rec)
    con.print(_info_table(rec))
    con.print(_signal_table(rec))
    for note in rec.notes:
        con.print(f"note: {note}")
    if figure is not None:
        save_figure(rec, figure)
        con.print(f"figure: {figure}")


def _load_options(**fields: Any) -> LoadOptions:
    """The command's load options validated as ``LoadOptions`` (keys in the order given)."""
    from srlvic.gait.io.load import LoadOptions

    return LoadOptions.model_validate(fields)


def _print_provenance(con: Console, rec: Any) -> None:
    """The recording's source and subject in bold, then its citation and license if known."""
    p = rec.provenance
    con.print(f"[bold]{p.source}[/bold]" + (f" — {p.subject}" if p.subject else ""))
    if p.citation:
        con.print(f"source: {p.citation}" + (f" ({p.license})" if p.license else ""))


def _info_table(rec: Any) -> Table:
    """Duration, legs, strides, heel strikes, speed and torso of a recording (no header)."""
    import numpy as np
    from rich.table import Table

    info = Table(show_header=False, box=None)
    info.add_row("duration", f"{rec.duration:.3f} s, {rec.n} samples at {rec.rate:.1f} Hz")
    info.add_row(
        "healthy leg",
        f"{rec.healthy_side}; other leg {'recorded' if rec.srl_side is not None else 'not recorded'}",
    )
    info.add_row(
        "strides",
        f"{rec.n_strides} (healthy), stride time {rec.stride_time:.3f} s"
        + (f" ± {np.std(np.diff(rec.heel_strikes)):.3f}" if rec.n_strides > 1 else ""),
    )
    info.add_row("heel strikes", rec.events_source or "—")
    info.add_row(
        "speed",
        f"{rec.speed_m_s:.3f} m/s ({rec.speed_m_s * 3.6:.2f} km/h), {'treadmill' if rec.treadmill else 'overground'}",
    )
    info.add_row("torso", rec.torso.method)
    z = rec.torso.p[:, 2]
    info.add_row("torso height", f"{z.mean():.3f} m, {100 * np.ptp(z):.1f} cm peak-to-peak")
    return info


def _signal_table(rec: Any) -> Table:
    """Range (min … max, degrees) of each leg's hip and knee and of the torso pitch."""
    import numpy as np
    from rich.table import Table
    from scipy.spatial.transform import Rotation

    tab = Table(title="signals (deg)")
    tab.add_column("signal")
    tab.add_column("min … max")
    tab.add_row(f"hip ({rec.healthy_side}, healthy)", _stats(rec.healthy.hip))
    tab.add_row(f"knee ({rec.healthy_side}, healthy)", _stats(rec.healthy.knee))
    if rec.srl_side is not None:
        other = "right" if rec.healthy_side == "left" else "left"
        tab.add_row(f"hip ({other})", _stats(rec.srl_side.hip))
        tab.add_row(f"knee ({other})", _stats(rec.srl_side.knee))
    pitch = np.asarray(Rotation.from_quat(rec.torso.quat).as_euler("ZYX"))[:, 1]
    tab.add_row("torso pitch", _stats(pitch))
    return tab


def save_figure(rec: Any, path: Path) -> None:
    """Both legs' hip and knee, and the torso's height and pitch, over time (matplotlib, Agg)."""
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial.transform import Rotation

    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    other = "right" if rec.healthy_side == "left" else "left"
    for ax, name in zip(axes[:2], ("hip", "knee"), strict=True):
        ax.plot(
            rec.t, np.degrees(getattr(rec.healthy, name)), label=f"{rec.healthy_side} (healthy)"
        )
        if rec.srl_side is not None:
            ax.plot(rec.t, np.degrees(getattr(rec.srl_side, name)), label=f"{other}")
        ax.set_ylabel(f"{name} flexion [deg]")
        for ts in rec.heel_strikes:
            ax.axvline(ts, color="0.8", lw=0.6, zorder=0)
        ax.legend(loc="upper right", fontsize=8)
    axes[2].plot(rec.t, 100 * (rec.torso.p[:, 2] - rec.torso.p[:, 2].mean()))
    axes[2].set_ylabel("torso height − mean [cm]")
    pitch = np.degrees(np.asarray(Rotation.from_quat(rec.torso.quat).as_euler("ZYX"))[:, 1])
    axes[3].plot(rec.t, pitch)
    axes[3].set_ylabel("torso pitch [deg]")
    axes[3].set_xlabel("time [s]")
    fig.suptitle(
        f"{rec.provenance.source}: {rec.speed_m_s:.2f} m/s, stride {rec.stride_time:.2f} s",
        fontsize=10,
    )
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)


def _score_table(title: str, scores: dict[str, Any]) -> Any:
    from rich.table import Table

    tab = Table(title=title)
    for col in (
        "estimator",
        "hip RMSE [°]",
        "hip R²",
        "knee RMSE [°]",
        "knee R²",
        "lag at HS [ms]",
    ):
        tab.add_column(col, justify="right" if col != "estimator" else "left")
    for name, s in scores.items():
        tab.add_row(
            name,
            f"{s.hip.rmse:.2f}",
            f"{s.hip.r2:.3f}",
            f"{s.knee.rmse:.2f}",
            f"{s.knee.r2:.3f}",
            f"{s.lag_ms:.0f}",
        )
    return tab


GaitOpt = Annotated[
    list[Path], typer.Option("--gait", help="Recording with both legs (repeatable).")
]


@gait_app.command("compare")
@user_errors
def compare_cmd(
    gait: GaitOpt,
    fmt: FormatOpt = "auto",
    preset: PresetOpt = None,
    align_offset: OffsetOpt = None,
    healthy_side: SideOpt = "left",
    holdout: Annotated[float, typer.Option(help="Fraction of each walk's strides held out.")] = 0.3,
) -> None:
    """Compare the phase estimator, CLME and the half-stride baseline on recordings."""
    from rich.console import Console

    from srlvic.gait.io.load import LoadOptions
    from srlvic.gait.reference.calibrate import compare

    opts = LoadOptions.model_validate({"healthy_side": healthy_side})
    recs = [_load(f, fmt, preset, align_offset, opts) for f in gait]
    con = Console()
    for c in compare(recs, holdout=holdout):
        con.print(_score_table(c.protocol, c.scores))


def calibrate(
    gait: GaitOpt,
    out: Annotated[Path, typer.Option("--out", help="Calibration JSON to write.")],
    kind: Annotated[str, typer.Option("--kind", help="clme (paper Eq. Gait1) or phase.")] = "clme",
    fmt: FormatOpt = "auto",
    preset: PresetOpt = None,
    column: ColumnOpt = None,
    columns_file: ColumnsFileOpt = None,
    align_offset: OffsetOpt = None,
    healthy_side: SideOpt = "left",
    start: StartOpt = 0.0,
    end: EndOpt = None,
    rate: RateOpt = None,
    cycle: CycleOpt = False,
    stride_time: StrideOpt = None,
    holdout: Annotated[
        float, typer.Option(help="Fraction of each walk's strides held out for the report.")
    ] = 0.3,
    affine: Annotated[
        bool, typer.Option("--affine/--linear", help="CLME: with a bias term (or C alone).")
    ] = True,
    ridge: Annotated[float, typer.Option(help="CLME: ridge penalty on standardised inputs.")] = 0.0,
    symmetric: Annotated[
        bool, typer.Option(help="Phase: drop the calibrated left/right asymmetry.")
    ] = False,
) -> None:
    """Fit a reference calibration (CLME or phase) on recordings with both legs; print and save it."""
    from rich.console import Console

    from srlvic.gait.reference.calibrate import fit_calibration

    _check_kind(kind)
    opts = _load_options(
        healthy_side=healthy_side,
        start=start,
        end=end,
        rate=rate,
        cycle=cycle,
        stride_time=stride_time,
    )
    columns = column_map(column, columns_file, preset)
    recs = [_load(f, fmt, columns, align_offset, opts) for f in gait]
    cal = fit_calibration(
        recs,
        kind,
        holdout=holdout,
        affine=affine,
        ridge=ridge,
        symmetric=symmetric,
        tool="srlvic calibrate",
    )
    con = Console()
    _print_calibration(con, kind, len(recs), cal)
    _save_calibration(con, cal, out)


def _check_kind(kind: str) -> None:
    """Raise ``ValueError`` unless ``kind`` is a calibration kind (``KINDS``)."""
    from srlvic.gait.reference.calibrate import KINDS

    if kind not in KINDS:
        raise ValueError(f"--kind {kind!r}: must be one of {', '.join(KINDS)}")


def _print_calibration(con: Console, kind: str, n_recs: int, cal: Any) -> None:
    """The fit's split, its parameters (CLME's C and b, or the phase's timing) and fit report."""
    from srlvic.gait.reference.clme import CLMECalibration

    con.print(f"[bold]{kind}[/bold] calibration on {n_recs} recording(s): {cal.info['split']}")
    if isinstance(cal, CLMECalibration):
        con.print(_clme_table(cal))
    else:
        con.print(f"stride time {cal.stride_time:.3f} s, step phase {cal.step_phase:.3f}")
    if cal.report is not None:
        con.print(_score_table("fit report", {kind: cal.report}))


def _clme_table(cal: CLMECalibration) -> Table:
    """CLME's matrix C, one row per estimated signal, with the bias b as the last column."""
    from rich.table import Table

    tab = Table(title="C (x̂_s = C x_h + b; rad, rad/s)")
    for col in ("", "θ_hip", "θ_knee", "θ̇_hip", "θ̇_knee", "b"):
        tab.add_column(col, justify="right")
    names = ("θ_hip", "θ_knee", "θ̇_hip", "θ̇_knee")
    for name, row, b in zip(names, cal.C, cal.bias, strict=True):
        tab.add_row(name, *(f"{v:+.3f}" for v in row), f"{b:+.3f}")
    return tab


def _save_calibration(con: Console, cal: Any, out: Path) -> None:
    """Write the calibration JSON to ``out`` and say so."""
    from srlvic.gait.reference.estimators import save_calibration

    save_calibration(cal, out)
    con.print(f"wrote {out}")


def register(app: typer.Typer) -> None:
    """Add ``gait`` and ``calibrate`` to the ``srlvic`` command."""
    app.add_typer(gait_app, name="gait")
    app.command("calibrate")(user_errors(calibrate))


__all__ = ["calibrate", "compare_cmd", "gait_app", "register", "save_figure", "show"]
