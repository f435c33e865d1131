"""One hardware mechanism swept: how stiff the strap that holds the SRL's frame to the user is.

The default hardware profile (`cubemars`) hangs the SRL on a 2 kg frame strapped to the pelvis at
10 kN/m (two cuff pads at the measured 2.1–4.5 N/mm, Schiebl et al. 2025; docs/model.md). This
script runs fixed high impedance and VIC on the bundled normative gait for each strap
stiffness and prints, per value, the support (peak interaction force), the comfort measure of
the paper (RMSJ of the force rise; HI/VIC > 1 means VIC is the smoother), the force ringing in
the first 80 ms after touchdown and the foot's bounces (extra touchdowns within a step; 0: none).
Any other number of the configuration sweeps the same way (`srlvic config` lists them).

    python examples/strap_sweep.py [--duration S] [--stiffness K1 K2 ...]
"""

from __future__ import annotations

import argparse
from typing import Any

from srlvic.errors import SrlvicError
from srlvic.experiment.assemble import run_controllers
from srlvic.experiment.config import load_config

STIFFNESS = (2.5e3, 5e3, 1e4, 2e4)  # strap stiffness [N/m]; 1e4 is the profile's
DURATION = 12.0  # simulated walk per run [s]


def overrides(stiffness: float, duration: float) -> dict[str, Any]:
    """HI and VIC on the default profile with the strap at ``stiffness`` [N/m]."""
    return {
        "hardware": {"strap": {"stiffness": stiffness}},
        "simulation": {"duration": duration, "controllers": ["iic_high", "vic"]},
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=DURATION, help="walk per run [s]")
    parser.add_argument("--stiffness", type=float, nargs="+", default=STIFFNESS, help="[N/m]")
    args = parser.parse_args()
    print(
        f"{'strap [N/m]':>11} {'peak HI / VIC [N]':>18} {'RMSJ HI/VIC':>11}"
        f" {'ringing HI / VIC [N]':>21} {'bounces HI / VIC':>16}"
    )
    for k in args.stiffness:
        try:
            cfg = load_config(None, overrides(k, args.duration))
            results = run_controllers(cfg)
        except SrlvicError as exc:  # an out-of-range value: one line, naming the key
            parser.exit(2, f"strap_sweep: error: {exc}\n")
        hi, vic = results.summaries["iic_high"], results.summaries["vic"]
        print(
            f"{k:>11.0f} {hi['peak_force_N']['mean']:>8.1f} / {vic['peak_force_N']['mean']:<7.1f}"
            f" {hi['rmsj']['mean'] / vic['rmsj']['mean']:>11.2f}"
            f" {hi['ringing_N']['mean']:>9.2f} / {vic['ringing_N']['mean']:<9.2f}"
            f" {hi['bounces']:>7d} / {vic['bounces']:<7d}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
