"""The compiled VIC beside the MuJoCo anchor with the network classifying every tick, every
``controller.network_period`` seconds, and with the rule (docs/benchmarks.md, "The network at a
classifier's rate"):

    pip install -e ".[bench]" && python benchmarks/bench_network_period.py [duration] [period]

``duration``: simulated seconds per compiled run (default 20); ``period``: the network's period
[s] (default 0.01). The ideal profile (the plant the anchor models, at its time step), five
rounds after a warm-up with the variants interleaved (best and median), the anchor best of three
10 s runs, pinned to the last allowed core. Prints one JSON line. Not part of the test suite; nothing is asserted about the times.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
from typing import Any

from srlvic.experiment import bench
from srlvic.experiment.assemble import make_controller
from srlvic.experiment.bench.anchors import PDGains, mujoco_anchor

RUNS = 5
"""Timed compiled runs per variant (the best is reported)."""
ANCHOR_RUNS = 3
"""Timed MuJoCo anchor runs (the best is reported)."""
ANCHOR_DURATION = 10.0
"""Simulated time of one anchor run [s]."""


def _us_per_tick(sc: Any, controllers: dict[str, Any], n: int, seed: int) -> dict[str, Any]:
    """Each controller's compiled run of ``n`` ticks, :data:`RUNS` rounds with the controllers
    interleaved (this VM's speed drifts within a process), after a warm-up: the best and the
    median [µs per tick]."""
    for c in controllers.values():
        bench.closed_loop(sc, c, min(n, 200), seed, "compiled")
    walls: dict[str, list[float]] = {name: [] for name in controllers}
    for _ in range(RUNS):
        for name, c in controllers.items():
            walls[name].append(bench.closed_loop(sc, c, n, seed, "compiled")[1] / n * 1e6)
    return {name: {"best": min(w), "median": statistics.median(w)} for name, w in walls.items()}


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    period = float(sys.argv[2]) if len(sys.argv) > 2 else 0.01
    os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
    prepared = bench.default_prepared(duration, "ideal")
    sc, cfg, model = prepared.scenario, prepared.config, prepared.controller_model
    seed = cfg.simulation.seed
    n = min(sc.n_ticks, round(duration / sc.dt))
    c = cfg.controller
    variants = {
        "vic_network_every_tick": cfg.replace(controller=c.replace(phase_source="network")),
        f"vic_network_every_{period:g}_s": cfg.replace(
            controller=c.replace(phase_source="network", network_period=period)
        ),
        "vic_rule": cfg.replace(controller=c.replace(phase_source="rule")),
    }
    us = _us_per_tick(
        sc, {k: make_controller(v, model, "vic") for k, v in variants.items()}, n, seed
    )
    m = min(sc.n_ticks, round(ANCHOR_DURATION / sc.dt))
    anchor = [mujoco_anchor(sc, PDGains.from_config(cfg), m) for _ in range(ANCHOR_RUNS)]
    if not anchor[0].get("available", True):
        raise SystemExit(f"the MuJoCo anchor is not available: {anchor[0]['reason']}")
    mj_us = min(a["per_control_period_us"] for a in anchor)
    out = {
        "ticks": n,
        "mujoco_us_per_tick": mj_us,
        "us_per_tick": us,
        "over_mujoco_best": {name: mj_us / v["best"] for name, v in us.items()},
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
