"""The compiled closed loop (srlvic.sim.compiled) against the Python loop, the reference.

Every logged quantity of every tick agrees to 1e-9 over 2 s of walking with ground contact, for
each controller and phase source, on the ideal plant and on the default hardware profile, with the
sensors' noise off; with noise, delay and dropout the compiled sensors draw the same random
streams, so the runs agree too; on the shared recordings the metrics agree within 1 %. The batch
(many runs in one parallel call) gives each run's log as a single run does. A configuration the
compiled loop does not cover runs in Python and says why.
"""

from __future__ import annotations

import dataclasses
import gc

import numpy as np
import pytest

from srlvic.control.phase import ConstantPhase
from srlvic.control.types import Measurement, Phase, Reference
from srlvic.experiment.assemble import make_controller, prepare, run_controllers
from srlvic.experiment.config import load_config
from srlvic.experiment.metrics import summarize
from srlvic.gait.shared import PAPER_WALKS, gait_settings
from srlvic.sim import compiled
from srlvic.sim.runner import RunLog, simulate, simulate_many

TICKS = 2000  # 2 s at 1 kHz
QUIET = {
    "encoder_bits": 0,
    "joint_rate_noise": 0.0,
    "force_noise": 0.0,
    "imu_velocity_noise": 0.0,
    "imu_rate_noise": 0.0,
    "imu_acceleration_noise": 0.0,
    "imu_angular_acceleration_noise": 0.0,
}
CONTROLLERS = (("iic_low", "rule"), ("iic_high", "rule"), ("vic", "rule"), ("vic", "network"))

_prepared: dict[tuple[str, bool], object] = {}


def prepared(profile: str, noise: bool):
    key = (profile, noise)
    if key not in _prepared:
        over: dict = {"simulation": {"duration": 3.0}, "hardware": {"profile": profile}}
        if not noise:
            over["sensors"] = QUIET
        _prepared[key] = prepare(load_config(overrides=over))
    return _prepared[key]


def controller(p, kind: str, source: str, **changes):
    cfg = p.config
    cfg = cfg.replace(controller=cfg.controller.replace(phase_source=source, **changes))
    return make_controller(cfg, p.controller_model, kind)


def assert_same(a: RunLog, b: RunLog, tol: float = 1e-9) -> None:
    assert a.n == b.n
    assert set(a.data) == set(b.data)
    for name in a.data:
        x, y = a[name], b[name]
        assert x.dtype == y.dtype, name
        if x.dtype.kind == "f":
            assert np.all(np.isfinite(x) == np.isfinite(y)), name
            ok = np.isfinite(x)
            err = float(np.max(np.abs(x[ok] - y[ok]), initial=0.0))
            assert err <= tol * max(1.0, float(np.max(np.abs(x[ok]), initial=0.0))), (name, err)
        else:
            assert np.array_equal(x, y), name
    for key in ("rejections", "faults", "seed"):
        assert a.meta[key] == b.meta[key], key


@pytest.mark.parametrize("profile", ["ideal", "cubemars"])
@pytest.mark.parametrize(("kind", "source"), CONTROLLERS)
def test_compiled_equals_python_noise_off(profile, kind, source):
    p = prepared(profile, noise=False)
    c = controller(p, kind, source)
    ref = simulate(p.scenario, c, n_ticks=TICKS, loop="python")
    got = simulate(p.scenario, c, n_ticks=TICKS, loop="compiled")
    assert ref.meta["loop"] == "python" and got.meta["loop"] == "compiled"
    assert_same(ref, got)
    # contact-rich walking: the foot lands and pushes, and VIC changes its impedance with it
    assert 0.2 < float(np.mean(ref["contact"])) < 0.8
    assert float(np.max(ref["grf"][:, 2])) > 50.0
    if kind == "vic":
        assert set(np.unique(ref["phase"])) == {0, 1, 2}
        assert float(np.ptp(ref["K"])) > 100.0


@pytest.mark.parametrize(
    "changes",
    [
        {"guard": {"mode": "skip"}},
        {"guard": {"mode": "off"}},
        {"knee_feedforward": "gravity"},
        {"knee_feedforward": "none", "torso_feedback": False},
    ],
    ids=["skip", "off", "gravity", "no-torso"],
)
def test_compiled_equals_python_variants(changes):
    p = prepared("ideal", noise=False)
    params = p.config.controller
    upd = {k: (params.guard.replace(**v) if k == "guard" else v) for k, v in changes.items()}
    c = controller(p, "vic", "rule", **upd)
    assert_same(
        simulate(p.scenario, c, n_ticks=TICKS, loop="python"),
        simulate(p.scenario, c, n_ticks=TICKS, loop="compiled"),
    )


@pytest.mark.parametrize("profile", ["ideal", "cubemars"])
def test_compiled_equals_python_with_a_100_hz_classifier(profile):
    p = prepared(profile, noise=False)
    c = controller(p, "vic", "network", network_period=0.01)
    ref = simulate(p.scenario, c, n_ticks=TICKS, loop="python")
    assert_same(ref, simulate(p.scenario, c, n_ticks=TICKS, loop="compiled"))
    # the label changes only on the classifier's ticks (every 10th from the start)
    changed = np.flatnonzero(np.diff(ref["phase"])) + 1
    assert changed.size > 0 and np.all(changed % 10 == 0)


@pytest.mark.parametrize("profile", ["ideal", "cubemars"])
def test_same_random_streams_with_noise_delay_and_dropout(profile):
    p = prepared(profile, noise=True)
    sc = dataclasses.replace(
        p.scenario, sensors=p.scenario.sensors.replace(delay_ticks=2, dropout=0.01)
    )
    c = controller(p, "vic", "network")
    ref = simulate(sc, c, seed=7, n_ticks=TICKS, loop="python")
    got = simulate(sc, c, seed=7, n_ticks=TICKS, loop="compiled")
    assert ref.meta["faults"] > 0  # dropouts happened (NaN readings: zero torque)
    assert_same(ref, got)


def test_draws_follow_the_sensors_order():
    """Per tick: 15 standard normals, then one uniform (srlvic.sim.sensors.Sensors)."""
    rng = np.random.default_rng(3)
    n = 50
    expect_n = np.empty((n, compiled.N_NOISE))
    expect_u = np.empty(n)
    for i in range(n):
        rng.standard_normal(out=expect_n[i])
        expect_u[i] = rng.random()
    noise, unif = np.zeros((n, compiled.N_NOISE)), np.zeros(n)
    compiled.draw(np.random.default_rng(3), noise, unif, n, True, True)
    assert np.array_equal(noise, expect_n) and np.array_equal(unif, expect_u)


def test_progress_is_called_as_by_the_python_loop():
    p = prepared("ideal", noise=False)
    c = controller(p, "iic_high", "rule")
    calls: dict[str, list[int]] = {"python": [], "compiled": []}
    for loop, seen in calls.items():
        simulate(p.scenario, c, n_ticks=2500, progress=seen.append, progress_every=1000, loop=loop)
    assert calls["python"] == calls["compiled"] == [1000, 2000]


def test_batch_equals_single_runs():
    ideal, hw = prepared("ideal", noise=True), prepared("cubemars", noise=True)
    runs = [
        (ideal.scenario, controller(ideal, "vic", "network"), 1),
        (hw.scenario, controller(hw, "vic", "rule"), 2),
        (ideal.scenario, controller(ideal, "iic_low", "rule"), 3),
    ]
    ticks = [TICKS, 1500, 700]
    batch = simulate_many(runs, ticks, loop="compiled", threads=2)
    for (sc, c, seed), n, got in zip(runs, ticks, batch, strict=True):
        assert got.meta["loop"] == "compiled-batch"
        assert_same(simulate(sc, c, seed=seed, n_ticks=n, loop="compiled"), got, tol=0.0)


def test_finished_runs_leave_no_reference_cycle():
    # a run and its batch refer to each other; left linked, a finished run's arrays (the
    # batch's copies of the torso trajectory among them) wait for Python's cyclic collector
    p = prepared("ideal", noise=True)
    c = controller(p, "vic", "network")
    gc.collect()
    gc.disable()
    try:
        single = simulate(p.scenario, c, n_ticks=300, loop="compiled")
        many = simulate_many([(p.scenario, c, 1), (p.scenario, c, 2)], [300, 200], loop="compiled")
        assert single.n == 300 and [m.n for m in many] == [300, 200]
        del single, many
        gc.set_debug(gc.DEBUG_SAVEALL)
        gc.collect()
        left = [
            type(o).__name__ for o in gc.garbage if isinstance(o, compiled.Batch | compiled.Packed)
        ]
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        gc.enable()
    assert left == []


def test_a_released_run_goes_on_where_it_was():
    p = prepared("ideal", noise=True)
    c = controller(p, "vic", "network")
    whole = compiled.run(compiled.pack(p.scenario, c, 4, 900))
    part = compiled.pack(p.scenario, c, 4, 900)
    compiled.advance(part, 350)
    batch = part.batch
    batch.release()
    assert part.batch is None
    with pytest.raises(RuntimeError, match="released"):
        batch.advance(10)
    compiled.run(part)
    assert part.done == 900
    assert np.array_equal(part.L, whole.L)


@pytest.mark.parametrize(
    ("runs", "threads", "wall"), [(3, 2, 15), (4, 2, 20), (2, 2, 10), (5, 2, 25)]
)
def test_the_runs_are_turned_so_that_no_thread_waits(runs, threads, wall):
    # runs of 10 chunks each on `threads` threads; a call lasts as many chunks as its busiest
    # thread steps: the least wall is ceil(10 · runs / threads) chunks, every thread busy
    done, n = np.zeros(runs, dtype=np.int64), np.full(runs, 10, dtype=np.int64)
    spent = 0
    while np.any(done < n):
        pick = compiled.turn(done, n, threads)
        active = np.flatnonzero(done < n) if pick is None else pick
        assert len(active) % threads == 0 or len(active) <= threads
        done[active] += 1
        spent += -(-len(active) // threads)
    assert spent == wall


class _Recorder:
    """A phase source that exists only in Python."""

    def reset(self) -> None:
        pass

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Phase:
        return Phase.SW


def test_what_is_not_covered_runs_in_python_and_says_why():
    p = prepared("ideal", noise=False)
    cfg = p.config.replace(controller=p.config.controller.replace(phase_source="rule"))
    from srlvic.control.hybrid import HybridController

    c = HybridController(
        p.controller_model, cfg.controller, "vic", _Recorder(), cfg.plant.dt_control
    )
    log = simulate(p.scenario, c, n_ticks=50)
    assert log.meta["loop"] == "python"
    assert "_Recorder" in log.meta["loop_reason"]
    with pytest.raises(compiled.NotCompiled, match="_Recorder runs in Python only"):
        simulate(p.scenario, c, n_ticks=50, loop="compiled")
    on_pin = HybridController(p.controller_model, cfg.controller, "vic", None, 1e-3, "pinocchio")
    assert "closed-form" in simulate(p.scenario, on_pin, n_ticks=20).meta["loop_reason"]
    # a constant phase is covered
    const = HybridController(p.controller_model, cfg.controller, "vic", ConstantPhase(Phase.ST))
    assert_same(
        simulate(p.scenario, const, n_ticks=500, loop="python"),
        simulate(p.scenario, const, n_ticks=500),
    )


def test_metrics_within_one_percent_on_the_shared_recordings(shared):
    for name in ("WBDS01 0.49 m/s", "GaitPrint young"):
        over = {
            "simulation": {"duration": 10.0, "controllers": ["iic_high", "vic"]},
            "gait": gait_settings(PAPER_WALKS[name], shared),
        }
        cfg = load_config(None, over)
        p = prepare(cfg)
        ref = run_controllers(cfg, p, loop="python")
        got = run_controllers(cfg, p)
        for kind in ref.summaries:
            assert got.logs[kind].meta["loop"].startswith("compiled")
            a, b = ref.summaries[kind], got.summaries[kind]
            assert a["steps"] >= 3
            for key in ("peak_force_N", "rmsj", "impact_N_per_s"):
                assert b[key]["mean"] == pytest.approx(a[key]["mean"], rel=0.01), (name, key)
            for key in ("rmse_hip_deg", "rmse_knee_deg"):
                assert b[key] == pytest.approx(a[key], rel=0.01), (name, key)
            fa, fb = _numbers(summarize(ref.logs[kind])), _numbers(summarize(got.logs[kind]))
            assert fa.keys() == fb.keys()
            for key, value in fa.items():
                assert fb[key] == pytest.approx(value, rel=0.01, abs=1e-9, nan_ok=True), key


def _numbers(d: dict, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_numbers(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = float(v)
    return out


def test_supervised_or_faulted_runs_take_the_safe_loop_and_say_why():
    from srlvic.control.supervisor import SupervisorParams
    from srlvic.sim.faults import ForceLoss

    p = prepared("ideal", noise=False)
    c = controller(p, "vic", "rule")
    for sc, word in (
        (dataclasses.replace(p.scenario, supervisor=SupervisorParams()), "supervisor"),
        (
            dataclasses.replace(
                p.scenario, faults=(ForceLoss(kind="force_loss", start=0.1, duration=0.05),)
            ),
            "faults",
        ),
    ):
        assert word in (compiled.why_not(sc, c) or "")
        log = simulate(sc, c, n_ticks=200)
        assert log.meta["loop"] == "python" and word in log.meta["loop_reason"]
        with pytest.raises(compiled.NotCompiled, match=word):
            simulate(sc, c, n_ticks=200, loop="compiled")
        with pytest.raises(compiled.NotCompiled, match=word):
            compiled.pack(sc, c, 0, 200)
