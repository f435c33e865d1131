"""The runnable examples run (CI runs them with a non-interactive matplotlib backend)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_plant_pd_example_runs_and_saves_its_figure(tmp_path):
    out = tmp_path / "plant_pd.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / "plant_pd.py"), str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert out.is_file() and out.stat().st_size > 10_000
    assert "peak foot force" in res.stdout


def test_rl_example_prints_both_returns():
    import pytest

    pytest.importorskip("gymnasium")
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / "rl_walk.py")],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert "random policy:" in res.stdout and "rule-based VIC:" in res.stdout
    assert "rule-based VIC beats random" in res.stdout


def _run_example(
    name: str, *args: str, cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=600,
        check=False,
    )


def test_compare_controllers_example_prints_the_three_runs_and_saves_the_figure(tmp_path):
    out = tmp_path / "force.png"
    res = _run_example("compare_controllers.py", "--duration", "6", "--out", str(out))
    assert res.returncode == 0, res.stderr
    rows = {line.split()[0]: line.split() for line in res.stdout.splitlines()[2:5]}
    assert set(rows) == {"iic_low", "iic_high", "vic"}
    for cells in rows.values():
        assert int(cells[1]) >= 2  # steps on 6 s of a 2 km/h walk (stride about 1.3 s)
    # the support-force finding of the paper on this slow walk: HI and VIC carry more than LI
    assert float(rows["iic_high"][2]) > float(rows["iic_low"][2])
    assert float(rows["vic"][2]) > float(rows["iic_low"][2])
    assert out.is_file() and out.stat().st_size > 10_000


def test_compare_controllers_example_refuses_a_missing_gait_file_in_one_line(tmp_path):
    res = _run_example("compare_controllers.py", str(tmp_path / "missing.mot"))
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "missing.mot" in res.stderr


def test_strap_sweep_example_support_grows_with_the_strap_stiffness():
    res = _run_example("strap_sweep.py", "--duration", "6", "--stiffness", "3000", "20000")
    assert res.returncode == 0, res.stderr
    soft, stiff = (line.split() for line in res.stdout.splitlines()[1:3])
    assert (float(soft[0]), float(stiff[0])) == (3000.0, 20000.0)
    # a softer strap gives way under the leg's push: less peak force, for HI and for VIC
    assert float(stiff[1]) > float(soft[1]) and float(stiff[3]) > float(soft[3])
