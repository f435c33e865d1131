"""The benchmark code runs (on a tiny budget) and writes a complete document. No timing is
asserted: the figures depend on the machine and its load."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from srlvic.cli import app
from srlvic.experiment import bench


@pytest.fixture(scope="module")
def doc() -> dict:
    return bench.run("tiny", e2e=True)


def test_tiny_run_measures_every_figure(doc: dict):
    for name in ("iic_low", "iic_high", "vic", "vic_contact"):
        s = doc["tick"][name]
        assert s["n"] > 0 and math.isfinite(s["median_us"]) and s["p99_us"] >= s["min_us"]
    for name in ("iic_low", "iic_high", "vic", "vic_compiled"):
        assert doc["closed_loop"][name]["rtf"] > 0.0
    assert doc["closed_loop"]["vic_compiled"]["loop"] == "compiled"
    assert len(doc["closed_loop"]["vic_compiled"]["runs_wall_s"]) == bench.BUDGETS["tiny"].repeats
    assert doc["ratios"]["speed_vic_compiled_over_mujoco"] is None or (
        doc["ratios"]["speed_vic_compiled_over_mujoco"] > 0.0
    )
    assert doc["scenario"]["profile"] == "ideal"  # the plant the anchors model
    assert doc["batched"]["ideal"]["sim_s_per_wall_s"] > 0.0
    hw = doc["hardware"]
    assert hw["closed_loop"]["vic_compiled"]["rtf"] > 0.0 and hw["batched"]["runs"] == 2
    assert len(hw["mechanisms"]) >= 9
    assert all("us_per_tick" in m for m in hw["mechanisms"].values()), hw["mechanisms"]
    other = "vic_rule" if doc["controllers"]["vic"]["phase_source"] == "network" else "vic_network"
    assert other in doc["tick"] or other in doc["missing"]
    assert doc["tick"]["vic_contact"]["phase_changes"] > 0  # the schedule was exercised
    for backend in ("kernel", "pinocchio"):
        assert doc["plant"][backend]["per_physics_step_us"] > 0.0
    assert doc["anchors"]["pinocchio"]["available"] and doc["anchors"]["pinocchio"]["finite"]
    mj = doc["anchors"]["mujoco"]
    assert mj["available"] or mj["reason"]
    e2e = doc["end_to_end"]["warm"]
    assert e2e["wall_s"] > 0.0 and e2e["peak_rss_mib"] > 10.0
    st = doc["startup"]  # help answers 0, an argument error 2 (a user mistake)
    assert st["help"]["exit_code"] == 0 and st["argument_error"]["exit_code"] == 2
    assert all(0.0 < e["min_s"] <= e["median_s"] <= e["max_s"] for e in st.values())
    rt = doc["runtime"]
    assert rt["loop"]["rate_hz"] > 0.0 and rt["profile"] == "cubemars"
    assert set(rt["metrics"]) == {"peak_force_N", "rmse_hip_swing_deg", "rmse_knee_swing_deg"}
    targets = {t["name"]: t for t in doc["targets"]}
    assert targets["runtime_p99_us"]["value"] == rt["loop"]["lateness_us"]["p99"]
    m = doc["machine"]
    assert m["python"] and m["versions"]["numpy"] and m["cores"] >= 1
    assert doc["timestamp"] and doc["load_before"] is not None
    json.dumps(doc)  # serialisable as it is


def test_targets_are_evaluated_but_the_shortened_end_to_end_run_is_not_judged(doc: dict):
    rows = {r["name"]: r for r in doc["targets"]}
    assert set(rows) == set(bench.TARGETS)
    assert rows["tick_vic_median_us"]["met"] in (True, False)
    assert rows["e2e_wall_s"]["met"] is None  # tiny budget: not the default 3 × 120 s run


def test_tables_and_comparison_render(doc: dict):
    from rich.console import Console

    console = Console(width=120, record=True)
    for t in bench.tables(doc):
        console.print(t)
    console.print(bench.compare_table(doc, doc))
    text = console.export_text()
    assert "median" in text and "Targets" in text and "1.000" in text


def test_mjcf_matches_the_pinocchio_model():
    mujoco = pytest.importorskip("mujoco")
    from srlvic.model import SRLModel
    from srlvic.sim.contact import GroundParams

    srl = SRLModel.from_params()
    m = mujoco.MjModel.from_xml_string(bench.mjcf(srl, GroundParams(), 5e-4))
    assert m.nq == 2 and m.nu == 2 and m.nmocap == 1
    thigh, shank = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("thigh", "shank"))
    inertias = srl.model.inertias
    expected = [inertias[srl.hip_joint_id].mass, inertias[srl.knee_joint_id].mass]
    np.testing.assert_allclose(m.body_mass[[thigh, shank]], expected, rtol=1e-12)
    np.testing.assert_allclose(m.jnt_range, np.column_stack([srl.q_lower, srl.q_upper]))  # radians
    # the same joint-space inertia and gravity torques at a state (torso upright at rest)
    import pinocchio as pin

    d = mujoco.MjData(m)
    q_s = np.array([0.4, 0.9])
    d.qpos[:] = q_s
    d.mocap_pos[0] = [0.1, 0.0, 1.0]
    d.mocap_quat[0] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(m, d)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    data = srl.model.createData()
    q = np.concatenate([[0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], q_s])
    np.testing.assert_allclose(M, pin.crba(srl.model, data, q)[6:, 6:], rtol=1e-9, atol=1e-12)
    g = pin.rnea(srl.model, data, q, np.zeros(8), np.zeros(8))[6:]
    np.testing.assert_allclose(d.qfrc_bias, g, rtol=1e-9, atol=1e-12)


def test_mujoco_missing_is_reported_not_fatal(monkeypatch: pytest.MonkeyPatch):
    import builtins

    real_import = builtins.__import__

    def no_mujoco(name: str, *args, **kwargs):
        if name == "mujoco":
            raise ImportError("No module named 'mujoco'", name="mujoco")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mujoco)
    out = bench.mujoco_anchor(None, bench.PDGains(1.0, 1.0, 1.0, 1.0), 10)
    assert out["available"] is False and "mujoco" in out["reason"]


def test_the_fastest_of_the_repeats_is_reported():
    from srlvic.experiment.bench.suite import _fastest

    walls = iter([0.30, 0.10, 0.20])
    out = _fastest(lambda: {"available": True, "wall_s": next(walls), "rtf": 1.0}, 3)
    assert out["wall_s"] == 0.10 and out["runs_wall_s"] == [0.30, 0.10, 0.20]
    missing = {"available": False, "reason": "mujoco not installed"}
    assert _fastest(lambda: missing, 3) == missing


def test_a_budget_needs_a_timed_run():
    with pytest.raises(ValueError, match="repeats = 0"):
        bench.Budget("none", 1.0, 10, 1.0, None, False, repeats=0)
    assert bench.BUDGETS["quick"].repeats == bench.BUDGETS["full"].repeats == 3


def test_cli_writes_json(tmp_path: Path):
    out = tmp_path / "b.json"
    res = CliRunner().invoke(
        app, ["bench", "--budget", "tiny", "--no-e2e", "--out", str(out), "--compare", str(out)]
    )
    assert res.exit_code == 2  # the file to compare with does not exist yet: a user error
    res = CliRunner().invoke(
        app, ["bench", "--budget", "tiny", "--no-e2e", "--no-anchors", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(out.read_text())
    assert doc["schema"] == bench.SCHEMA and "end_to_end" not in doc
    res = CliRunner().invoke(
        app,
        ["bench", "--budget", "tiny", "--no-e2e", "--no-anchors", "--out", str(out), "--compare",
         str(out)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "Comparison" in res.output
