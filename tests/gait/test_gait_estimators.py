"""CLME and the phase estimator: exact cases, the GaitPrint comparison, the common interface."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from srlvic.gait.recording import GaitRecording
from srlvic.gait.reference.calibrate import fit_calibration, pooled_score, run, split_masks
from srlvic.gait.reference.clme import CLMECalibration, CLMEEstimator, fit_clme
from srlvic.gait.reference.estimators import (
    ReferenceEstimator,
    default_calibration,
    load_calibration,
    make_estimator,
    reference_trajectory,
    save_calibration,
)
from srlvic.gait.reference.metrics import half_stride_baseline
from srlvic.gait.reference.normative import normative_gait
from srlvic.gait.reference.phase import (
    PhaseEstimator,
    fourier_coefficients,
    fourier_eval,
    shift_series,
)


def test_clme_recovers_a_known_affine_map() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 4)) * [0.3, 0.4, 2.0, 3.0]
    c_true = rng.normal(size=(4, 4))
    b_true = np.array([0.1, -0.2, 0.3, 0.0])
    y = x @ c_true.T + b_true
    c, b = fit_clme(x, y, affine=True)
    np.testing.assert_allclose(c, c_true, atol=1e-10)
    np.testing.assert_allclose(b, b_true, atol=1e-10)
    c0, b0 = fit_clme(x, x @ c_true.T, affine=False)
    np.testing.assert_allclose(c0, c_true, atol=1e-10)
    assert np.all(b0 == 0)
    # ridge shrinks the map (penalty on standardised inputs)
    cr, _ = fit_clme(x, y, affine=True, ridge=10.0)
    assert np.linalg.norm(cr) < 0.5 * np.linalg.norm(c_true)
    est = CLMEEstimator(CLMECalibration(C=c, bias=b))
    out = est.update(x[3])
    np.testing.assert_allclose(out, y[3], atol=1e-10)
    assert est.update(x[4]) is out  # the output array is reused (no allocation per tick)


def test_fourier_series_of_many_harmonics_and_its_derivatives() -> None:
    # 25 harmonics at phases far outside one cycle: the sum term by term with its own cosine
    # and sine, and the derivatives against central differences of the series
    rng = np.random.default_rng(3)
    c = rng.standard_normal(51) / np.repeat(np.arange(1, 27), 2)[:51]
    phi = np.linspace(-3.0, 40.0, 4001)
    m = np.arange(1, 26)[:, None]
    direct = c[0] + (c[1::2, None] * np.cos(2 * np.pi * m * phi)).sum(0)
    direct += (c[2::2, None] * np.sin(2 * np.pi * m * phi)).sum(0)
    np.testing.assert_allclose(fourier_eval(c, phi), direct, atol=1e-11)
    h = 1e-5
    for d in (1, 2):
        fd = (fourier_eval(c, phi + h, d - 1) - fourier_eval(c, phi - h, d - 1)) / (2 * h)
        scale = np.abs(fd).max()
        np.testing.assert_allclose(fourier_eval(c, phi, d), fd, atol=1e-6 * scale)


def test_compiled_fourier_gives_the_series_and_both_derivatives() -> None:
    """`fourier_all` (the normative gait's one-pass kernel) against the direct sum of cosines
    and sines and against central differences of itself."""
    from srlvic.gait.reference._kernels import fourier_all

    rng = np.random.default_rng(3)
    c = rng.normal(size=21) / np.r_[1.0, np.repeat(np.arange(1, 11), 2)]
    phi = np.linspace(-1.3, 4.7, 2001)
    out = np.empty((3, phi.size))
    fourier_all(c, phi, out)
    m = np.arange(1, 11)[:, None]
    w = 2 * np.pi * m
    cs, sn = np.cos(w * phi), np.sin(w * phi)
    a, b = c[1::2, None], c[2::2, None]
    np.testing.assert_allclose(out[0], c[0] + (a * cs + b * sn).sum(0), atol=1e-12)
    np.testing.assert_allclose(out[1], (w * (b * cs - a * sn)).sum(0), atol=1e-10)
    np.testing.assert_allclose(out[2], -(w * w * (a * cs + b * sn)).sum(0), atol=1e-8)
    h = 1e-5
    hi, lo = np.empty_like(out), np.empty_like(out)
    fourier_all(c, phi + h, hi)
    fourier_all(c, phi - h, lo)
    for d in (1, 2):
        fd = (hi[d - 1] - lo[d - 1]) / (2 * h)
        np.testing.assert_allclose(out[d], fd, atol=1e-6 * np.abs(fd).max())


def test_fourier_helpers() -> None:
    phi = np.arange(64) / 64
    x = 0.3 + 0.5 * np.cos(2 * np.pi * phi) - 0.2 * np.sin(4 * np.pi * phi + 0.3)
    c = fourier_coefficients(x, 5)
    np.testing.assert_allclose(fourier_eval(c, phi), x, atol=1e-12)
    np.testing.assert_allclose(
        fourier_eval(c, phi, 1),
        -np.pi * np.sin(2 * np.pi * phi) - 0.8 * np.pi * np.cos(4 * np.pi * phi + 0.3),
        atol=1e-10,
    )
    np.testing.assert_allclose(
        fourier_eval(shift_series(c, 0.25), phi), fourier_eval(c, phi - 0.25), atol=1e-12
    )


def test_phase_calibration_keeps_the_first_stride_when_strikes_fall_between_samples() -> None:
    """Two strides at 60 Hz whose heel strikes fall between samples (as the OpenSim trial's,
    taken from its force plate), 30 % held out: one stride is fitted. The first strike lies
    before the fitted part's first sample, and the fit used to drop it and refuse the walk
    ("no complete stride", seen on subject01_walk1_ik.mot)."""
    full = normative_gait(duration=5.0, rate=60.0)
    hs = full.heel_strikes[1:]  # 1.60, 3.20, 4.80 s: two strides, none on a sample
    assert hs.size == 3 and np.all(np.abs(hs * 60.0 - np.rint(hs * 60.0)) > 1e-3)
    rec = dataclasses.replace(full, heel_strikes=hs)
    cal = fit_calibration([rec], kind="phase", holdout=0.3)
    assert cal.report is not None
    assert cal.stride_time == pytest.approx(full.stride_time, rel=1e-3)  # type: ignore[attr-defined]


def test_phase_estimator_on_a_symmetric_walk() -> None:
    """Normative gait at another speed than the calibration: the phase and the reference follow."""
    cal = default_calibration("phase")
    rec = normative_gait(speed_m_s=1.2, duration=20.0, rate=500.0)
    est = PhaseEstimator(cal, dt=rec.dt)
    pred = run(est, rec)
    # phase at the healthy heel strikes is ≈ 0 (mod 1) once locked
    est.reset()
    x = rec.healthy.state()
    phases = []
    k_hs = set(np.rint(rec.heel_strikes / rec.dt).astype(int).tolist())
    for k in range(rec.n):
        est.update(x[k])
        if k in k_hs and rec.t[k] > 5.0:
            phases.append((est.phase + 0.5) % 1.0 - 0.5)
    assert np.max(np.abs(phases)) < 0.04
    assert est.frequency == pytest.approx(1.0 / rec.stride_time, rel=0.02)
    m = rec.t > 5.0
    err = np.degrees(pred[m, :2] - rec.srl_side.state()[m, :2])  # type: ignore[union-attr]
    assert np.sqrt(np.mean(err**2, axis=0)).max() < 1.5


def test_gaitprint_held_out_cycles_vs_half_stride(gaitprint: dict[str, GaitRecording]) -> None:
    """Fitted on the first 70 % of a subject's walk, tested on the rest (per subject).

    Finding (also in docs/gait.md): the static CLME does *not* beat the trivial predictor (the
    healthy leg delayed by half the last stride); the phase estimator does, on both joints.
    """
    for name, rec in gaitprint.items():
        _, test, _ = split_masks(rec, 0.3)
        base, valid = half_stride_baseline(rec)
        baseline = pooled_score([rec], [np.nan_to_num(base)], [test & valid])
        clme = fit_calibration([rec], "clme").report
        phase = fit_calibration([rec], "phase").report
        assert clme is not None and phase is not None
        assert phase.hip.rmse < baseline.hip.rmse and phase.knee.rmse < baseline.knee.rmse, name
        assert phase.knee.r2 > 0.95, name
        assert clme.knee.rmse > 2.0 * baseline.knee.rmse, name
        if name == "young":
            # the prototype's numbers for this split: hip 6.1° (R² 0.87), knee 19.3° (R² 0.41)
            assert clme.hip.rmse == pytest.approx(6.1, abs=0.6) and clme.hip.r2 == pytest.approx(
                0.87, abs=0.03
            )
            assert clme.knee.rmse == pytest.approx(19.3, abs=1.5) and clme.knee.r2 == pytest.approx(
                0.41, abs=0.06
            )


def test_default_phase_on_unseen_subjects(gaitprint: dict[str, GaitRecording]) -> None:
    """The shipped (WBDS-fitted) phase calibration on GaitPrint: close to the half-stride oracle."""
    recs = list(gaitprint.values())
    masks = [(r.t >= r.heel_strikes[2]) & (r.t <= r.heel_strikes[-1]) for r in recs]
    est = make_estimator("phase", dt=recs[0].dt)
    phase = pooled_score(recs, [run(est, r) for r in recs], masks)
    bases = [half_stride_baseline(r) for r in recs]
    base = pooled_score(
        recs,
        [np.nan_to_num(b[0]) for b in bases],
        [m & b[1] for m, b in zip(masks, bases, strict=True)],
    )
    clme = pooled_score(recs, [run(make_estimator("clme", dt=r.dt), r) for r in recs], masks)
    assert phase.hip.rmse < 1.15 * base.hip.rmse and phase.knee.rmse < 1.15 * base.knee.rmse
    assert clme.hip.rmse > 3 * phase.hip.rmse and clme.knee.rmse > 2 * phase.knee.rmse
    assert abs(phase.lag_ms) < 30


def test_make_estimator_and_calibration_files(tmp_path: Path) -> None:
    for kind in ("phase", "clme"):
        est = make_estimator(kind)
        assert isinstance(est, ReferenceEstimator)
        cal = default_calibration(kind)
        assert cal.report is not None and "WBDS" in cal.sources[0]["source"]
        save_calibration(cal, tmp_path / f"{kind}.json")
        back = load_calibration(tmp_path / f"{kind}.json")
        assert back.kind == kind and back.report is not None
        assert back.report.knee.rmse == pytest.approx(cal.report.knee.rmse, rel=1e-6)
    with pytest.raises(ValueError, match="kind"):
        make_estimator("magic")
    with pytest.raises(ValueError, match="calibration is for 'clme'"):
        make_estimator("phase", default_calibration("clme"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"kind": "clme", "C": [[1, 2]]}')
    with pytest.raises(ValueError, match=r"bad\.json: not a valid clme calibration"):
        load_calibration(bad)


def test_reference_trajectory_is_causal_and_differentiates() -> None:
    rec = normative_gait(duration=8.0, rate=1000.0)
    est = make_estimator("phase", dt=0.001)
    q, v, a = reference_trajectory(rec, est, 0.001)
    assert q.shape == v.shape == a.shape == (rec.n, 2)
    # causal: changing the future does not change the past
    from dataclasses import replace

    hip = rec.healthy.hip.copy()
    hip[5000:] += 0.3
    rec2 = replace(rec, healthy=replace(rec.healthy, hip=hip))
    q2, _, a2 = reference_trajectory(rec2, make_estimator("phase", dt=0.001), 0.001)
    np.testing.assert_array_equal(q2[:5000], q[:5000])
    np.testing.assert_array_equal(a2[:5000], a[:5000])
    # q̈_d is the (delayed) derivative of q̇_d: compare with the true SRL-side acceleration
    delay = 13  # the differentiator's 12.7 ms, in ticks
    true_acc = rec.srl_side.knee_acc  # type: ignore[union-attr]
    err = a[3000 + delay :, 1] - true_acc[3000 : rec.n - delay]
    assert np.sqrt(np.mean(err**2)) < 0.15 * np.sqrt(np.mean(true_acc**2))
    # a different control period is taken over by the estimator
    q3, _, _ = reference_trajectory(rec, make_estimator("phase", dt=0.001), 0.002)
    assert q3.shape[0] == (rec.n - 1) // 2 + 1
