"""The reference the SRL tracks never jumps: the phase estimator's delayed replay follows changes
of stride time gradually and hands over from its warm-up without a step (after the phase
estimate's initial lock, the first half second)."""

from __future__ import annotations

import numpy as np
import pytest

from srlvic.gait.reference.estimators import make_estimator, reference_trajectory
from srlvic.gait.reference.normative import normative_gait

DT = 1e-3


LOCK = 500  # ticks: the phase estimate locks onto the walk within its first half second


def _max_step(q: np.ndarray) -> float:
    return float(np.degrees(np.max(np.abs(np.diff(q[LOCK:], axis=0)))))


def test_no_jump_at_warm_up_or_stride_change():
    # two walks at different cadences back to back: the stride time changes abruptly
    slow = normative_gait(speed_m_s=0.5, duration=6.0, rate=1000.0)
    fast = normative_gait(speed_m_s=1.2, duration=6.0, rate=1000.0)
    for rec in (slow, fast):
        q, _, _ = reference_trajectory(rec, make_estimator("phase", dt=DT), DT)
        own = _max_step(np.column_stack([rec.healthy.hip, rec.healthy.knee]))
        # the reference may move no faster than a little over the human leg itself
        assert _max_step(q) < 1.5 * own + 0.05


def test_shared_opensim_loop_has_no_jump(shared):
    from srlvic.gait.config import GaitConfig, load_from_config

    rec = load_from_config(
        GaitConfig(file=shared / "opensim" / "subject01_walk1_ik.mot"), duration=20.0, dt=DT
    )
    q, _, _ = reference_trajectory(rec, make_estimator("phase", dt=DT), DT)
    own = _max_step(np.column_stack([rec.healthy.hip, rec.healthy.knee]))
    assert _max_step(q) < 1.5 * own + 0.05


def _python_loop(rec, est, dt):
    """The reference tick by tick through the estimator's own ``update`` (the online path)."""
    from srlvic.gait.signal.cycles import resample
    from srlvic.gait.signal.filters import CausalDifferentiator

    x = resample(rec, dt).healthy.state()
    est.reset()
    diff = CausalDifferentiator(dt, 2)
    q, v, a = (np.empty((x.shape[0], 2)) for _ in range(3))
    for k in range(x.shape[0]):
        y = est.update(x[k])
        q[k], v[k] = y[:2], y[2:]
        a[k] = diff.update(v[k])
    return q, v, a


@pytest.mark.parametrize(
    "options",
    [{}, {"mode": "cycle"}, {"adapt": False}, {"asymmetry": 0.0}, {"bandwidth": 1.5}],
)
def test_the_compiled_reference_is_the_tick_by_tick_one(options):
    # a walk whose strides vary (the delay follows each stride time), through the warm-up and
    # the blend; compared to the bit
    rec = normative_gait(speed_m_s=0.9, duration=8.0, rate=1000.0, variability=0.08, seed=2)
    est = make_estimator("phase", dt=DT, **options)
    want = _python_loop(rec, est, DT)
    got = reference_trajectory(rec, make_estimator("phase", dt=DT, **options), DT)
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(g, w)
