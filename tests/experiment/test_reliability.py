"""The fault matrix (srlvic.experiment.reliability): the stability criterion on synthetic runs,
the JSON schema, and the issue's safety requirements in closed loop on the default hardware
(non-finite input → zero torque within one tick; a silent motor → safe stop within two ticks of
the watchdog deadline)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from pydantic import TypeAdapter

from srlvic.experiment import reliability as rel
from srlvic.sim.faults import Fault
from srlvic.sim.runner import RunLog

DT = 1e-3
N = 4000
LO, HI = np.array([-0.5, 0.0]), np.array([1.5, 2.0])
LIMITS = np.array([20.0, 10.0])
FAULT = TypeAdapter(Fault)
ONSET, END = 1.0, 1.2


def synthetic(onset: float | None = ONSET, end: float | None = END) -> RunLog:
    """A clean-looking run: joints tracking a sine with a 2° knee error, a foot force of 300 N."""
    t = np.arange(N) * DT
    q_d = np.column_stack([0.5 + 0.3 * np.sin(2 * np.pi * t), 1.0 + 0.5 * np.sin(2 * np.pi * t)])
    q = q_d + np.array([0.0, math.radians(2.0)])
    data = {
        "t": t,
        "q": q,
        "q_d": q_d,
        "v": np.zeros((N, 2)),
        "tau": np.full((N, 2), 5.0),
        "grf": np.column_stack([np.zeros(N), np.zeros(N), 300.0 * (np.sin(2 * np.pi * t) > 0)]),
        "f_int": np.zeros((N, 3)),
        "foot": np.zeros((N, 3)),
        "base": np.tile([0, 0, 1, 0, 0, 0, 1.0], (N, 1)),
        "safe_stop": np.zeros(N, dtype=bool),
        "fault": np.zeros(N, dtype=bool),
        "K": np.full(N, 60.0),
        "guard_ok": np.ones(N, dtype=bool),
    }
    injected = [{"kind": "imu_bias", "name": "imu_bias", "onset_s": onset, "end_s": end}]
    return RunLog("vic", data, DT, {"injected": injected, "trips": []})


FAULT_ROW = FAULT.validate_python({"kind": "imu_bias", "start": ONSET, "duration": END - ONSET})


def judge(run: RunLog) -> rel.Cell:
    return rel.judge(synthetic(), run, LO, HI, LIMITS, FAULT_ROW, "g")


def test_a_run_like_its_clean_twin_is_stable():
    cell = judge(synthetic())
    assert cell.stable and cell.reasons == [] and cell.limit_violations == 0
    assert cell.rmse_change_deg == pytest.approx(0.0) and cell.peak_force_change == 0.0


def test_not_finite_is_unstable():
    run = synthetic()
    run["grf"][2000, 2] = math.nan
    assert not judge(run).stable and "not finite" in judge(run).reasons


@pytest.mark.parametrize("beyond_deg,stable", [(1.5, True), (2.5, False)])
def test_a_joint_beyond_its_stop_by_more_than_2_degrees(beyond_deg, stable):
    run = synthetic()
    run["q"][1500, 1] = HI[1] + math.radians(beyond_deg)
    run["q_d"][1500, 1] = run["q"][1500, 1]  # no tracking error: only the stop counts
    assert judge(run).stable is stable


@pytest.mark.parametrize("factor,stable", [(1.9, True), (2.1, False)])
def test_the_foot_force_is_bounded_by_twice_the_clean_peak(factor, stable):
    run = synthetic()
    run["grf"][1100, 2] = factor * 300.0
    assert judge(run).stable is stable


@pytest.mark.parametrize(
    "until,excess_deg,stable",
    [
        (END + 0.9, 6.0, True),  # back under 5° within 1 s of the end
        (END + 1.1, 6.0, False),  # still 6° above clean 1.1 s after the end
        (3.9, 4.5, True),  # 4.5° above clean to the end: within the tolerance
    ],
)
def test_the_tracking_error_must_be_back_within_1_s(until, excess_deg, stable):
    run = synthetic()
    k0, k1 = round(ONSET / DT), round(until / DT)
    run["q"][k0:k1, 1] += math.radians(excess_deg)
    cell = judge(run)
    assert cell.stable is stable, cell.reasons
    assert cell.max_excess_deg == pytest.approx(excess_deg, abs=1e-6)


def test_torque_beyond_a_limit_counts_ticks():
    run = synthetic()
    run["tau"][100:103, 1] = 10.5
    cell = judge(run)
    assert cell.limit_violations == 3 and not cell.stable
    assert cell.max_abs_torque_Nm == pytest.approx(10.5)


def test_a_fault_that_never_acted_is_reported():
    cell = rel.judge(synthetic(), synthetic(None, None), LO, HI, LIMITS, FAULT_ROW, "g")
    assert cell.reasons == ["not applied"]


def test_a_fault_still_acting_at_the_end_is_unstable():
    cell = judge(synthetic(ONSET, None))
    assert not cell.stable and "still acts" in cell.reasons[0]


@pytest.mark.parametrize("end", [1.2, 3.8])
def test_a_late_window_asks_for_a_run_long_enough_to_judge_its_recovery(end):
    # window end + the 1 s recovery delay + twice the 0.25 s check span, in 1 ms ticks
    run = synthetic(ONSET, end)
    assert rel.needed_ticks(run) == round((end + 1.0 + 0.5) / DT)
    short = rel.judge(synthetic(), run, LO, HI, LIMITS, FAULT_ROW, "g")
    assert short.stable == (rel.needed_ticks(run) <= N)
    assert rel.needed_ticks(synthetic(ONSET, None)) == 0


def test_the_json_schema_is_the_issue_s():
    cells = [judge(synthetic()), judge(synthetic(ONSET, None))]
    doc = rel.matrix_json(cells)
    assert set(doc) == {"cells", "summary"}
    assert set(doc["cells"][0]) == {
        "fault", "controller", "gait", "stable", "limit_violations", "max_abs_torque_Nm",
        "trips", "time_to_safe_ms", "peak_force_change", "rmse_change_deg",
    }  # fmt: skip
    assert doc["summary"] == {"cells": 2, "unstable": 1, "limit_violations": 0}


def test_the_default_matrix_has_every_kind_of_the_issue():
    from srlvic.sim.faults import FAULT_KINDS

    faults = rel.default_faults()
    assert {f.kind for f in faults} == set(FAULT_KINDS)
    names = [f.name for f in faults]
    assert len(set(names)) == len(names)
    assert {f.ticks for f in faults if f.kind == "delay_spike"} == {1, 5, 10}
    assert {f.height for f in faults if f.kind == "ground_step"} == {-0.03, 0.03}
    assert all(f.duration == pytest.approx(0.1) for f in faults if f.kind == "phase_wrong")


# -- closed loop on the default configuration (the cubemars hardware) ----------------------------
@pytest.fixture(scope="module")
def loop():
    from srlvic.experiment.assemble import make_controller, prepare
    from srlvic.experiment.config import load_config
    from srlvic.sim.runner import simulate

    cfg = load_config(
        None,
        {
            "simulation": {"duration": 4.0, "supervisor": True},
            "runtime": {"supervisor": {"rearm_after": 0.2}},
        },
    )
    prepared = prepare(cfg)
    sc = prepared.scenario
    ctrl = make_controller(cfg, prepared.controller_model, "vic")

    def run(*faults):
        return simulate(replace(sc, faults=faults), ctrl, seed=0)

    return cfg, run


def _at_touchdown(**kw):
    return FAULT.validate_python({"start": 1.5, "trigger": "touchdown", **kw})


def test_a_non_finite_reading_gives_zero_torque_on_its_tick(loop):
    _, run = loop
    log = run(_at_touchdown(kind="non_finite", duration=0.02))
    i0 = round(log.meta["injected"][0]["onset_s"] / log.dt)
    assert log.meta["trips"][0]["cause"] == "non_finite"
    assert log.meta["trips"][0]["t"] == pytest.approx(i0 * log.dt)
    assert np.all(log["tau_cmd"][i0] == 0.0) and np.any(log["tau_cmd"][i0 - 1] != 0.0)
    assert log["safe_stop"][i0]
    from srlvic.experiment.metrics import summarize

    summary = summarize(log)  # the trips reach summary.json, as JSON
    assert summary["supervisor"]["trips"][0]["cause"] == "non_finite"
    assert summary["injected"][0]["kind"] == "non_finite"
    json.dumps(summary["supervisor"], allow_nan=False)


@pytest.mark.parametrize("joint", ["hip", "knee"])
def test_a_silent_motor_stops_safe_within_two_ticks_of_the_watchdog_deadline(loop, joint):
    cfg, run = loop
    log = run(_at_touchdown(kind="motor_silent", duration=0.2, joint=joint))
    i0 = round(log.meta["injected"][0]["onset_s"] / log.dt)
    timeout = cfg.runtime.supervisor.actuator_timeout
    deadline = (i0 - 1) + round(timeout / log.dt)  # the last reply came on tick i0 − 1
    stop = int(np.flatnonzero(log["safe_stop"])[0])
    assert deadline <= stop <= deadline + 2
    trip = log.meta["trips"][0]
    assert (trip["cause"], trip["channel"]) == ("watchdog", joint)
    other = 1 - ("hip", "knee").index(joint)
    assert log["tau_cmd"][stop, other] == 0.0  # the joint the host still reaches: zero torque
    assert np.all(np.isfinite(log["q"])) and log.meta["supervisor"]["rearms"] >= 1


def test_a_wrong_phase_before_touchdown_does_not_take_the_hip_to_high(loop):
    cfg, run = loop
    clean = run()
    td = rel.first_touchdown(clean, 1.5)
    f = FAULT.validate_python(
        {"kind": "phase_wrong", "phase": "ST", "start": td - 0.1, "duration": 0.1}
    )
    log = run(f)
    k = round(td / log.dt)
    lo, hi = cfg.controller.low.K, cfg.controller.high.K
    assert clean["K"][k] == pytest.approx(lo, abs=0.5)
    assert lo < log["K"][k] < lo + 0.25 * (hi - lo)  # moved, by the sigmoid, far from HI
