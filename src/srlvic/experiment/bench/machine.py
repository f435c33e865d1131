"""Benchmark budgets, the machine's description and latency statistics."""

from __future__ import annotations

import os
import platform
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

SCHEMA = "srlvic-bench/1"

TARGETS: dict[str, tuple[str, float, str]] = {
    # key: (comparison, bound, description)
    "tick_vic_median_us": ("<=", 30.0, "VIC control tick, median [µs]"),
    "tick_vic_p99_us": ("<=", 100.0, "VIC control tick, 99th percentile [µs]"),
    "rtf_vic": (">=", 50.0, "closed-loop VIC, real-time factor [×]"),
    "speed_vic_compiled_over_mujoco": (
        ">=",
        10.0,
        "compiled closed-loop VIC ÷ the MuJoCo anchor, ideal profile, real-time factors [×]",
    ),
    "e2e_wall_s": ("<=", 20.0, "default `srlvic simulate` (3 × 120 s, figures), wall [s]"),
    "cli_help_s": ("<=", 0.3, "`srlvic --help` in a fresh interpreter, median wall [s]"),
    "cli_error_s": ("<=", 0.3, "an argument error in a fresh interpreter, median wall [s]"),
    "runtime_rate_rel_error": ("<=", 0.005, "`srlvic run --device sim`: |rate − 1 kHz| / 1 kHz"),
    "runtime_p99_us": ("<=", 500.0, "`srlvic run --device sim`: lateness p99 [µs]"),
    "runtime_overrun_fraction": ("<", 0.005, "`srlvic run --device sim`: overrun fraction"),
}


@dataclass(frozen=True)
class Budget:
    """How much of each measurement to run."""

    name: str
    duration: float
    """Simulated time of each closed-loop run [s] (the tick streams are these runs' ticks)."""
    pinocchio_periods: int
    """Control periods timed on the Pinocchio plant path."""
    anchor_duration: float
    """Simulated time of each anchor's closed-loop run [s]."""
    e2e_duration: float | None
    """``--duration`` of the end-to-end ``srlvic simulate`` (``None``: its default, 120 s)."""
    e2e_figures: bool
    """The end-to-end run writes its figures."""
    runtime_duration: float | None = None
    """Real-time ``srlvic run --device sim`` run [s] (``None``: not measured)."""
    repeats: int = 1
    """Timed runs of each compiled loop on the main profile and of each anchor; the fastest is
    reported (a shared VM's speed can swing by 2 × within minutes, and a ratio of two single
    runs with it)."""

    def __post_init__(self) -> None:
        if self.repeats < 1:
            raise ValueError(f"budget {self.name}: repeats = {self.repeats}, expected at least 1")


BUDGETS: dict[str, Budget] = {
    "full": Budget("full", 120.0, 10_000, 60.0, None, True, 120.0, 3),
    "quick": Budget("quick", 20.0, 2_000, 10.0, None, True, 10.0, 3),
    "tiny": Budget("tiny", 0.3, 100, 0.2, 2.0, False, 1.0, 1),
}


# ==================================================================================================
# Machine and statistics
# ==================================================================================================
def machine() -> dict[str, Any]:
    """Description of this machine and of the software measured."""
    from importlib.metadata import PackageNotFoundError, version

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions: dict[str, str | None] = {}
    for name in ("srlvic", "numpy", "pin", "numba", "mujoco", "scipy"):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": cpu,
        "cores": os.cpu_count(),
        "cores_allowed": affinity,
        "memory_gib": _memory_gib(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "versions": versions,
        "git_commit": _git_commit(),
    }


def _memory_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except (OSError, ValueError, IndexError):
        pass
    return None


def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


def _load() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def _timer_overhead_ns(n: int = 20_000) -> float:
    """Median cost of a ``perf_counter_ns`` pair with nothing between (subtracted from samples)."""
    clock = time.perf_counter_ns
    out = np.empty(n)
    for i in range(n):
        t0 = clock()
        out[i] = clock() - t0
    return float(np.median(out))


def latency_stats(samples_ns: Array, overhead_ns: float = 0.0) -> dict[str, Any]:
    """Median, 99th percentile, mean, min and max of latency samples [µs] and their count."""
    us = (np.asarray(samples_ns, dtype=float) - overhead_ns) / 1e3
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99.0)),
        "p999_us": float(np.percentile(us, 99.9)),
        "mean_us": float(np.mean(us)),
        "min_us": float(np.min(us)),
        "max_us": float(np.max(us)),
        "n": int(us.shape[0]),
    }
