"""The scripts of ``benchmarks/`` run (they are outside ``testpaths``; ``bench_speed.py`` once
failed on import unseen). Nothing is asserted about the times."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=600, check=False
    )


def test_bench_network_period_prints_every_ratio():
    pytest.importorskip("mujoco")
    res = _run([str(BENCHMARKS / "bench_network_period.py"), "5", "0.01"])
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    names = {"vic_network_every_tick", "vic_network_every_0.01_s", "vic_rule"}
    assert set(out["us_per_tick"]) == set(out["over_mujoco_best"]) == names
    assert out["ticks"] == 5000
    for name in names:
        best, median = out["us_per_tick"][name]["best"], out["us_per_tick"][name]["median"]
        assert 0.0 < best <= median
        assert math.isclose(out["over_mujoco_best"][name], out["mujoco_us_per_tick"] / best)


def test_bench_speed_runs_once_each():
    pytest.importorskip("pytest_benchmark")
    res = _run(["-m", "pytest", str(BENCHMARKS / "bench_speed.py"), "--benchmark-disable", "-q"])
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert "passed" in res.stdout and "failed" not in res.stdout
