"""The paper's comparison from Python: the three controllers on one walk, side by side.

What `srlvic simulate` does, as library calls: resolve a configuration (the default hardware
profile, any overrides), prepare the scenario (gait → reference → torso trajectory), run fixed
low impedance, fixed high impedance and VIC on it, summarise each run per step, and draw the
interaction force. Without an argument the walk is the bundled normative gait (2.0 km/h); any
gait file `srlvic gait show` reads works (e.g. a WBDS `...ang.txt` or an OpenSim `.mot`).

    python examples/compare_controllers.py [GAIT_FILE] [--duration S] [--out force.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from srlvic.errors import SrlvicError
from srlvic.experiment.assemble import prepare, run_controllers
from srlvic.experiment.config import load_config
from srlvic.experiment.plots import interaction_force

DURATION = 20.0  # simulated walk [s]


def overrides(gait_file: str | None, duration: float) -> dict[str, Any]:
    """The configuration's changes from the defaults (the nested form of `--set` items)."""
    out: dict[str, Any] = {"simulation": {"duration": duration}}
    if gait_file is not None:
        out["gait"] = {"file": gait_file}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gait", nargs="?", help="a gait file (default: the normative gait)")
    parser.add_argument("--duration", type=float, default=DURATION, help="walk [s]")
    parser.add_argument("--out", type=Path, default=Path("compare_force.png"))
    args = parser.parse_args()
    try:
        cfg = load_config(None, overrides(args.gait, args.duration))
        prepared = prepare(cfg)
        results = run_controllers(cfg, prepared)
    except SrlvicError as exc:  # a bad file or value: one line, as the CLI says it
        parser.exit(2, f"compare_controllers: error: {exc}\n")
    rec = prepared.recording
    print(f"{rec.provenance.source}: {rec.speed_m_s:.2f} m/s, {results.duration_s:.0f} s")
    print(
        f"{'controller':<10} {'steps':>5} {'peak force [N]':>16} {'RMSJ [N/s²]':>14} {'hip RMSE':>9}"
    )
    for kind, s in results.summaries.items():
        peak, rmsj = s["peak_force_N"], s["rmsj"]
        print(
            f"{kind:<10} {s['steps']:>5} {peak['mean']:>8.1f} ± {peak['sd']:<5.1f}"
            f" {rmsj['mean']:>14.3g} {s['rmse_hip_deg']:>7.2f} °"
        )
    fig = interaction_force(list(results.logs.values()))
    fig.savefig(args.out, dpi=110)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
