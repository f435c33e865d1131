"""The real-time loop's logic (no timing asserted): deadlines on a fixed grid, the stop fade,
the statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srlvic.runtime.clock import perf_counter, sleep_until
from srlvic.runtime.loop import RealtimeLoop
from srlvic.runtime.params import LoopParams

DT = 1e-3


def test_tick_times_are_the_absolute_grid_whatever_each_tick_takes():
    loop = RealtimeLoop(DT, 120, LoopParams(scheduler="other", spin=0.0))
    seen: list[tuple[int, float]] = []

    def tick(i: int, t: float, g: float) -> None:
        seen.append((i, t))
        sleep_until(perf_counter() + (0.6 if i % 3 else 0.1) * DT)  # uneven work

    stats = loop.prepare() or loop.run(tick, perf_counter() + 0.01, realtime=False)
    idx = [i for i, _ in seen]
    assert idx == list(range(idx[0], 120)) or stats.skipped > 0
    for i, t in seen:
        assert t == i * DT  # the deadline of tick i is t0 + i·dt, never "previous + dt"
    assert stats.ticks == len(seen)
    assert np.all(stats.lateness[: stats.ticks] >= 0.0)


def test_a_stop_request_fades_the_torque_gain_to_zero_then_ends():
    params = LoopParams(scheduler="other", spin=0.0, fade_time=0.010)
    loop = RealtimeLoop(DT, 1000, params)
    gains: list[tuple[float, float]] = []

    def tick(i: int, t: float, g: float) -> None:
        gains.append((t, g))
        if i >= 20 and loop.stop.count == 0:  # once, also when tick 20 itself was skipped
            loop.stop.request("test")

    stats = loop.prepare() or loop.run(tick, perf_counter() + 0.01, realtime=False)
    assert stats.stop_reason == "test"
    if stats.skipped:
        pytest.skip("the loop skipped ticks on this loaded machine; the fade is checked by index")
    # the fade starts on the tick after the request (tick 21) and reaches 0 at tick 31
    for i, (t, g) in enumerate(gains):
        expected = 1.0 if i <= 21 else max(0.0, 1.0 - (t - 0.021) / 0.010)
        assert g == pytest.approx(expected, abs=1e-9), i
    assert len(gains) == 32 and gains[-1][1] == 0.0
    assert stats.ticks == 32


def test_a_second_request_stops_at_once():
    loop = RealtimeLoop(DT, 1000, LoopParams(scheduler="other", spin=0.0, fade_time=1.0))
    gains = []

    def tick(i: int, t: float, g: float) -> None:
        gains.append(g)
        if i in (5, 6):
            loop.stop.request("test")

    loop.prepare() or loop.run(tick, perf_counter() + 0.01, realtime=False)
    assert gains[-1] == 0.0 and len(gains) <= 9


def test_summary_shape_and_rate_definition():
    loop = RealtimeLoop(DT, 50, LoopParams(scheduler="other"))
    loop.prepare()
    st = loop.run(lambda i, t, g: None, perf_counter() + 0.01, realtime=False)
    s = st.summary()
    assert set(s) == {"rate_hz", "lateness_us", "overruns"}
    assert set(s["lateness_us"]) == {"p50", "p99", "max"}
    assert s["rate_hz"] == pytest.approx((st.ticks - 1) / st.span)
    assert math.isfinite(s["lateness_us"]["p99"])


def test_bad_loop_arguments():
    with pytest.raises(ValueError, match="dt"):
        RealtimeLoop(0.0, 10)
    with pytest.raises(ValueError, match="n_max"):
        RealtimeLoop(DT, 0)
    with pytest.raises(ValueError, match="spin"):
        LoopParams(spin=-1.0)
