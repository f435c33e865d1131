"""The benchmark document as targets, ratios and tables (and the comparison of two documents)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from srlvic.experiment.bench.machine import TARGETS

Array = npt.NDArray[np.float64]


def ratios(doc: dict[str, Any]) -> dict[str, float | None]:
    """The project relative to each anchor: ``step_time_<backend>_over_<anchor>`` is the project's
    plant step (median, one control period) over the anchor's PD + physics of one control period
    (< 1: the project's step is faster); ``speed_<controller>_over_<anchor>`` is the project's
    closed-loop real-time factor over the anchor's (> 1: the project's whole loop — sensors,
    controller, plant, logging — runs faster than the anchor's bare PD loop); for MuJoCo also
    ``step_time_kernel_over_mj_step`` per physics step. ``None``: the anchor is unavailable."""
    out: dict[str, float | None] = {}
    anchors = doc.get("anchors", {})
    plant = doc.get("plant", {})
    closed = doc.get("closed_loop", {})
    sub = doc.get("scenario", {}).get("substeps", 1)
    for name in ("pinocchio", "mujoco"):
        a = anchors.get(name, {})
        ok = bool(a.get("available"))
        for backend, stats in plant.items():
            out[f"step_time_{backend}_over_{name}"] = (
                stats["median_us"] / a["per_control_period_us"] if ok else None
            )
        for kind, c in closed.items():
            out[f"speed_{kind}_over_{name}"] = c["rtf"] / a["rtf"] if ok else None
        if name == "mujoco" and "kernel" in plant:
            out["step_time_kernel_over_mj_step"] = (
                plant["kernel"]["median_us"] / sub / a["mj_step_us"] if ok else None
            )
    return out


def _compare(v: float, op: str, bound: float) -> bool:
    return {"<=": v <= bound, "<": v < bound, ">=": v >= bound}[op]


def _runtime_values(rt: dict[str, Any] | None) -> dict[str, float | None]:
    """The runtime benchmark's figures that have targets (``None`` where not measured)."""
    if not rt or "loop" not in rt:
        return dict.fromkeys(
            ("runtime_rate_rel_error", "runtime_p99_us", "runtime_overrun_fraction")
        )
    rate, dt = float(rt["loop"]["rate_hz"]), float(rt["dt_control_s"])
    return {
        "runtime_rate_rel_error": abs(rate * dt - 1.0),
        "runtime_p99_us": float(rt["loop"]["lateness_us"]["p99"]),
        "runtime_overrun_fraction": float(rt["details"]["overrun_fraction"]),
    }


def evaluate_targets(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """Each target with its measured value and whether it is met (``None``: not measured)."""
    values: dict[str, float | None] = {
        "tick_vic_median_us": doc.get("tick", {}).get("vic", {}).get("median_us"),
        "tick_vic_p99_us": doc.get("tick", {}).get("vic", {}).get("p99_us"),
        "rtf_vic": doc.get("closed_loop", {}).get("vic", {}).get("rtf"),
        "speed_vic_compiled_over_mujoco": doc.get("ratios", {}).get(
            "speed_vic_compiled_over_mujoco"
        ),
        "e2e_wall_s": doc.get("end_to_end", {}).get("warm", {}).get("wall_s"),
        "cli_help_s": doc.get("startup", {}).get("help", {}).get("median_s"),
        "cli_error_s": doc.get("startup", {}).get("argument_error", {}).get("median_s"),
        **_runtime_values(doc.get("runtime")),
    }
    full_e2e = doc.get("budget", {}).get("e2e_duration") is None and doc.get("budget", {}).get(
        "e2e_figures", True
    )
    source = doc.get("controllers", {}).get("vic", {}).get("phase_source")
    out = []
    for key, (op, bound, text) in TARGETS.items():
        if source and "VIC" in text:
            text = text.replace("VIC", f"VIC ({source} phase source)", 1)
        v = values[key]
        met = None if v is None else _compare(v, op, bound)
        if key == "e2e_wall_s" and not full_e2e:
            met = None  # a shortened run says nothing about the target
        out.append({"name": key, "what": text, "target": f"{op} {bound:g}", "value": v, "met": met})
    return out


# ==================================================================================================
# Presentation
# ==================================================================================================
def _f(x: Any, fmt: str = ".2f") -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    return format(x, fmt)


def _table(title: str, cols: tuple[str, ...], caption: str | None = None) -> Any:
    """An empty rich table with columns ``cols`` (the first left-aligned, the rest right)."""
    from rich.table import Table

    t = Table(title=title, caption=caption)
    for i, col in enumerate(cols):
        t.add_column(col, justify="left" if i == 0 else "right")
    return t


def tables(doc: dict[str, Any]) -> list[Any]:
    """The document as rich tables."""
    out: list[Any] = [_headline(doc), _tick_table(doc), _plant_table(doc), _closed_table(doc)]
    anchors = {k: v for k, v in doc.get("anchors", {}).items() if k != "pd_gains"}
    if anchors:
        out.append(_anchors_table(anchors, doc.get("ratios", {})))
    if doc.get("batched") or doc.get("hardware"):
        out.append(_compiled_table(doc))
    if doc.get("end_to_end"):
        out.append(_end_to_end_table(doc["end_to_end"]))
    out += _responsive_tables(doc, _table)
    out.append(_targets_table(doc))
    return out


def _headline(doc: dict[str, Any]) -> str:
    """One line of rich markup: budget, time stamp, machine, load and scenario (durations in s,
    rates in Hz)."""
    mach = doc.get("machine", {})
    sc = doc.get("scenario", {})
    load = f"load average (1, 5, 15 min) before {doc.get('load_before')}, after {doc.get('load_after')}"
    return (
        f"[bold]srlvic bench[/bold] ({doc['budget']['name']}) {doc.get('timestamp')}: "
        f"{mach.get('cpu_model', '?')}, {mach.get('cores')} cores, pinned to core "
        f"{mach.get('pinned_core')}; Python {mach.get('python')}; {load}. Default "
        f"configuration, {sc.get('duration_s', 0):g} s runs, control {1 / sc.get('dt_control_s', 1):g}"
        f" Hz, physics {1 / sc.get('dt_physics_s', 1):g} Hz."
    )


def _tick_table(doc: dict[str, Any]) -> Any:
    """Control-tick latency per controller [µs], and the controllers that could not be built."""
    t = _table(
        "Control tick (each tick timed)",
        ("controller", "phase source", "median µs", "p99 µs", "p99.9 µs", "max µs",
         "phase source µs"),
    )  # fmt: skip
    names = doc.get("controllers", {})
    for name, s in doc.get("tick", {}).items():
        base = "vic" if name == "vic_contact" else name
        t.add_row(
            name,
            names.get(base, {}).get("phase_source", ""),
            _f(s["median_us"]),
            _f(s["p99_us"]),
            _f(s["p999_us"]),
            _f(s["max_us"], ".0f"),
            _f(s.get("phase_source_median_us")),
        )
    for name, why in doc.get("missing", {}).items():
        t.add_row(name, "", "n/a", "", "", "", why[:40])
    return t


def _plant_table(doc: dict[str, Any]) -> Any:
    """Plant step per backend: one control period and one physics step [µs]."""
    t = _table(
        "Plant step (one control period of physics)",
        ("backend", "median µs", "p99 µs", "per physics step µs", "periods"),
    )
    sub = doc.get("scenario", {}).get("substeps", 2)
    for backend, s in doc.get("plant", {}).items():
        t.add_row(
            backend, _f(s["median_us"]), _f(s["p99_us"]), _f(s["median_us"] / sub), str(s["n"])
        )
    return t


def _closed_table(doc: dict[str, Any]) -> Any:
    """Closed-loop speed per controller: µs per tick, real-time factor and its ratio to each
    anchor's."""
    r = doc.get("ratios", {})
    names = doc.get("controllers", {})
    t = _table(
        "Closed loop (sensors, controller, plant, log): real-time factor, and ÷ each anchor's",
        ("controller", "phase source", "µs per tick", "real time ×", "(per CPU s)", "÷ Pinocchio",
         "÷ MuJoCo", "contact"),
    )  # fmt: skip
    for name, s in doc.get("closed_loop", {}).items():
        t.add_row(
            name,
            names.get(name, {}).get("phase_source", ""),
            _f(s["us_per_tick"]),
            _f(s["rtf"], ".1f"),
            _f(s.get("rtf_cpu"), ".1f"),
            _f(r.get(f"speed_{name}_over_pinocchio")),
            _f(r.get(f"speed_{name}_over_mujoco")),
            _f(s["contact_fraction"], ".0%"),
        )
    return t


def _anchors_table(anchors: dict[str, Any], r: dict[str, Any]) -> Any:
    """Each anchor's time per control period and per physics step [µs] and its real-time factor
    (``r``: the document's ratios)."""
    t = _table(
        "Anchors: same SRL, torso trajectory, reference and steps; joint PD each tick",
        ("anchor", "µs per period", "µs per physics step", "native step µs", "real time ×",
         "kernel step ÷ anchor"),
    )  # fmt: skip
    for name, a in anchors.items():
        if not a.get("available"):
            t.add_row(name, "n/a", a.get("reason", "")[:40], "", "", "")
            continue
        t.add_row(
            name,
            _f(a["per_control_period_us"]),
            _f(a["per_physics_step_us"]),
            _f(a.get("mj_step_us")),
            _f(a["rtf"], ".1f"),
            _f(r.get(f"step_time_kernel_over_{name}"), ".3f"),
        )
    return t


def _compiled_table(doc: dict[str, Any]) -> Any:
    """The compiled loop: batched throughput, the hardware profile and the compile time [s]."""
    t = _table("Compiled loop: batched throughput and the hardware profile", ("figure", "value"))
    for prof, bt in (doc.get("batched") or {}).items():
        t.add_row(
            f"batched, {prof}, {bt['runs']} runs on {bt['threads']} threads [sim s / wall s]",
            _f(bt["sim_s_per_wall_s"], ".0f"),
        )
    hw = doc.get("hardware")
    if hw:
        _hardware_rows(t, hw)
    comp = doc.get("compile")
    if comp and "compile_s" in comp:
        t.add_row("first run: numba compile time, empty cache [s]", _f(comp["compile_s"], ".1f"))
    return t


def _hardware_rows(t: Any, hw: dict[str, Any]) -> None:
    """Add the hardware profile's rows to ``t``: real-time factors, the ratio to MuJoCo, batched
    throughput (sim s per wall s) and the mechanisms' cost [µs per tick]."""
    prof = hw["profile"]
    for name, c in hw.get("closed_loop", {}).items():
        t.add_row(f"{prof}: {name} real time ×", _f(c["rtf"], ".1f"))
    t.add_row(
        f"{prof}: vic_compiled ÷ MuJoCo at dt {hw['dt_physics_s']:g} s "
        "(rigid SRL: not the same plant)",
        _f(hw.get("speed_vic_compiled_over_mujoco")),
    )
    bt = hw.get("batched")
    if bt:
        t.add_row(
            f"{prof}: batched, {bt['runs']} runs on {bt['threads']} threads [sim s / wall s]",
            _f(bt["sim_s_per_wall_s"], ".0f"),
        )
    t.add_row(
        f"{prof}: compiled VIC, µs per tick (the full profile)",
        _f(hw.get("mechanisms_ref_us_per_tick")),
    )
    for label, m in hw.get("mechanisms", {}).items():
        if "error" in m:
            t.add_row(f"  {label}", m["error"][:40])
        else:
            t.add_row(
                f"  {label}: µs per tick (saves)",
                f"{_f(m['us_per_tick'])} ({_f(m['saves_us_per_tick'])})",
            )


def _end_to_end_table(runs: dict[str, Any]) -> Any:
    """Each end-to-end ``srlvic simulate``: wall and CPU time [s], peak RSS [MiB]."""
    t = _table(
        "End to end: default `srlvic simulate`, child process",
        ("run", "wall s", "CPU s", "peak RSS MiB"),
    )
    for label, e in runs.items():
        t.add_row(
            f"{e['command']} ({label} numba cache)",
            _f(e["wall_s"]),
            _f(e["cpu_s"]),
            _f(e["peak_rss_mib"], ".0f"),
        )
    return t


def _targets_table(doc: dict[str, Any]) -> Any:
    """Each target: its bound, the measured value and whether it is met."""
    t = _table("Targets", ("target", "bound", "measured", "met"))
    for row in doc.get("targets", []):
        met = {True: "yes", False: "NO", None: "—"}[row["met"]]
        t.add_row(row["what"], row["target"], _f(row["value"]), met)
    return t


def _responsive_tables(doc: dict[str, Any], table: Any) -> list[Any]:
    """Start-up times and the runtime's real-time loop."""
    out = []
    if doc.get("startup"):
        t = table("Start-up: `srlvic ARGS` in a fresh interpreter", ("args", "median s", "range s"))
        for e in doc["startup"].values():
            rng = f"{_f(e['min_s'], '.3f')}–{_f(e['max_s'], '.3f')}"
            t.add_row(" ".join(e["args"]), _f(e["median_s"], ".3f"), rng)
        out.append(t)
    rt = doc.get("runtime")
    if rt and "loop" in rt:
        loop, late = rt["loop"], rt["loop"]["lateness_us"]
        t = table(
            f"Runtime: `srlvic run --device sim`, {rt['duration_s']:g} s, {rt['controller']} on "
            f"the {rt['profile']} profile, {rt['details'].get('scheduling', '?')}",
            ("figure", "value"),
        )
        t.add_row("rate [Hz]", _f(loop["rate_hz"], ".3f"))
        t.add_row("lateness p50 / p99 / max [µs]", f"{_f(late['p50'], '.1f')} / "
                  f"{_f(late['p99'], '.1f')} / {_f(late['max'], '.0f')}")  # fmt: skip
        t.add_row(
            "overruns", f"{loop['overruns']} ({100 * rt['details']['overrun_fraction']:.2f} %)"
        )
        t.add_row("trips", ", ".join(f"{x['cause']} {x['channel']}" for x in rt["trips"]) or "none")
        for key, m in rt.get("metrics", {}).items():
            t.add_row(f"{key}: run / simulate", f"{_f(m['run'])} / {_f(m['simulate'])}")
        out.append(t)
    return out


def _flat(doc: dict[str, Any], prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for key, v in doc.items():
        name = f"{prefix}{key}"
        if isinstance(v, dict):
            out.update(_flat(v, name + "."))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out[name] = float(v)
    return out


COMPARED = (
    "tick.iic_low.median_us",
    "tick.iic_low.p99_us",
    "tick.iic_high.median_us",
    "tick.vic.median_us",
    "tick.vic.p99_us",
    "tick.vic_contact.median_us",
    "tick.vic_contact.p99_us",
    "tick.vic_network.median_us",
    "tick.vic_network.p99_us",
    "tick.vic_rule.median_us",
    "tick.vic_rule.p99_us",
    "plant.kernel.median_us",
    "plant.pinocchio.median_us",
    "closed_loop.iic_low.rtf",
    "closed_loop.iic_high.rtf",
    "closed_loop.vic.rtf",
    "closed_loop.vic_network.rtf",
    "closed_loop.vic_rule.rtf",
    "closed_loop.vic_compiled.rtf",
    "closed_loop.vic_rule_compiled.rtf",
    "ratios.speed_vic_compiled_over_mujoco",
    "batched.ideal.sim_s_per_wall_s",
    "hardware.closed_loop.vic.rtf",
    "hardware.closed_loop.vic_compiled.rtf",
    "hardware.batched.sim_s_per_wall_s",
    "compile.compile_s",
    "anchors.pinocchio.rtf",
    "anchors.mujoco.rtf",
    "anchors.mujoco.mj_step_us",
    "end_to_end.warm.wall_s",
    "end_to_end.warm.peak_rss_mib",
    "startup.help.median_s",
    "startup.argument_error.median_s",
    "runtime.loop.rate_hz",
    "runtime.loop.lateness_us.p99",
    "runtime.details.overrun_fraction",
)


def compare_table(old: dict[str, Any], new: dict[str, Any]) -> Any:
    """A table of the main figures of two benchmark documents side by side."""
    from rich.table import Table

    a, b = _flat(old), _flat(new)
    t = Table(
        title="Comparison",
        caption=f"old: {old.get('timestamp')} {old.get('machine', {}).get('cpu_model', '')}, "
        f"load {old.get('load_before')}; new: {new.get('timestamp')} "
        f"{new.get('machine', {}).get('cpu_model', '')}, load {new.get('load_before')}",
    )
    for col in ("figure", "old", "new", "new / old"):
        t.add_column(col, justify="right" if col != "figure" else "left")
    for key in COMPARED:
        if key not in a and key not in b:
            continue
        x, y = a.get(key), b.get(key)
        r = y / x if x and y is not None else None
        t.add_row(key, _f(x), _f(y), _f(r, ".3f"))
    return t
