"""The compiled tick of the network phase source against the NumPy reference path."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numba
import numpy as np
import pytest

from srlvic.control.types import Measurement, Phase, Reference
from srlvic.experiment.training.dataset import Dataset
from srlvic.learn import _kernels
from srlvic.learn.features import SIGNALS, FeatureLayout
from srlvic.learn.network import (
    ModelFile,
    NetworkPhaseSource,
    default_model_path,
    dwell_filter,
    load_model,
)

from .conftest import random_model

ATOL = 1e-9


def _pair(model: ModelFile) -> tuple[NetworkPhaseSource, NetworkPhaseSource]:
    return NetworkPhaseSource(model, backend="numba"), NetworkPhaseSource(model, backend="numpy")


def _random_stream(n: int, seed: int) -> np.ndarray:
    """Rows ``f, q_d(2), v_d(2), q_s(2), v_s(2)``: gait-like force pulses (touchdowns of random
    height and length, noise, offset, stretches of pure noise) and random joint signals."""
    rng = np.random.default_rng(seed)
    f = np.empty(n)
    i = 0
    while i < n:
        swing = int(rng.integers(1, 400))
        stance = int(rng.integers(1, 700))
        peak = rng.uniform(10, 900)
        f[i : i + swing] = 0.0
        k = min(stance, max(0, n - i - swing))
        f[i + swing : i + swing + k] = peak * np.sin(np.pi * (np.arange(k) + 0.5) / stance)
        i += swing + stance
    f += rng.normal(0, rng.uniform(0.5, 20), n) + rng.uniform(-3, 3)
    joints = rng.normal(0, 1, (n, 8)) * np.array([0.1, 0.1, 2, 2, 0.5, 0.5, 3, 3])
    return np.column_stack([f, joints])


def _run_both(
    model: ModelFile, rows: np.ndarray, reset_at: tuple[int, ...] = ()
) -> tuple[list[int], list[int]]:
    """Feed both backends tick by tick; features bit-identical, logits within ATOL, same phase
    at every tick; returns the labels of each."""
    fast, ref_src = _pair(model)
    meas, ref = Measurement(), Reference()
    out_fast, out_ref = [], []
    for i, row in enumerate(rows.tolist()):
        if i in reset_at:
            fast.reset()
            ref_src.reset()
            assert fast.phase == ref_src.phase == Phase.SW
        meas.f_foot = row[0]
        ref.q_d[:] = row[1:3]
        ref.v_d[:] = row[3:5]
        meas.q_s[:] = row[5:7]
        meas.v_s[:] = row[7:9]
        a = fast.update(meas, ref, 1e-3)
        b = ref_src.update(meas, ref, 1e-3)
        np.testing.assert_array_equal(fast.x, ref_src.x, err_msg=f"tick {i}")
        np.testing.assert_allclose(
            fast.logits, ref_src.logits, rtol=0, atol=ATOL, equal_nan=True, err_msg=f"tick {i}"
        )
        assert a is b, f"tick {i}: {a!r} != {b!r}"
        out_fast.append(int(a))
        out_ref.append(int(b))
    return out_fast, out_ref


LAYOUTS = {
    "default": None,  # FeatureLayout.for_rule (the layout fixture)
    "rate_beyond_lags": FeatureLayout(lags=(1, 2, 3), rate_ticks=7),  # ring set by rate_ticks
    "one_lag": FeatureLayout(lags=(1,), rate_ticks=1),  # a 2-tick ring: wraps every other tick
}


@pytest.mark.parametrize("layout_name", list(LAYOUTS))
@pytest.mark.parametrize(
    ("hidden", "activation", "min_dwell"),
    [
        ((32, 32), "relu", 0),
        ((32, 32), "relu", 2),
        ((16,), "tanh", 0),
        ((8, 8, 8), "tanh", 3),
        ((), "relu", 1),
    ],
)
def test_compiled_equals_numpy_on_long_streams(
    layout: FeatureLayout,
    layout_name: str,
    hidden: tuple[int, ...],
    activation: str,
    min_dwell: int,
) -> None:
    lay = LAYOUTS[layout_name] or layout
    model = random_model(lay, seed=11, hidden=hidden)
    model.activation = activation
    model.min_dwell = min_dwell
    n = 6000  # ≈ 60 passes of the default 101-tick ring
    rows = _random_stream(n, seed=len(hidden) + min_dwell)
    fast, ref = _run_both(model, rows, reset_at=(2500, 2501, 4999))
    assert fast == ref
    assert len(set(fast)) >= 2  # the stream exercises more than one class


def test_features_survive_wraparound_and_reset(layout: FeatureLayout) -> None:
    """The compiled ring buffer after many wraps and after a reset: lags read the right ticks,
    0 N before the history (checked against the pushed values directly, not only the NumPy path)."""
    src = NetworkPhaseSource(random_model(layout), backend="numba")
    meas, ref = Measurement(), Reference()
    n_ring = layout.history
    f = np.arange(1.0, 3 * n_ring + 8)
    for start in (0, 1):  # a fresh source, then the same source after reset
        src.reset()
        for i, fi in enumerate(f.tolist()):
            meas.f_foot = fi
            src.update(meas, ref, 1e-3)
            x = src.x
            assert x[0] == fi
            past = f[i - layout.rate_ticks] if i >= layout.rate_ticks else 0.0
            assert x[1] == (fi - past) * (1.0 / (layout.rate_ticks * layout.dt))
            for j, lag in enumerate(layout.lags):
                assert x[6 + j] == (f[i - lag] if i >= lag else 0.0), (start, i, lag)


def test_min_dwell_compiled_equals_dwell_filter(layout: FeatureLayout) -> None:
    m = random_model(layout, seed=5)
    raw = NetworkPhaseSource(m, backend="numba")
    dwelled = NetworkPhaseSource(dataclasses.replace(m, min_dwell=3), backend="numba")
    meas, ref = Measurement(), Reference()
    rows = _random_stream(4000, seed=8)
    a, b = [], []
    for row in rows.tolist():
        meas.f_foot = row[0]
        ref.q_d[:] = row[1:3]
        a.append(int(raw.update(meas, ref, 1e-3)))
        b.append(int(dwelled.update(meas, ref, 1e-3)))
    assert a != b  # the filter acted
    assert b == dwell_filter(np.array(a), 3).tolist()


@pytest.mark.parametrize(
    ("bias", "label"),
    [((0.5, 0.5, 0.5), 0), ((0.0, 1.0, 1.0), 1), ((1.0, 0.0, 1.0), 0), ((0.0, 0.0, 1.0), 2)],
)
def test_ties_break_the_same_way(layout: FeatureLayout, bias: tuple, label: int) -> None:
    m = random_model(layout, seed=2)
    W, _ = m.weights[-1]
    m.weights[-1] = (np.zeros_like(W), np.array(bias))
    for src in _pair(m):
        meas, ref = Measurement(), Reference()
        meas.f_foot = 50.0
        assert int(src.update(meas, ref, 1e-3)) == label


def test_non_finite_inputs_give_the_same_labels(layout: FeatureLayout) -> None:
    rows = _random_stream(600, seed=4)
    rows[100, 0] = np.nan
    rows[300, 0] = np.inf
    rows[301, 0] = -np.inf
    rows[450, 3] = np.nan
    with np.errstate(invalid="ignore"):
        fast, ref = _run_both(random_model(layout, seed=9), rows)
    assert fast == ref


def _realistic_rows(ds: Dataset) -> np.ndarray:
    blocks = []
    for run in ds.runs:
        sig = ds.signals(run)
        cols = [np.asarray(sig[k], dtype=np.float64) for k in SIGNALS]
        z = np.zeros_like(cols[0])
        # q_d = e, v_d = ė, q_s = v_s = 0 (as srlvic.experiment.training.evaluate.latency_benchmark)
        blocks.append(np.column_stack([cols[0], cols[1], cols[3], cols[2], cols[4], z, z, z, z]))
    return np.concatenate(blocks)


def test_compiled_equals_numpy_on_recorded_runs(
    tiny_dataset: Dataset, layout: FeatureLayout
) -> None:
    """Closed-loop measurements (noise, offsets, touchdowns) of the tiny data set, run after run
    without a reset between them, with the shipped model when there is one."""
    rows = _realistic_rows(tiny_dataset)
    path = default_model_path()
    model = load_model(path) if path.exists() else random_model(layout, seed=1)
    for md in (0, 2):
        fast, ref = _run_both(dataclasses.replace(model, min_dwell=md), rows)
        assert fast == ref
        assert set(fast) == {0, 1, 2} or not path.exists()


def test_unknown_backend_is_refused(model_file: Path) -> None:
    with pytest.raises(ValueError, match="backend"):
        NetworkPhaseSource.load(model_file, backend="torch")
    assert NetworkPhaseSource.load(model_file).backend == "numba"
    assert NetworkPhaseSource.load(model_file, backend="numpy").backend == "numpy"


@numba.njit(cache=False)  # type: ignore[misc]
def _drive(buf, meta, q_d, v_d, q_s, v_s, f):  # type: ignore[no-untyped-def]
    s = 0
    for i in range(f.shape[0]):
        s += _kernels.network_tick(buf, meta, q_d, v_d, q_s, v_s, f[i])
    return s


def test_kernel_does_not_allocate(model_file: Path) -> None:
    """No NRT allocation inside the kernel (tracemalloc, in test_network.py, does not see numba's
    allocator): a
    compiled loop of 2 or 5000 ticks allocates the same (only the arguments' wrappers)."""
    from numba.core.runtime import _nrt_python, rtsys

    src = NetworkPhaseSource.load(model_file)
    buf, meta = src._buf, src._meta
    z = np.zeros(2)
    f_short = np.abs(np.random.default_rng(0).normal(0, 100, 2))
    f_long = np.abs(np.random.default_rng(0).normal(0, 100, 5000))
    _drive(buf, meta, z, z, z, z, f_short)  # compile
    was_on = _nrt_python.memsys_stats_enabled()
    _nrt_python.memsys_enable_stats()
    try:
        counts = []
        for f in (f_short, f_long):
            a = rtsys.get_allocation_stats()
            _drive(buf, meta, z, z, z, z, f)
            b = rtsys.get_allocation_stats()
            counts.append((b.alloc - a.alloc, b.mi_alloc - a.mi_alloc))
    finally:
        if not was_on:
            _nrt_python.memsys_disable_stats()
    assert counts[0] == counts[1], counts


def _labels(src: NetworkPhaseSource, rows: np.ndarray, reset_at: tuple[int, ...] = ()) -> list[int]:
    meas, ref = Measurement(), Reference()
    out = []
    for i, row in enumerate(rows.tolist()):
        if i in reset_at:
            src.reset()
        meas.f_foot = row[0]
        ref.q_d[:] = row[1:3]
        ref.v_d[:] = row[3:5]
        meas.q_s[:] = row[5:7]
        meas.v_s[:] = row[7:9]
        out.append(int(src.update(meas, ref, 1e-3)))
    return out


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize(("period", "min_dwell"), [(10, 0), (7, 0), (10, 2)])
def test_a_slower_classifier_answers_every_period_and_holds(
    layout: FeatureLayout, backend: str, period: int, min_dwell: int
) -> None:
    """Every ``period`` ticks from a reset the network gives the label the every-tick network
    gives on the same features (they are pushed at every tick); in between it holds it. The
    dwell filter counts classifications: the held labels are ``dwell_filter`` of the every-tick
    labels sampled at the classification ticks."""
    model = dataclasses.replace(random_model(layout, seed=3), min_dwell=0)
    rows = _random_stream(5000, seed=6)
    reset = 2345  # not a multiple of the period: the count restarts at the reset
    every = _labels(NetworkPhaseSource(model, backend=backend), rows, (reset,))
    slow_model = dataclasses.replace(model, min_dwell=min_dwell)
    slow = _labels(NetworkPhaseSource(slow_model, backend=backend, period=period), rows, (reset,))
    expected: list[int] = []
    for lo, hi in ((0, reset), (reset, len(rows))):
        answers = np.array(every[lo:hi:period])
        if min_dwell:
            answers = dwell_filter(answers, min_dwell)
        expected += np.repeat(answers, period)[: hi - lo].tolist()
    assert slow == expected
    assert len(set(slow)) >= 2 and slow != every


def test_a_slower_classifier_is_the_same_on_both_backends(layout: FeatureLayout) -> None:
    model = dataclasses.replace(random_model(layout, seed=12), min_dwell=1)
    rows = _random_stream(3000, seed=2)
    a = _labels(NetworkPhaseSource(model, backend="numba", period=10), rows, (1001,))
    b = _labels(NetworkPhaseSource(model, backend="numpy", period=10), rows, (1001,))
    assert a == b


@pytest.mark.parametrize("period", [0, -1, 2.5, True])
def test_a_period_that_is_not_a_whole_number_of_ticks_is_refused(
    layout: FeatureLayout, period: object
) -> None:
    with pytest.raises(ValueError, match="period"):
        NetworkPhaseSource(random_model(layout), period=period)  # type: ignore[arg-type]
