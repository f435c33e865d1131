"""A study's report: ``report.md`` (Markdown) and ``report.html`` (one self-contained page).

Both hold the runs, the conditions and the paired comparisons; the page adds the paper's findings
per condition (on the condition's means, and per subject), the figures (the per-subject figure of
the paper's Fig. ExpDisplay first), the gait sources with their licences, the study file, the
command that reruns it and the versions (the page's parts: :mod:`srlvic.experiment.report`).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from srlvic.experiment.study.aggregate import Aggregate
from srlvic.experiment.study.runs import STATUS_OK
from srlvic.experiment.study.spec import StudyPlan

REPORT_METRICS = {"rmsj": "RMSJ [N/s²]", "peak_force_N": "peak force [N]"}


def fmt(v: Any, digits: int = 3) -> str:
    """A number for a table (``–`` when missing)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def comparison_rows(
    agg: Aggregate, metrics: tuple[str, ...] = tuple(REPORT_METRICS)
) -> list[list[str]]:
    """Rows of the comparisons table as text (experiment, condition, metric, a vs b, N, ...)."""
    rows = []
    for r in agg.comparisons.rows:
        if r["metric"] not in metrics:
            continue
        rows.append(
            [
                r["experiment"],
                r["condition"],
                r["metric"],
                f"{r['a']} vs {r['b']}",
                str(r["n_subjects"]),
                f"{fmt(r['mean_a'])} ± {fmt(r['sd_a'], 2)}",
                f"{fmt(r['mean_b'])} ± {fmt(r['sd_b'], 2)}",
                f"{r['a_lower']}/{r['n_subjects']}",
                fmt(r["W"]),
                fmt(r["p"]),
                fmt(r["r_rb"], 2),
                r["note"],
            ]
        )
    return rows


COMPARISON_HEADER = [
    "experiment",
    "condition",
    "metric",
    "a vs b",
    "N",
    "a: mean ± SD",
    "b: mean ± SD",
    "a lower",
    "W",
    "p",
    "r_rb",
    "note",
]


def write_report(plan: StudyPlan, agg: Aggregate, out: Path) -> Path:
    """Write ``out/report.md``; return its path."""
    t = agg.table
    status = [r["status"] for r in t.rows]
    lines = [f"# Study `{plan.name}`", ""]
    if plan.spec.description:
        lines += [plan.spec.description.strip(), ""]
    durations = sorted({r["duration_s"] for r in t.rows})
    lines += [
        f"{len(plan.runs)} runs ({len(t.rows)} table rows): {status.count(STATUS_OK)} ok, "
        f"{status.count('failed')} failed, {status.count('missing')} missing. "
        f"Trial duration: {', '.join(f'{d:g}' for d in durations)} s.",
        "",
        "## Experiments",
        "",
    ]
    for e in plan.experiments:
        keys = ", ".join(f"`{k}`" for k in e.variation_keys) or "none"
        lines.append(
            f"- **{e.name}**: {len(e.subjects)} subject(s) ({', '.join(e.subjects)}); "
            f"controllers {', '.join(e.controllers)}; varied: {keys}"
        )
    lines += ["", "## Conditions (mean ± SD across runs; N runs / subjects)", ""]
    header = ["experiment", "controller", "condition", "runs", "subjects"]
    header += [f"{v}" for v in REPORT_METRICS.values()]
    rows = []
    for r in agg.conditions.rows:
        rows.append(
            [
                r["experiment"],
                r["controller"],
                r["condition"],
                str(r["n_runs"]),
                str(r["n_subjects"]),
                *[f"{fmt(r[f'{m}_mean'])} ± {fmt(r[f'{m}_sd'], 2)}" for m in REPORT_METRICS],
            ]
        )
    lines += _md_table(header, rows)
    lines += [
        "",
        "## Paired comparisons across subjects",
        "",
        "Each subject's value is the mean over its seeds of the run's mean over steps. Wilcoxon "
        "signed-rank test (two-sided) of a − b; r_rb: matched-pairs rank-biserial correlation "
        "(−1: a lower for every subject, +1: higher); 'a lower': subjects with a < b. "
        "All comparisons: `comparisons.csv`.",
        "",
    ]
    lines += _md_table(COMPARISON_HEADER, comparison_rows(agg))
    failed = [r for r in t.rows if r["status"] == "failed"]
    if failed:
        lines += ["", "## Failed runs", ""]
        seen = set()
        for r in failed:
            if r["hash"] in seen:
                continue
            seen.add(r["hash"])
            lines.append(
                f"- `{r['hash']}` {r['experiment']} / {r['subject']} / {r['controller']}: "
                f"{r['error']}"
            )
    figs = sorted(p.name for p in agg.paths if p.suffix == ".png")
    if figs:
        lines += ["", "## Figures", ""] + [f"- `figures/{f}`" for f in figs]
    path = out / "report.md"
    tmp = out / ".report.md.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)
    return path


# ---------------------------------------------------------------------------------------------
# report.html


def _summary_like(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """What :mod:`srlvic.experiment.findings` reads, from table rows of one controller: the mean over the
    runs of each run's mean over steps; tracking, saturation and soundness from the worst run;
    bounces and steps summed over the runs."""
    from srlvic.experiment.study.aggregate import run_value

    def mean(metric: str) -> float:
        vals = [run_value(r, metric) for r in rows]
        vals = [v for v in vals if not math.isnan(v)]
        return sum(vals) / len(vals) if vals else math.nan

    def worst(metric: str) -> float:
        vals = [run_value(r, metric) for r in rows]
        return math.nan if any(math.isnan(v) for v in vals) or not vals else max(vals)

    return {
        "peak_force_N": {"mean": mean("peak_force_N")},
        "rmsj": {"mean": mean("rmsj")},
        "rmse_hip_swing_deg": worst("rmse_hip_swing_deg"),
        "rmse_knee_swing_deg": worst("rmse_knee_swing_deg"),
        "saturation_fraction": {
            "hip": worst("saturation_fraction_hip"),
            "knee": worst("saturation_fraction_knee"),
        },
        "bounces": sum(int(r.get("bounces") or 0) for r in rows),
        "steps": sum(int(r.get("steps") or 0) for r in rows),
        "finite": all(bool(r.get("finite")) for r in rows),
        "faults": sum(int(r.get("faults") or 0) for r in rows),
    }


def condition_findings(plan: StudyPlan, agg: Aggregate) -> tuple[list[str], list[list[str]]]:
    """The findings per condition: a header (experiment, condition, one column per finding) and
    rows whose cells give the verdict on the condition's means and in how many subjects (their
    runs alone) it holds; the numbers in the cell's tooltip."""
    from srlvic.experiment.findings import FINDINGS, HELD, NOT_APPLICABLE
    from srlvic.experiment.report import esc, status_badge
    from srlvic.experiment.study.spec import variation_label

    keys = plan.variation_keys
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in agg.table.rows:
        if r["status"] == STATUS_OK:
            label = variation_label({k: r[k] for k in keys if r.get(k) is not None})
            groups.setdefault((r["experiment"], label), []).append(r)
    rows = []
    for (exp, label), group in groups.items():
        subjects = sorted({r["subject"] for r in group})
        means = _by_controller(group)
        per_subject = [_by_controller([r for r in group if r["subject"] == s]) for s in subjects]
        cells = [esc(exp), esc(label)]
        for f in FINDINGS:
            verdict = f.evaluate(means)
            decided = [
                v for v in (f.evaluate(m) for m in per_subject) if v.status != NOT_APPLICABLE
            ]
            held = sum(v.status == HELD for v in decided)
            cells.append(
                f'<span title="{esc(verdict.detail)}">{status_badge(verdict.status)} '
                f"{held}/{len(decided)}</span>"
            )
        rows.append(cells)
    return ["experiment", "condition", *(f.short or f.key for f in FINDINGS)], rows


def _by_controller(rows: list[dict[str, Any]]) -> dict[str, Any]:
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["controller"], []).append(r)
    return {c: _summary_like(rs) for c, rs in by.items()}


def _findings_legend() -> str:
    from srlvic.experiment.findings import FINDINGS
    from srlvic.experiment.report import esc

    items = "".join(f"<li><b>{esc(f.short)}</b>: {esc(f.text)}</li>" for f in FINDINGS)
    return f'<ul class="muted">{items}</ul>'


def _sources_html(plan: StudyPlan, records: dict[str, dict[str, Any]]) -> str:
    """Each subject's gait source with its licence (from the runs' records)."""
    from srlvic.experiment.report import esc, table_html

    seen: dict[str, list[str]] = {}
    for row in plan.rows:
        rec = records.get(row.run.hash)
        if rec is None or row.subject in seen or rec.get("status") != STATUS_OK:
            continue
        g = rec.get("gait", {})
        seen[row.subject] = [
            esc(row.subject),
            esc(g.get("source", row.source)),
            esc(g.get("subject", "")),
            esc(g.get("license", "") or "–"),
        ]
    header = ["subject", "source", "subject in the source", "licence"]
    return table_html(header, list(seen.values()), num_from=9)


def _study_figures_html(out: Path) -> str:
    from srlvic.experiment.report import image_html

    folder = out / "figures"
    pngs = sorted(folder.glob("*.png")) if folder.is_dir() else []
    # the per-subject figures (the paper's Fig. ExpDisplay) first
    pngs.sort(key=lambda p: (not p.name.startswith("subjects_"), p.name))
    parts = []
    for p in pngs:
        what = (
            "Per subject: RMSJ and peak force of each controller, mean ± SD over steps (the "
            "paper's Fig. ExpDisplay)"
            if p.name.startswith("subjects_")
            else "RMSJ and peak force against a varied key, mean ± SD over steps"
        )
        parts.append(image_html(p.read_bytes(), f"fig-{p.stem}", f"{what}: figures/{p.name}"))
    return "".join(parts) or "<p>No figures (the study ran with --no-figures).</p>"


def study_report_html(plan: StudyPlan, agg: Aggregate, out: Path) -> str:
    """The study's page."""
    from srlvic.experiment.report import page, versions_html
    from srlvic.experiment.study.aggregate import load_records

    records = load_records(plan, out)
    parts = [
        _overview_html(plan, agg),
        _findings_html(plan, agg),
        "<h2>Figures</h2>" + _study_figures_html(out),
        _conditions_html(agg),
        _statistics_html(agg),
        _failed_html(agg),
        "<h2>Gait sources and licences</h2>" + _sources_html(plan, records),
        _reproduce_html(plan, out),
    ]
    versions = sorted({str(r.get("version")) for r in records.values()})
    parts.append("<h2>Versions</h2>" + versions_html(", ".join(versions) or None))
    return page(f"srlvic study {plan.name}", "".join(parts))


def _overview_html(plan: StudyPlan, agg: Aggregate) -> str:
    """Title, description, the runs' status and trial durations, one line per experiment."""
    from srlvic.experiment.report import esc

    t = agg.table
    status = [r["status"] for r in t.rows]
    durations = sorted({r["duration_s"] for r in t.rows})
    parts = [f"<h1>srlvic study: {esc(plan.name)}</h1>"]
    if plan.spec.description:
        parts.append(f"<p>{esc(plan.spec.description.strip())}</p>")
    parts.append(
        f"<p>{len(plan.runs)} runs ({len(t.rows)} table rows): {status.count(STATUS_OK)} ok, "
        f"{status.count('failed')} failed, {status.count('missing')} missing. Trial duration: "
        f"{esc(', '.join(f'{d:g}' for d in durations))} s.</p><ul>"
    )
    for e in plan.experiments:
        keys = ", ".join(e.variation_keys) or "none"
        parts.append(
            f"<li><b>{esc(e.name)}</b>: {len(e.subjects)} subject(s) "
            f"({esc(', '.join(e.subjects))}); controllers {esc(', '.join(e.controllers))};"
            f" varied: {esc(keys)}</li>"
        )
    parts.append("</ul>")
    return "".join(parts)


def _findings_html(plan: StudyPlan, agg: Aggregate) -> str:
    """The paper's findings per condition, with the legend."""
    from srlvic.experiment.report import table_html

    header, rows = condition_findings(plan, agg)
    return (
        "<h2>The paper's findings, per condition</h2>"
        '<p class="muted">Each cell: the verdict on the condition (the mean over its runs of '
        "each run's mean over steps; tracking and soundness: the worst run), then in how many "
        "subjects it holds (their runs alone); the numbers show on hovering. n/a: a controller "
        "the finding compares was not run.</p>"
        + _findings_legend()
        + table_html(header, rows, num_from=2)
    )


def _conditions_html(agg: Aggregate) -> str:
    """The conditions table (mean ± SD across runs of each reported metric)."""
    from srlvic.experiment.report import esc, table_html

    cond_header = [
        "experiment",
        "controller",
        "condition",
        "runs",
        "subjects",
        *REPORT_METRICS.values(),
    ]
    cond_rows = [
        [
            esc(r["experiment"]),
            esc(r["controller"]),
            esc(r["condition"]),
            str(r["n_runs"]),
            str(r["n_subjects"]),
            *[f"{fmt(r[f'{m}_mean'])} ± {fmt(r[f'{m}_sd'], 2)}" for m in REPORT_METRICS],
        ]
        for r in agg.conditions.rows
    ]
    return "<h2>Conditions (mean ± SD across runs)</h2>" + table_html(
        cond_header, cond_rows, num_from=3
    )


def _statistics_html(agg: Aggregate) -> str:
    """The paired comparisons across subjects (Wilcoxon signed-rank, rank-biserial r)."""
    from srlvic.experiment.report import esc, table_html

    rows = [[esc(c) for c in r] for r in comparison_rows(agg)]
    return (
        '<h2>Statistics: paired comparisons across subjects</h2><p class="muted">Each '
        "subject's value is the mean over its seeds of the run's mean over steps. Wilcoxon "
        "signed-rank test (two-sided) of a − b; r_rb: matched-pairs rank-biserial correlation "
        "(−1: a lower for every subject); 'a lower': subjects with a < b. All metrics: "
        "comparisons.csv.</p>" + table_html(COMPARISON_HEADER, rows, num_from=4)
    )


def _failed_html(agg: Aggregate) -> str:
    """The failed runs with their errors (nothing when none failed)."""
    from srlvic.experiment.report import esc

    failed = [r for r in agg.table.rows if r["status"] == "failed"]
    if not failed:
        return ""
    return (
        "<h2>Failed runs</h2><ul>"
        + "".join(
            f"<li><code>{esc(r['hash'])}</code> {esc(r['experiment'])} / {esc(r['subject'])} / "
            f"{esc(r['controller'])}: {esc(r['error'])}</li>"
            for r in failed
        )
        + "</ul>"
    )


def _reproduce_html(plan: StudyPlan, out: Path) -> str:
    """The commands that reproduce the study, and the study file's text."""
    from srlvic.experiment.report import esc
    from srlvic.experiment.study.execute import STUDY_FILE

    study_file = plan.path if plan.path is not None else out / STUDY_FILE
    html = (
        f"<h2>Reproduce</h2><pre>srlvic study {esc(study_file)} --out {esc(out)}\n"
        f'srlvic report {esc(out)}</pre><p class="muted">Runs already in the folder are '
        "skipped; --force reruns them. Every run's resolved configuration: plan.json.</p>"
    )
    if plan.text:
        html += f"<h2>Study file</h2><pre>{esc(plan.text)}</pre>"
    return html


def write_study_report_html(plan: StudyPlan, agg: Aggregate, out: Path) -> Path:
    """Write ``out/report.html``; return its path."""
    from srlvic.experiment.report import REPORT_FILE, write_page

    return write_page(Path(out) / REPORT_FILE, study_report_html(plan, agg, Path(out)))


def write_study_html(out: Path) -> Path:
    """``report.html`` of a study's output folder, from its plan and records (nothing rerun;
    the study file is read from where the study was run, else from the copy in ``out``)."""
    from srlvic.experiment.study.aggregate import (
        Aggregate,
        build_table,
        comparison_table,
        condition_table,
        load_records,
    )
    from srlvic.experiment.study.execute import PLAN_FILE, STUDY_FILE
    from srlvic.experiment.study.spec import load_study

    out = Path(out)
    original = json.loads((out / PLAN_FILE).read_text()).get("study_file")
    path = Path(original) if original and Path(original).is_file() else out / STUDY_FILE
    plan = load_study(path)
    table = build_table(plan, load_records(plan, out))
    agg = Aggregate(table, condition_table(plan, table), comparison_table(plan, table))
    return write_study_report_html(plan, agg, out)


__all__ = [
    "COMPARISON_HEADER",
    "comparison_rows",
    "condition_findings",
    "fmt",
    "study_report_html",
    "write_report",
    "write_study_html",
    "write_study_report_html",
]
