"""``srlvic simulate``: output shape, reproducibility, and bad input (exit status 2, one line)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from srlvic.cli import app

RUNNER = CliRunner()
SHORT = ["--duration", "4", "--no-figures", "--no-report"]  # the report: tests/report


def _run(args: list[str]):
    return RUNNER.invoke(app, ["simulate", *args])


@pytest.fixture(scope="module")
def json_run(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("sim") / "a"
    res = _run([*SHORT, "--json", "--out", str(out), "--seed", "3"])
    assert res.exit_code == 0, res.output
    return {"doc": json.loads(res.stdout), "out": out}


def test_json_follows_the_documented_shape(json_run):
    doc = json_run["doc"]
    assert set(doc) >= {"controllers", "gait", "config", "version"}
    assert set(doc["controllers"]) == {"iic_low", "iic_high", "vic"}
    for s in doc["controllers"].values():
        for key in ("peak_force_N", "rmsj", "impact_N_per_s"):
            assert set(s[key]) == {"mean", "sd"}
        for key in ("rmse_hip_deg", "rmse_knee_deg", "steps", "guard_rejections", "peak_torque_Nm"):
            assert key in s
    assert set(doc["gait"]) >= {"source", "speed_m_s", "duration_s", "strides"}
    assert doc["gait"]["duration_s"] == pytest.approx(4.0, abs=1e-9)
    assert doc["config"]["simulation"]["seed"] == 3


def test_results_folder_contents(json_run):
    out: Path = json_run["out"]
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "config.toml"} <= names
    assert {f"timeseries_{k}.parquet" for k in ("iic_low", "iic_high", "vic")} <= names
    pd = pytest.importorskip("pandas")
    df = pd.read_parquet(out / "timeseries_vic.parquet")
    assert {"t", "q_hip", "q_knee", "f_int_z", "grf_z", "phase", "K", "B"} <= set(df.columns)
    assert len(df) == 4000


def test_same_seed_same_summary(json_run, tmp_path):
    res = _run([*SHORT, "--json", "--out", str(tmp_path / "b"), "--seed", "3"])
    assert res.exit_code == 0
    again = json.loads(res.stdout)
    first = dict(json_run["doc"])
    assert again["controllers"] == first["controllers"]


def test_the_resolved_config_repeats_the_run(json_run, tmp_path):
    cfg = json_run["out"] / "config.toml"
    res = _run(
        [
            "--config",
            str(cfg),
            "--json",
            "--no-figures",
            "--no-report",
            "--out",
            str(tmp_path / "c"),
        ]
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["controllers"] == json_run["doc"]["controllers"]


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--controllers", "iic_low,pid"], "unknown controller 'pid'"),
        (["--duration", "-3"], "--duration"),
        (["--gait", "/nonexistent/walk.mot"], "walk.mot"),
        (["--speed", "-1"], "speed"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle, tmp_path):
    out = tmp_path / "res"
    res = _run([*SHORT, "--out", str(out), *args])
    assert res.exit_code == 2
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and needle in err
    assert not out.exists()  # no results folder left behind


def test_unreadable_gait_file(tmp_path):
    bad = tmp_path / "walk.csv"
    bad.write_text("time,a\n0,1\n")
    res = _run([*SHORT, "--gait", str(bad), "--out", str(tmp_path / "r")])
    assert res.exit_code == 2
    assert "walk.csv" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_existing_non_empty_output_needs_force(tmp_path):
    out = tmp_path / "full"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    res = _run([*SHORT, "--out", str(out)])
    assert res.exit_code == 2 and "--force" in res.stderr
    assert (out / "keep.txt").read_text() == "mine"


@pytest.mark.parametrize("cores", [{0}, {0, 1}])
def test_the_report_is_the_same_with_the_animation_in_a_second_process(
    tmp_path, monkeypatch, cores
):
    # one core: figures, then the animation, in this process; two: the animation renders in a
    # second process beside the figures. Either way: every figure, and the walk in the page
    import tempfile

    import srlvic.cli.simulate as sim_cli

    monkeypatch.setattr(sim_cli, "_cores", lambda: cores)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    out = tmp_path / "run"
    res = _run(["--duration", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    names = {p.name for p in out.iterdir()}
    for fig in ("joint_trajectories", "interaction_force", "vic_impedance", "step_metrics"):
        assert {f"{fig}.png", f"{fig}.pdf"} <= names
    page = (out / "report.html").read_text()
    assert 'id="animation"' in page and "The walk from t = " in page
    assert not list(scratch.iterdir())  # no temporary left behind


def test_a_helper_process_that_died_costs_only_time(tmp_path, monkeypatch):
    # the animation's helper process is gone (a script without a __main__ guard, killed …):
    # the report renders it here, and the run's outputs are complete
    from concurrent.futures.process import BrokenProcessPool

    import srlvic.cli.simulate as sim_cli

    class Dead:
        def submit(self, *args, **kwargs):
            raise BrokenProcessPool("the helper died")

        def shutdown(self, **kwargs):
            pass

    monkeypatch.setattr(sim_cli, "report_helper", lambda wanted: Dead() if wanted else None)
    out = tmp_path / "run"
    res = _run(["--duration", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    page = (out / "report.html").read_text()
    assert 'id="animation"' in page and (out / "joint_trajectories.png").is_file()
