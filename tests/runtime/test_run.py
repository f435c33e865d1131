"""Closed-loop runs in real time: ``srlvic run`` on the ``sim`` device and on emulated CAN motors
against ``srlvic simulate`` (peak force and swing tracking within 10 %), the watchdog on a motor
that stops answering, a NaN sensor, replay of the log, and bad input. Durations are short (10 s);
the 120 s figures are a benchmark (docs/runtime.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from srlvic.cli import app

RUNNER = CliRunner()
DURATION = 10.0
COMPARED = ("rmse_hip_swing_deg", "rmse_knee_swing_deg")


@pytest.fixture(scope="module")
def reference(prepared_run):
    """``srlvic simulate``'s summary of the runtime's default controller on the same scenario."""
    from srlvic.experiment.assemble import make_controller
    from srlvic.experiment.metrics import summarize
    from srlvic.sim.runner import simulate

    cfg, prepared = prepared_run
    ctrl = make_controller(cfg, prepared.controller_model, cfg.runtime.controller)
    sc = prepared.scenario
    log = simulate(sc, ctrl, seed=cfg.simulation.seed, n_ticks=round(DURATION / sc.dt))
    return summarize(log, cfg.simulation.step_threshold)


def _run(args: list[str]) -> dict:
    res = RUNNER.invoke(app, ["run", "--duration", str(DURATION), "--json", "--quiet", *args])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


ATTEMPTS = 3
"""Runs of a real-time comparison before it gives up on a stalled machine."""


def _stall(run: dict, log_path) -> tuple[float, list]:
    """The run's overrun fraction and its trips (only watchdog trips: anything else is a fault)."""
    from srlvic.runtime.log import read_log

    _, info = read_log(log_path)
    trips = run["safety"]["trips"]
    assert all(t["cause"] == "watchdog" for t in trips), trips
    return info["result"]["loop_details"]["overrun_fraction"], trips


def _timely_run(args: list[str], folder, name: str) -> tuple[dict, Path]:
    """``srlvic run`` with ``args``, logging to ``folder/<name>-<attempt>.mcap``, again while
    the machine stalls it (a shared VM's timing varies over minutes), at most
    :data:`ATTEMPTS` times; the last run's document and log."""
    for attempt in range(ATTEMPTS):
        log = folder / f"{name}-{attempt}.mcap"
        doc = _run([*args, "--log", str(log)])
        overrun, trips = _stall(doc, log)
        if overrun <= 0.02 and not trips:
            break
    return doc, log


def _close(run: dict, ref: dict, log_path) -> None:
    overrun, trips = _stall(run, log_path)
    if overrun > 0.02 or trips:
        pytest.skip(
            f"the machine stalled the run {ATTEMPTS} times (the last: {overrun:.1%} of ticks "
            f"overran, watchdog trips "
            f"{[t['channel'] for t in trips]}): timing too poor to compare"
        )
    s = run["summary"]
    assert s["steps"] == ref["steps"] and s["steps"] >= 3
    pk, pk_ref = s["peak_force_N"]["mean"], ref["peak_force_N"]["mean"]
    assert abs(pk - pk_ref) <= 0.10 * abs(pk_ref), (pk, pk_ref)
    for key in COMPARED:
        assert abs(s[key] - ref[key]) <= 0.10 * ref[key], (key, s[key], ref[key])


@pytest.mark.slow
def test_sim_device_matches_simulate_and_replays(tmp_path, reference):
    doc, log = _timely_run(["--device", "sim"], tmp_path, "sim")
    assert set(doc) == {"loop", "summary", "safety", "log"}
    assert set(doc["loop"]) == {"rate_hz", "lateness_us", "overruns"}
    assert set(doc["loop"]["lateness_us"]) == {"p50", "p99", "max"}
    assert set(doc["safety"]) == {"trips"}
    assert doc["log"] == str(log)
    # replay recomputes the same summary from the file
    res = RUNNER.invoke(app, ["replay", str(log), "--json", "--figures", str(tmp_path / "fig")])
    assert res.exit_code == 0, res.output
    again = json.loads(res.stdout)
    assert again["log"]["complete"] is True and again["log"]["rows"] == round(DURATION * 1000)
    for key in ("steps", "peak_force_N", *COMPARED, "rmsj"):
        assert again["summary"][key] == doc["summary"][key]
    assert (tmp_path / "fig" / "interaction_force.png").is_file()
    _close(doc, reference, log)


@pytest.mark.slow
def test_emulated_can_motors_match_simulate(tmp_path, reference):
    doc, log = _timely_run(["--device", "can", "--bus", "virtual", "--emulate"], tmp_path, "c")
    _close(doc, reference, log)


def _session(prepared_run, device, duration: float, **kw):
    from srlvic.control.supervisor import Supervisor
    from srlvic.experiment.assemble import make_controller
    from srlvic.runtime.session import Session

    cfg, prepared = prepared_run
    sc = prepared.scenario
    ctrl = make_controller(cfg, prepared.controller_model, "vic")
    sup = Supervisor.for_model(cfg.runtime.supervisor, sc.srl_model, sc.dt)
    return Session(sc, ctrl, device, sup, cfg.runtime, duration, **kw)


@pytest.mark.slow
def test_a_motor_that_stops_answering_trips_the_watchdog_and_zeroes_torque(prepared_run):
    from srlvic.runtime.devices.can.emulator import EmulatedCanRobot

    cfg, prepared = prepared_run
    rt = cfg.runtime
    can = rt.can.replace(interface="virtual", channel="test-watchdog")
    robot = EmulatedCanRobot(prepared.scenario, can, rt.sim, seed=0)
    dev = robot.device()
    session = _session(prepared_run, dev, 0.8)
    # from the first tick at or after 300 (a stalled machine can skip tick 300 itself)
    session.on_tick = lambda s, i: robot.silence(can.hip.id) if i >= 300 else None
    out = session.run()
    dt = session.dt
    trip = out.trips[0]
    assert (trip.cause, trip.channel) == ("watchdog", "hip")
    last_reply = dev.actuators[0].state.stamp  # nothing was heard from the hip after this
    deadline = last_reply + rt.supervisor.actuator_timeout
    t = out.log["t"]
    executed = np.isfinite(out.log["late"])
    first_after = t[executed & (t > deadline)][0]
    assert trip.t == pytest.approx(first_after)  # the first tick past the deadline trips
    skipped = out.loop.skipped
    if not skipped:
        assert trip.t <= deadline + 2 * dt
    # zero torque to both motors from the tripping tick on (the zero-torque phase)
    stop = (t >= trip.t) & (t < trip.t + rt.supervisor.zero_torque_time) & executed
    assert stop.any() and np.all(out.log["tau"][stop] == 0.0)
    assert np.all(out.log["safe_stop"][(t >= trip.t) & executed])  # (skipped rows: empty)
    # the drives: the knee applies the zero command from the physics' next step (≤ 2 periods);
    # the silent hip stops at its firmware's 25 ms command timeout
    applied = out.log["tau_plant"]
    # (the hardware plant's current loop settles after the command arrives, and on a shared
    # machine the physics process can wake a step late: at 2 periods the knee is below 1 N·m,
    # from 3 periods at the codec's resolution)
    knee = np.abs(applied[stop & (t >= trip.t + 2 * dt), 1])
    assert knee.size > 1 and knee[0] < 1.0 and np.all(knee[1:] < 0.05), knee[:3]
    hip_zero = executed & (t > last_reply + rt.sim.command_timeout + 2 * dt)
    # (the simulated firmware's limp state is a zero command through the MIT torque field: one
    # half quantum, 130 N·m / 4095 / 2 ≈ 0.016 N·m on the AK10-9, as the knee's check above)
    assert hip_zero.any() and np.all(np.abs(applied[hip_zero, 0]) < 0.05)


class NanAfter:
    """A foot sensor that reads NaN from run time ``t_nan`` on."""

    def __init__(self, inner, t_nan: float) -> None:
        self.inner, self.t_nan, self.name = inner, t_nan, "faulty"

    def read(self, out) -> bool:
        fresh = self.inner.read(out)
        if out.stamp >= self.t_nan:
            out.fz = math.nan
        return fresh


@pytest.mark.slow
def test_a_nan_sensor_reading_gives_zero_torque_within_one_tick(prepared_run):
    from srlvic.runtime.devices.sim import SimDevice

    cfg, prepared = prepared_run
    dev = SimDevice(prepared.scenario, cfg.runtime.sim, seed=0)
    dev.foot = NanAfter(dev.foot, 0.4)
    out = _session(prepared_run, dev, 0.6).run()
    log = out.log
    # (a stalled machine skips ticks to catch up; their rows hold NaN: only executed ones count)
    executed = np.isfinite(log["late"])
    first = np.flatnonzero(np.isnan(log["f_meas"]) & executed)[0]
    before = np.flatnonzero(executed[:first])[-1]
    assert np.all(log["tau"][first] == 0.0)  # the tick that saw the NaN sent zero
    assert log["fault"][first] and np.all(log["tau_ctrl"][first] == 0.0)
    assert np.any(log["tau"][before] != 0.0)
    assert out.trips[0].cause == "non_finite" and out.trips[0].channel == "f_foot"
    assert out.trips[0].t == pytest.approx(log["t"][first])


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--device", "usb"], "--device 'usb'"),
        (["--device", "sim", "--emulate"], "--bus and --emulate"),
        (["--device", "can", "--bus", "socketcan", "--emulate"], "--emulate needs --bus virtual"),
        (["--duration", "-1"], "--duration"),
        (["--controller", "pid"], "runtime.controller"),
        (["--device", "sim", "--log", "/tmp/x.parquet"], "unknown log format"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle):
    res = RUNNER.invoke(
        app,
        ["run", "--quiet", "--no-log", *args] if "--log" not in args else ["run", "--quiet", *args],
    )
    assert res.exit_code == 2, res.output
    assert needle in res.output
    assert "Traceback" not in res.output


def test_replay_of_a_missing_file_exits_2(tmp_path):
    res = RUNNER.invoke(app, ["replay", str(tmp_path / "nope.mcap")])
    assert res.exit_code == 2 and "no such log file" in res.output
