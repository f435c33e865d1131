"""``report.html``: one self-contained page per run (and the pieces the study page shares).

The page opens from disk in any browser, without a server or the network: everything is inside
it. A run's page holds, in order:

1. the paper's findings (:mod:`srlvic.experiment.findings`) marked held / not held, with the numbers;
2. the metrics table (:mod:`srlvic.experiment.tables`; every number in a ``<span data-path=...>`` naming
   where it sits in ``summary.json``);
3. an animation of the walk, the controllers side by side (:mod:`srlvic.experiment.animate`): about two
   strides from the middle of the run, an MP4 (H.264) embedded as a data URI — a tenth of the
   size of the same GIF; a GIF where imageio-ffmpeg is not installed;
4. interactive traces (Plotly, its ``plotly.js`` embedded: about 4.8 MB, with ``pip install
   'srlvic[report]'``): the interaction force, hip and knee angles with the reference, and the hip
   stiffness of every controller on one zoomable time axis, a slider stepping through the steps;
   without Plotly the page says how to get them;
5. the figures of the results folder (PNG, embedded);
6. the gait's provenance and licence, the SRL as fitted, the resolved configuration, the command
   that reproduces the run, and the versions.

A small script records any JavaScript error, ``console.error`` and image, video or plot that
fails to load into ``<pre id="report-status">`` (JSON), which the tests read.
"""

from __future__ import annotations

import base64
import html
import json
import math
import platform
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

REPORT_FILE = "report.html"
MAX_TRACE_POINTS = 12_000
"""Points per interactive trace at most: longer runs keep each bucket's minimum and maximum
(peaks survive); the full series is in the Parquet files."""
ANIMATION_STRIDES = 2.0
"""Length of the embedded animation [strides], from the middle of the run."""
ANIMATION_FPS = {"mp4": 20.0, "gif": 12.5}
"""Frame rates of the embedded animation [1/s]."""
VERSIONS = ("numpy", "scipy", "pin", "matplotlib", "pyarrow", "plotly", "imageio-ffmpeg")

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#222;
background:#fafafa;line-height:1.45}
main{max-width:1200px;margin:0 auto;padding:1.2em 1.5em 3em}
h1{font-size:1.6em;margin:.2em 0}h2{font-size:1.25em;margin-top:1.8em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.6em 0;font-size:.92em;background:#fff}
th,td{border:1px solid #ddd;padding:.3em .6em;vertical-align:top}
th{background:#f0f0f0;text-align:left}td.num{text-align:right;white-space:nowrap}
.held{color:#fff;background:#2e7d32;padding:.05em .5em;border-radius:.8em;white-space:nowrap}
.not-held{color:#fff;background:#c62828;padding:.05em .5em;border-radius:.8em;white-space:nowrap}
.n-a{color:#fff;background:#888;padding:.05em .5em;border-radius:.8em;white-space:nowrap}
figure{margin:1em 0;background:#fff;border:1px solid #e4e4e4;padding:.5em}
figure img,figure video{max-width:100%;height:auto;display:block}
figcaption{font-size:.88em;color:#555;margin-top:.3em}
pre{background:#f4f4f4;border:1px solid #e0e0e0;padding:.7em;overflow-x:auto;font-size:.85em}
code{background:#f0f0f0;padding:0 .2em}.note{color:#7a5a00;background:#fff7e0;padding:.4em .7em;
border-left:3px solid #e0b000}.muted{color:#666;font-size:.9em}
"""

STATUS_JS = """
(function () {
  var R = window.__srlvicReport = {errors: [], plots: {}};
  var consoleError = console.error;
  console.error = function () {
    R.errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    consoleError.apply(console, arguments);
    update();
  };
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && t.tagName) {
      R.errors.push('failed to load ' + t.tagName.toLowerCase() + ' ' + (t.id || ''));
    } else {
      R.errors.push('error: ' + e.message);
    }
    update();
  }, true);
  window.addEventListener('unhandledrejection', function (e) {
    R.errors.push('unhandled rejection: ' + e.reason);
    update();
  });
  function update() {
    var out = document.getElementById('report-status');
    if (!out) { return; }
    var images = Array.prototype.map.call(document.images, function (img) {
      return {id: img.id, ok: img.complete && img.naturalWidth > 0,
              width: img.naturalWidth, height: img.naturalHeight};
    });
    var videos = Array.prototype.map.call(document.querySelectorAll('video'), function (v) {
      return {id: v.id, ok: v.readyState >= 2, readyState: v.readyState,
              width: v.videoWidth, height: v.videoHeight,
              duration: isFinite(v.duration) ? v.duration : null};
    });
    var plots = Array.prototype.map.call(document.querySelectorAll('.plot'), function (d) {
      return {id: d.id, status: R.plots[d.id] || 'pending',
              traces: d.data ? d.data.length : 0,
              svg: d.querySelectorAll('.main-svg').length};
    });
    out.textContent = JSON.stringify({errors: R.errors, images: images, videos: videos,
                                      plots: plots});
  }
  R.update = update;
  window.addEventListener('load', function () {
    Array.prototype.forEach.call(document.querySelectorAll('video'), function (v) {
      ['loadeddata', 'error', 'canplay'].forEach(function (ev) { v.addEventListener(ev, update); });
    });
    update();
  });
})();
"""


# ---------------------------------------------------------------------------------------------
# HTML pieces


def esc(text: Any) -> str:
    """Text escaped for HTML."""
    return html.escape(str(text), quote=True)


def table_html(header: Sequence[str], rows: Iterable[Sequence[str]], num_from: int = 1) -> str:
    """A table; ``header`` is text, the cells are HTML; columns from ``num_from`` right-aligned."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    for r in rows:
        cells = "".join(
            f'<td class="num">{c}</td>' if j >= num_from else f"<td>{c}</td>"
            for j, c in enumerate(r)
        )
        body.append(f"<tr>{cells}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def data_uri(data: bytes, mime: str) -> str:
    """``data:<mime>;base64,...``."""
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def image_html(data: bytes, ident: str, caption: str, mime: str = "image/png") -> str:
    """An embedded image with its caption."""
    return (
        f'<figure><img id="{esc(ident)}" src="{data_uri(data, mime)}" alt="{esc(caption)}">'
        f"<figcaption>{esc(caption)}</figcaption></figure>"
    )


def figure_png(fig: Any, dpi: int = 110) -> bytes:
    """A matplotlib figure as PNG bytes."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def status_badge(status: str) -> str:
    """``held`` / ``not held`` / ``n/a`` as a coloured badge."""
    cls = {"held": "held", "not held": "not-held"}.get(status, "n-a")
    return f'<span class="{cls}" data-status="{esc(status)}">{esc(status)}</span>'


def versions() -> dict[str, str]:
    """Versions of Python, srlvic and the libraries a report depends on (as installed now)."""
    from srlvic import __version__

    out = {"srlvic": __version__, "python": platform.python_version()}
    for name in VERSIONS:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["platform"] = platform.platform()
    return out


def versions_html(run_version: str | None) -> str:
    """The versions table (and the srlvic version the results were made with)."""
    v = versions()
    rows = [[esc(k), esc(val)] for k, val in v.items()]
    made = (
        f"<p>Results made with srlvic {esc(run_version)}; this page made "
        f"{esc(time.strftime('%Y-%m-%d %H:%M:%S %Z'))} with:</p>"
        if run_version
        else ""
    )
    return made + table_html(["package", "version"], rows, num_from=9)


def page(title: str, body: str, head_extra: str = "") -> str:
    """The whole page: CSS, the status script, ``body``, the status element."""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{CSS}</style><script>{STATUS_JS}</script>"
        f"{head_extra}</head><body><main>{body}"
        '<pre id="report-status" hidden></pre></main></body></html>\n'
    )


def write_page(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


# ---------------------------------------------------------------------------------------------
# Findings and metrics


def findings_html(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """The paper's findings on these summaries: held / not held / n/a, with the numbers."""
    from srlvic.experiment.findings import evaluate

    rows = [
        [esc(r.finding.text), status_badge(r.status), esc(r.detail)] for r in evaluate(summaries)
    ]
    return table_html(["finding (paper, Section III/IV)", "here", "numbers"], rows, num_from=9)


def metric_cell(summary: Mapping[str, Any], kind: str, row: Any) -> str:
    """One metrics cell: each number in a span naming its place in ``summary.json``."""
    from srlvic.experiment.tables import numbers

    parts = [
        f'<span class="v" data-path="controllers.{esc(kind)}.{esc(path)}" '
        f'data-scale="{row.scale:g}">{esc(text)}</span>'
        for path, _, text in numbers(summary, row)
    ]
    return esc(row.sep).join(parts)


def metrics_html(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """Every metric of :data:`srlvic.experiment.tables.ROWS` and ``EXTRA_ROWS``, one column per controller."""
    from srlvic.experiment.tables import EXTRA_ROWS, ROWS

    header = ["metric", *summaries]
    rows = [
        [esc(row.header), *(metric_cell(s, k, row) for k, s in summaries.items())]
        for row in (*ROWS, *EXTRA_ROWS)
    ]
    return table_html(header, rows) + (
        '<p class="muted">mean ± SD over the complete steps; RMSE in degrees over the '
        "samples of the whole run, of swing (no contact) and of stance.</p>"
    )


# ---------------------------------------------------------------------------------------------
# Interactive traces (Plotly)


def envelope(t: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``max_points`` samples of ``(t, y)``: each bucket's minimum and maximum, in
    time order (the shape and the peaks survive), and the last sample."""
    n = y.shape[0]
    if n <= max_points:
        return t, y
    b = math.ceil(2 * n / max_points)
    nb = n // b
    yy = y[: nb * b].reshape(nb, b)
    lo, hi = yy.argmin(axis=1), yy.argmax(axis=1)
    base = np.arange(nb) * b
    idx = np.column_stack([base + np.minimum(lo, hi), base + np.maximum(lo, hi)]).ravel()
    idx = np.append(idx, n - 1)
    return t[idx], y[idx]


def _series(t: np.ndarray, y: np.ndarray, digits: int) -> dict[str, list[float]]:
    te, ye = envelope(t, y, MAX_TRACE_POINTS)
    return {"x": np.round(te, 4).tolist(), "y": np.round(ye, digits).tolist()}


def _phase_shapes(log: Any) -> list[dict[str, Any]]:
    from srlvic.experiment.plots import PHASE_COLORS

    t, phase = log["t"], log["phase"].astype(int)
    change = np.flatnonzero(np.diff(phase)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [t.shape[0] - 1]])
    return [
        {
            "type": "rect",
            "xref": "x",
            "yref": "paper",
            "x0": float(t[a]),
            "x1": float(t[b]),
            "y0": 0,
            "y1": 1,
            "fillcolor": PHASE_COLORS[int(phase[a])],
            "opacity": 0.55,
            "line": {"width": 0},
            "layer": "below",
        }
        for a, b in zip(starts, ends, strict=True)
    ]


def _step_slider(log: Any, threshold: float) -> list[dict[str, Any]]:
    from srlvic.experiment.metrics import MIN_FLIGHT_S, segment_steps

    steps, _, _ = segment_steps(log["grf"][:, 2], threshold, round(MIN_FLIGHT_S / log.dt))
    if not steps:
        return []
    t = log["t"]
    entries = [
        {
            "label": str(i + 1),
            "method": "relayout",
            "args": [{"xaxis.range": [float(t[s.touchdown]) - 0.1, float(t[s.end - 1]) + 0.1]}],
        }
        for i, s in enumerate(steps)
    ]
    return [
        {
            "active": 0,
            "steps": entries,
            "pad": {"t": 40},
            "currentvalue": {"prefix": f"step ({log.controller}'s touchdowns): "},
        }
    ]


def traces_spec(logs: Mapping[str, Any], threshold: float) -> dict[str, Any]:
    """The Plotly figure (data and layout) of the interactive traces."""
    from matplotlib.colors import to_hex

    from srlvic.experiment.plots import COLORS, LABELS, default_window

    data: list[dict[str, Any]] = []
    for kind, log in logs.items():
        t = log["t"]
        style = {"color": to_hex(COLORS.get(kind, "0.3")), "width": 1.3}
        name = LABELS.get(kind, kind)
        common = {"type": "scatter", "mode": "lines", "legendgroup": kind, "name": name}
        data.append({**common, **_series(t, log["f_int"][:, 2], 2), "line": style})
        for j, axis in ((0, "y2"), (1, "y3")):
            data.append(
                {
                    **common,
                    **_series(t, np.degrees(log["q"][:, j]), 2),
                    "yaxis": axis,
                    "line": style,
                    "showlegend": False,
                }
            )
        data.append(
            {
                **common,
                **_series(t, log["K"], 1),
                "yaxis": "y4",
                "line": {**style, "shape": "hv"},
                "showlegend": False,
            }
        )
    ref = next(iter(logs.values()))
    ref_style = {"color": "black", "width": 1, "dash": "dash"}
    for j, axis in ((0, "y2"), (1, "y3")):
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "name": "reference",
                "legendgroup": "ref",
                "showlegend": j == 0,
                "yaxis": axis,
                "line": ref_style,
                **_series(ref["t"], np.degrees(ref["q_d"][:, j]), 2),
            }
        )
    shaded = logs.get("vic", ref)
    start, length = default_window(shaded)
    layout = {
        "height": 860,
        "margin": {"l": 70, "r": 20, "t": 70, "b": 40},
        "hovermode": "closest",
        "legend": {
            "orientation": "h",
            "y": 1.02,
            "x": 1.0,
            "xanchor": "right",
            "yanchor": "bottom",
        },
        "xaxis": {"anchor": "y4", "range": [start, start + length], "title": {"text": "time [s]"}},
        "yaxis": {"domain": [0.77, 1.0], "title": {"text": "interaction force [N]"}},
        "yaxis2": {"domain": [0.52, 0.74], "title": {"text": "hip [deg]"}},
        "yaxis3": {"domain": [0.27, 0.49], "title": {"text": "knee [deg]"}},
        "yaxis4": {"domain": [0.0, 0.24], "title": {"text": "hip K [N·m/rad]"}},
        "shapes": _phase_shapes(shaded),
        "sliders": _step_slider(shaded, threshold),
        "title": {
            "text": f"shading: {shaded.controller}'s phase (SW blue, CM orange, ST red)",
            "font": {"size": 12},
            "x": 0.0,
        },
    }
    return {"data": data, "layout": layout}


def plotly_html(ident: str, spec: dict[str, Any]) -> str:
    """The plot's ``div`` and the script that draws it (needs :func:`plotly_script` once)."""
    payload = json.dumps(spec, separators=(",", ":")).replace("</", "<\\/")
    return (
        f'<div class="plot" id="{esc(ident)}"></div><script>(function () {{'
        f"var R = window.__srlvicReport, id = {json.dumps(ident)}, spec = {payload};"
        "Plotly.newPlot(id, spec.data, spec.layout, {responsive: true, displaylogo: false})"
        ".then(function () { R.plots[id] = 'ok'; R.update(); },"
        " function (e) { R.plots[id] = 'error: ' + e; R.errors.push('plot ' + id + ': ' + e);"
        " R.update(); });"
        "})();</script>"
    )


def plotly_script() -> str | None:
    """``<script>`` with plotly.js inline, or ``None`` when Plotly is not installed."""
    try:
        from plotly.offline import get_plotlyjs
    except ModuleNotFoundError:
        return None
    return f"<script>{get_plotlyjs()}</script>"


# ---------------------------------------------------------------------------------------------
# The run's page


FIGURES = (
    (
        "joint_trajectories",
        "Joint trajectories: reference and actual, phases shaded (paper Fig. Simu_fig).",
    ),
    (
        "interaction_force",
        "Human–robot interaction force, with a zoom on one step's rise (Fig. Simu_fig2).",
    ),
    (
        "vic_impedance",
        "VIC's hip stiffness and damping over the gait with the phase (Fig. taskimpe a).",
    ),
    ("step_metrics", "Per-step RMSJ and peak force, mean ± SD (the form of Fig. ExpDisplay)."),
)


def _figures_html(folder: Any) -> str:
    """The folder's figures (its PNG files; drawn from the logs where a file is missing)."""
    from srlvic.experiment import plots

    parts = []
    logs = list(folder.logs.values())
    draw = {
        "joint_trajectories": lambda: plots.joint_trajectories(logs),
        "interaction_force": lambda: plots.interaction_force(logs),
        "vic_impedance": lambda: plots.impedance_schedule(folder.logs["vic"]),
        "step_metrics": lambda: plots.step_bars(folder.summary["controllers"]),
    }
    for name, caption in FIGURES:
        if name == "vic_impedance" and "vic" not in folder.logs:
            continue
        png = folder.path / f"{name}.png"
        data = png.read_bytes() if png.is_file() else figure_png(draw[name]())
        parts.append(image_html(data, f"fig-{name}", caption))
    return "".join(parts)


@dataclass(frozen=True)
class Walk:
    """The report's animation, rendered: its file and what its caption says."""

    path: Path
    t0: float
    """First frame's run time [s]."""
    t1: float
    """Last frame's run time [s]."""
    n_frames: int
    fps: float
    """Frames per second of video."""


def render_walk(results: Path, out: Path, recording: Any = None) -> Walk:
    """Render the report's animation of the results folder ``results`` into ``out`` (its suffix
    the format). A function of files only, so that ``srlvic simulate`` can run it in a second
    process while it draws the figures."""
    from srlvic.experiment.animate import read_folder

    folder = read_folder(Path(results), recording=recording)
    stride = folder.summary.get("gait", {}).get("stride_time_s")
    for log in folder.logs.values():
        log.meta["stride_time_s"] = stride
    return _render_walk(folder, Path(out))


def _render_walk(folder: Any, out: Path) -> Walk:
    """Every controller side by side, about two strides from the middle of the run."""
    from srlvic.experiment.animate import animate
    from srlvic.experiment.plots import default_window

    fmt = out.suffix.lstrip(".")
    log = next(iter(folder.logs.values()))
    start, length = default_window(log, ANIMATION_STRIDES)
    walk = animate(
        folder.path, out, list(folder.logs), start, start + length, ANIMATION_FPS[fmt],
        folder=folder,
    )  # fmt: skip
    return Walk(out, float(walk.times[0]), float(walk.times[-1]), walk.n_frames, walk.fps)


def _animation_html(folder: Any, walk: Walk | None = None) -> str:
    """The walk (:func:`render_walk`; ``walk``: already rendered) embedded in the page."""
    import tempfile

    from srlvic.experiment.animate import default_video_suffix

    with tempfile.TemporaryDirectory(prefix="srlvic-report-") as d:
        if walk is None:
            walk = _render_walk(folder, Path(d) / f"walk{default_video_suffix()}")
        data = walk.path.read_bytes()
    fmt = walk.path.suffix.lstrip(".")
    caption = (
        f"The walk from t = {walk.t0:.2f} s to {walk.t1:.2f} s, real time "
        f"({walk.n_frames} frames at {walk.fps:g} frames/s). "
        + (folder.recording_note if folder.recording is None else "")
    )
    if fmt == "mp4":
        return (
            f'<figure><video id="animation" controls autoplay loop muted playsinline '
            f'src="{data_uri(data, "video/mp4")}"></video><figcaption>{esc(caption)} '
            "Longer or slower: <code>srlvic animate</code> (docs/report.md).</figcaption></figure>"
        )
    return image_html(
        data, "animation", caption + " (GIF: pip install 'srlvic[report]' for MP4)", "image/gif"
    )


def _gait_html(folder: Any) -> str:
    gait = folder.summary.get("gait", {})
    rows = [[esc(k), esc(v)] for k, v in gait.items()]
    rec = folder.recording
    if rec is not None:
        prov = rec.provenance
        rows += [["citation", esc(prov.citation or "–")], ["events", esc(rec.events_source or "–")]]
    design = folder.summary.get("design", {})
    rows += [
        [esc(f"SRL fitted: {k}"), esc(f"{v:.4g}" if isinstance(v, float) else v)]
        for k, v in design.items()
    ]
    return table_html(["", ""], rows, num_from=9)


def _reproduce_html(folder: Any) -> str:
    path = folder.path
    cmd = f"srlvic simulate --config {path / 'config.toml'} --out {path}-again"
    note = ""
    file = folder.config.gait.file
    if file is not None and not Path(file).is_absolute():
        note = (
            f'<p class="note">The gait file <code>{esc(file)}</code> is a relative path: run '
            "the command from the folder the run was started in.</p>"
        )
    return (
        f"<pre>{esc(cmd)}\nsrlvic report {esc(path)}-again</pre>{note}"
        '<p class="muted">The same configuration and seed give the same summary.json '
        "(docs/simulate.md).</p>"
    )


def run_report_html(folder: Any, animation: bool = True, walk: Walk | None = None) -> str:
    """The page of a results folder already read (:func:`srlvic.experiment.animate.read_folder`;
    ``walk``: its animation already rendered)."""
    summaries = folder.summary["controllers"]
    gait = folder.summary.get("gait", {})
    plotly = plotly_script()
    cfg = folder.config
    parts = [
        f"<h1>srlvic run: {esc(folder.path.name)}</h1>",
        f"<p>{esc(gait.get('source', ''))}, {float(gait.get('speed_m_s', math.nan)):.3f} m/s, "
        f"{'treadmill' if gait.get('treadmill') else 'overground'}, "
        f"{esc(gait.get('duration_s', ''))} s; controllers {esc(', '.join(summaries))}; "
        f"seed {cfg.simulation.seed}.</p>",
        "<h2>The paper's findings</h2>",
        findings_html(summaries),
        "<h2>Metrics</h2>",
        metrics_html(summaries),
    ]
    if animation:
        parts += ["<h2>The walk</h2>", _animation_html(folder, walk)]
    parts.append("<h2>Traces (zoom: drag; reset: double-click)</h2>")
    if plotly is not None:
        spec = traces_spec(folder.logs, cfg.simulation.step_threshold)
        parts.append(plotly_html("traces", spec))
    else:
        parts.append(
            '<p class="note">Interactive traces need Plotly: '
            "<code>pip install 'srlvic[report]'</code>, then <code>srlvic report "
            f"{esc(folder.path)}</code>.</p>"
        )
    parts += [
        "<h2>Figures</h2>",
        _figures_html(folder),
        "<h2>Gait: provenance and licence</h2>",
        _gait_html(folder),
        "<h2>Reproduce</h2>",
        _reproduce_html(folder),
        "<h2>Configuration (config.toml)</h2>",
        f"<pre>{esc((folder.path / 'config.toml').read_text())}</pre>",
        "<h2>Versions</h2>",
        versions_html(folder.summary.get("version")),
    ]
    return page(f"srlvic run {folder.path.name}", "".join(parts), plotly or "")


def write_run_report(
    results: Path, animation: bool = True, recording: Any = None, walk: Walk | None = None
) -> Path:
    """Write ``results/report.html`` for a results folder of ``srlvic simulate``.

    Args:
        animation: embed the animation of the walk.
        recording: the gait recording the run used, if at hand (else reloaded).
        walk: the animation, already rendered (:func:`render_walk`); else rendered here.
    """
    from srlvic.experiment.animate import read_folder

    folder = read_folder(Path(results), recording=recording)
    stride = folder.summary.get("gait", {}).get("stride_time_s")
    for log in folder.logs.values():
        log.meta["stride_time_s"] = stride
    return write_page(folder.path / REPORT_FILE, run_report_html(folder, animation, walk))


__all__ = [
    "REPORT_FILE",
    "Walk",
    "data_uri",
    "envelope",
    "esc",
    "figure_png",
    "findings_html",
    "image_html",
    "metrics_html",
    "page",
    "plotly_html",
    "plotly_script",
    "render_walk",
    "run_report_html",
    "status_badge",
    "table_html",
    "traces_spec",
    "versions",
    "versions_html",
    "write_page",
    "write_run_report",
]
