"""Fitting the reference estimators on recordings where both legs are known, and comparing them.

**Split.** A recording's healthy strides are split in time: the first ``1 − holdout`` of them
train, the rest test ("fitted on one part of a walk, tested on the rest"). With several
recordings, the training parts are pooled. The fit report of a calibration is its score on the
test parts, with the estimator run causally over the whole recording (as online) and only the
test samples scored.

**Held-out subjects** (:func:`leave_one_out`): each recording in turn is left out, the estimator
fitted on all strides of the others, and scored on the left-out recording after its first two
strides (warm-up).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from srlvic.gait.recording import GaitRecording
from srlvic.gait.reference.clme import CLMECalibration, CLMEEstimator, fit_clme
from srlvic.gait.reference.metrics import Score, evaluate, half_stride_baseline, score
from srlvic.gait.reference.phase import PhaseCalibration, PhaseEstimator, fit_phase_from_cycles
from srlvic.gait.signal.cycles import normalised_cycles

Array = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
Calibration = CLMECalibration | PhaseCalibration
KINDS = ("phase", "clme")


def _need_both(rec: GaitRecording) -> None:
    if rec.srl_side is None:
        raise ValueError(f"{rec.provenance.source}: only one leg recorded; calibration needs both")
    if rec.heel_strikes.shape[0] < 3:
        raise ValueError(
            f"{rec.provenance.source}: needs at least 2 strides of the healthy leg to calibrate"
        )


def split_masks(rec: GaitRecording, holdout: float = 0.3) -> tuple[BoolArray, BoolArray, float]:
    """Boolean masks of the training and test samples, and the split time [s]."""
    if not (0.0 <= holdout < 1.0):
        raise ValueError(f"holdout = {holdout!r}: must lie in [0, 1)")
    hs = rec.heel_strikes
    n_str = hs.shape[0] - 1
    n_test = int(np.rint(holdout * n_str))
    if holdout > 0 and n_test == 0:
        n_test = 1
    if n_str - n_test < 1:
        raise ValueError(
            f"{rec.provenance.source}: {n_str} stride(s) are too few to hold out {holdout:.0%}"
        )
    t_split = float(hs[n_str - n_test])
    train = (rec.t >= hs[0]) & (rec.t < t_split)
    test = (rec.t >= t_split) & (rec.t <= hs[-1]) if n_test else np.zeros(rec.n, dtype=bool)
    return train, test, t_split


def _sources(recs: Sequence[GaitRecording]) -> tuple[dict[str, str], ...]:
    out = []
    for r in recs:
        p = r.provenance
        out.append(
            {"source": p.source, "subject": p.subject, "license": p.license, "citation": p.citation}
        )
    return tuple(out)


def _fit(
    kind: str, recs: Sequence[GaitRecording], masks: Sequence[BoolArray], opts: dict[str, Any]
) -> Calibration:
    if kind == "clme":
        xh = np.vstack([r.healthy.state()[m] for r, m in zip(recs, masks, strict=True)])
        xs = np.vstack([r.srl_side.state()[m] for r, m in zip(recs, masks, strict=True)])  # type: ignore[union-attr]
        C, b = fit_clme(xh, xs, affine=opts.get("affine", True), ridge=opts.get("ridge", 0.0))
        return CLMECalibration(
            C=C, bias=b, affine=opts.get("affine", True), ridge=opts.get("ridge", 0.0)
        )
    if kind == "phase":
        hl, sl, st, sp = [], [], [], []
        for r, m in zip(recs, masks, strict=True):
            idx = np.flatnonzero(m)
            # the strikes that bound the fitted strides: the window's samples start at or
            # after its first strike and end before the split's, each within one sample
            t0, t1 = r.t[idx[0]], r.t[idx[-1]]
            hs = r.heel_strikes[
                (r.heel_strikes >= t0 - r.dt - 1e-9) & (r.heel_strikes <= t1 + r.dt + 1e-9)
            ]
            sub = replace(r, heel_strikes=hs)
            h, s = normalised_cycles(sub)
            assert s is not None
            hl.append(h)
            sl.append(s)
            st.extend(np.diff(hs).tolist())
            sp.extend(step_phases(r.srl_side_heel_strikes, hs))
        step = float(np.median(sp)) if sp else 0.5
        return fit_phase_from_cycles(
            np.concatenate(hl), np.concatenate(sl), float(np.mean(st)), step
        )
    raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")


def step_phases(srl_strikes: Array, healthy_strikes: Array) -> list[float]:
    """Where each SRL-side heel strike falls in its healthy stride [cycles]."""
    out = []
    for a, b in itertools.pairwise(healthy_strikes):
        inside = srl_strikes[(srl_strikes >= a) & (srl_strikes < b)]
        if inside.size == 1:
            out.append(float((inside[0] - a) / (b - a)))
    return out


def _symmetric(cal: Calibration) -> Calibration:
    """A phase calibration without its left/right asymmetry (others unchanged)."""
    if isinstance(cal, PhaseCalibration):
        return replace(
            cal, asym_hip=np.zeros_like(cal.asym_hip), asym_knee=np.zeros_like(cal.asym_knee)
        )
    return cal


def make_from_calibration(
    cal: Calibration, dt: float, **opts: Any
) -> CLMEEstimator | PhaseEstimator:
    """The online estimator for a calibration."""
    if isinstance(cal, CLMECalibration):
        return CLMEEstimator(cal, dt=dt)
    return PhaseEstimator(cal, dt=dt, **opts)


def run(estimator: CLMEEstimator | PhaseEstimator, rec: GaitRecording) -> Array:
    """Run an estimator causally over a recording (at its own rate); predictions (N, 4)."""
    estimator.reset()
    x = rec.healthy.state()
    out = np.empty_like(x)
    for k in range(rec.n):
        out[k] = estimator.update(x[k])
    return out


def fit_calibration(
    recordings: Sequence[GaitRecording],
    kind: str = "phase",
    holdout: float = 0.3,
    affine: bool = True,
    ridge: float = 0.0,
    tool: str = "srlvic",
    groups: Sequence[str] | None = None,
    symmetric: bool = False,
) -> Calibration:
    """Fit a CLME or phase calibration on the first part of each recording; report on the rest.

    Args:
        recordings: walks with both legs.
        kind: ``"clme"`` or ``"phase"``.
        holdout: fraction of each recording's strides held out for the report (0: none).
        affine, ridge: CLME options (see :mod:`srlvic.gait.reference.clme`).
        tool: recorded in the calibration's ``info`` (what made it).
        groups: subject of each recording. When given, the calibration is fitted on all strides
            and the report is leave-one-subject-out instead (averaged cycles, as in WBDS, make
            held-out cycles of the same recording meaningless).
        symmetric: phase only — drop the calibrated left/right asymmetry (for a calibration
            meant for other people than the calibration subjects).
    """
    if not recordings:
        raise ValueError("no recordings to calibrate on")
    sides = {r.healthy_side for r in recordings}
    if len(sides) > 1:
        raise ValueError("all calibration recordings must have the same healthy side")
    for r in recordings:
        _need_both(r)
    opts = {"affine": affine, "ridge": ridge}
    if groups is not None:
        return _fit_grouped(recordings, kind, list(groups), opts, tool, symmetric, sides.pop())
    splits = [split_masks(r, holdout) for r in recordings]
    cal = _fit(kind, recordings, [s[0] for s in splits], opts)
    if symmetric and isinstance(cal, PhaseCalibration):
        cal = replace(
            cal, asym_hip=np.zeros_like(cal.asym_hip), asym_knee=np.zeros_like(cal.asym_knee)
        )
    report = None
    if holdout > 0:
        preds, trues, masks = [], [], []
        for r, (_, test, _) in zip(recordings, splits, strict=True):
            est = make_from_calibration(cal, r.dt)
            preds.append(run(est, r))
            masks.append(test)
            trues.append(r)
        report = pooled_score(trues, preds, masks)
    info = {
        "tool": tool,
        "split": f"first {1 - holdout:.0%} of each recording's strides train, last {holdout:.0%} test",
        "recordings": len(recordings),
    }
    if isinstance(cal, CLMECalibration):
        info["options"] = f"affine={affine}, ridge={ridge}"
    if symmetric:
        info["symmetric"] = "left/right asymmetry dropped"
    return replace(
        cal, report=report, sources=_sources(recordings), info=info, healthy_side=sides.pop()
    )


def _fit_grouped(
    recs: Sequence[GaitRecording],
    kind: str,
    groups: list[str],
    opts: dict[str, Any],
    tool: str,
    symmetric: bool,
    side: str,
) -> Calibration:
    if len(groups) != len(recs):
        raise ValueError("groups must name one subject per recording")
    if len(set(groups)) < 2:
        raise ValueError("a leave-one-subject-out report needs recordings of at least 2 subjects")

    def strip(c: Calibration) -> Calibration:
        if symmetric and isinstance(c, PhaseCalibration):
            return replace(
                c, asym_hip=np.zeros_like(c.asym_hip), asym_knee=np.zeros_like(c.asym_knee)
            )
        return c

    whole = [split_masks(r, 0.0)[0] for r in recs]
    preds, masks = [], []
    for i, r in enumerate(recs):
        idx = [j for j in range(len(recs)) if groups[j] != groups[i]]
        cal_i = strip(_fit(kind, [recs[j] for j in idx], [whole[j] for j in idx], opts))
        preds.append(run(make_from_calibration(cal_i, r.dt), r))
        hs = r.heel_strikes
        masks.append((r.t >= hs[min(2, hs.shape[0] - 1)]) & (r.t <= hs[-1]))
    report = pooled_score(recs, preds, masks)
    cal = strip(_fit(kind, recs, whole, opts))
    info: dict[str, Any] = {
        "tool": tool,
        "split": f"fitted on all strides; report leave-one-subject-out over {len(set(groups))} subjects "
        "(each scored after its first 2 strides)",
        "recordings": len(recs),
    }
    if isinstance(cal, CLMECalibration):
        info["options"] = f"affine={opts['affine']}, ridge={opts['ridge']}"
    if symmetric:
        info["symmetric"] = "left/right asymmetry dropped"
    return replace(cal, report=report, sources=_sources(recs), info=info, healthy_side=side)


def pooled_score(
    recs: Sequence[GaitRecording], preds: Sequence[Array], masks: Sequence[BoolArray]
) -> Score:
    """One score over the masked samples of several recordings (lag: median over all)."""
    yt = np.vstack([r.srl_side.state()[m] for r, m in zip(recs, masks, strict=True)])  # type: ignore[union-attr]
    yp = np.vstack([p[m] for p, m in zip(preds, masks, strict=True)])
    js = score(yt, yp)
    lags = [evaluate(r, p, m).lag_ms for r, p, m in zip(recs, preds, masks, strict=True)]
    lags = [v for v in lags if math.isfinite(v)]
    return Score(
        hip=js[0],
        knee=js[1],
        hip_rate=js[2],
        knee_rate=js[3],
        lag_ms=float(np.median(lags)) if lags else float("nan"),
        n_samples=int(yt.shape[0]),
    )


@dataclass(frozen=True)
class Comparison:
    """Scores of the estimators and the half-stride baseline on one protocol."""

    protocol: str
    scores: dict[str, Score]


VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "phase": ("phase", {}),
    "clme": ("clme", {}),
}
"""Estimators compared by :func:`compare`: name → (calibration kind, estimator options)."""


def _predict(kind: str, opts: dict[str, Any], cal: Calibration, rec: GaitRecording) -> Array:
    return run(make_from_calibration(cal, rec.dt, **opts), rec)


def compare(
    recordings: Sequence[GaitRecording],
    holdout: float = 0.3,
    warmup_strides: int = 2,
    variants: dict[str, tuple[str, dict[str, Any]]] | None = None,
    groups: Sequence[str] | None = None,
) -> list[Comparison]:
    """Estimators vs the half-stride baseline, on held-out cycles and held-out subjects.

    ``variants`` maps a name to (calibration kind, estimator options); default :data:`VARIANTS`.
    ``groups`` names each recording's subject (default: each recording its own); held-out
    subjects leave out all recordings of a subject at once, and the phase calibration is made
    symmetric for them (another person's left/right asymmetry does not carry over).
    """
    variants = variants or VARIANTS
    out = []
    base_opts = {"affine": True, "ridge": 0.0}
    # held-out cycles
    scores: dict[str, Score] = {}
    splits = [split_masks(r, holdout) for r in recordings]
    cals = {
        kind: _fit(kind, recordings, [s[0] for s in splits], base_opts)
        for kind in {v[0] for v in variants.values()}
    }
    for name, (kind, opts) in variants.items():
        preds = [_predict(kind, opts, cals[kind], r) for r in recordings]
        scores[name] = pooled_score(recordings, preds, [s[1] for s in splits])
    preds, masks = [], []
    for r, (_, test, _) in zip(recordings, splits, strict=True):
        p, valid = half_stride_baseline(r)
        preds.append(np.nan_to_num(p))
        masks.append(test & valid)
    scores["half-stride"] = pooled_score(recordings, preds, masks)
    out.append(Comparison(f"held-out cycles (last {holdout:.0%} of each walk)", scores))
    grp = list(groups) if groups is not None else [str(i) for i in range(len(recordings))]
    if len(grp) != len(recordings):
        raise ValueError("groups must name one subject per recording")
    if len(set(grp)) >= 2:
        scores = {}
        held: list[dict[str, Calibration]] = []
        for i in range(len(recordings)):
            others = [o for j, o in enumerate(recordings) if grp[j] != grp[i]]
            masks_o = [split_masks(o, 0.0)[0] for o in others]
            held.append({kind: _symmetric(_fit(kind, others, masks_o, base_opts)) for kind in cals})
        wm = []
        for r in recordings:
            hs = r.heel_strikes
            wm.append((r.t >= hs[min(warmup_strides, hs.shape[0] - 1)]) & (r.t <= hs[-1]))
        for name, (kind, opts) in variants.items():
            preds = [_predict(kind, opts, held[i][kind], r) for i, r in enumerate(recordings)]
            scores[name] = pooled_score(recordings, preds, wm)
        preds, masks = [], []
        for r, m in zip(recordings, wm, strict=True):
            p, valid = half_stride_baseline(r)
            preds.append(np.nan_to_num(p))
            masks.append(m & valid)
        scores["half-stride"] = pooled_score(recordings, preds, masks)
        out.append(Comparison("held-out subjects (leave one subject out)", scores))
    return out


def leave_one_out(recordings: Sequence[GaitRecording]) -> Comparison:
    """The held-out-subjects part of :func:`compare`."""
    res = compare(recordings)
    return res[-1]


__all__ = [
    "KINDS",
    "VARIANTS",
    "Calibration",
    "Comparison",
    "compare",
    "fit_calibration",
    "leave_one_out",
    "make_from_calibration",
    "pooled_score",
    "run",
    "split_masks",
    "step_phases",
]
