"""The reference estimators' common interface, the shipped calibrations, and the causal reference.

Every estimator has ``reset()`` and ``update(x_h) -> x̂_s``: ``x_h`` is the healthy leg's
``[θ_hip, θ_knee, θ̇_hip, θ̇_knee]`` (rad, rad/s) of the current control tick, ``x̂_s`` the SRL's
desired ``[θ1, θ2, θ̇1, θ̇2]`` (rad, rad/s; θ1 hip flexion +, θ2 knee flexion +). ``update`` is
called once per tick, allocates nothing and may reuse its output array.

- ``"phase"`` (default): :class:`~srlvic.gait.reference.phase.PhaseEstimator` in ``"delay"`` mode (see
  ``docs/gait.md`` for the comparison that chose it);
- ``"clme"``: :class:`~srlvic.gait.reference.clme.CLMEEstimator`, the paper's x̂_s = C x_h.

:func:`reference_trajectory` runs an estimator over a recording as it would run online and returns
``q_d, q̇_d`` from it and ``q̈_d`` from q̇_d by the causal
:class:`~srlvic.gait.signal.filters.CausalDifferentiator` (critically damped second-order low-pass at
25 Hz on the backward difference; ≈ 13 ms delay at 1 kHz).
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from srlvic.errors import ModelFileError
from srlvic.gait.io.jsonio import read_json, write_json
from srlvic.gait.recording import GaitRecording
from srlvic.gait.reference.clme import CLMECalibration, CLMEEstimator
from srlvic.gait.reference.phase import PhaseCalibration, PhaseEstimator
from srlvic.gait.signal.cycles import resample
from srlvic.gait.signal.filters import CausalDifferentiator

Array = npt.NDArray[np.float64]
Calibration = CLMECalibration | PhaseCalibration

ESTIMATOR_KINDS = ("phase", "clme")
"""Accepted ``kind`` values of :func:`make_estimator`."""
DEFAULT_KIND = "phase"
"""The default reference estimator (see docs/gait.md, "Reference estimators")."""
DEFAULT_FILES = {"clme": "clme_default.json", "phase": "phase_default.json"}
"""Shipped calibrations in ``srlvic/data``."""
ACCEL_CUTOFF_HZ = 25.0
"""Cutoff of the causal differentiation filter for q̈_d [Hz]."""


@runtime_checkable
class ReferenceEstimator(Protocol):
    """What the controller calls each tick."""

    dt: float
    """Control period the estimator was made for [s]."""

    def reset(self) -> None:
        """Forget the past (start of a trial)."""

    def update(self, x_h: Array) -> Array:
        """x̂_s (4,) [rad, rad, rad/s, rad/s] from x_h (4,) [rad, rad, rad/s, rad/s]."""
        ...


def calibration_from_dict(d: dict[str, Any], source: str = "calibration") -> Calibration:
    """A CLME or phase calibration from its JSON dictionary (``kind`` says which)."""
    kind = d.get("kind")
    try:
        if kind == "clme":
            return CLMECalibration.from_dict(d)
        if kind == "phase":
            return PhaseCalibration.from_dict(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{source}: not a valid {kind} calibration ({exc})") from None
    raise ModelFileError(f"{source}: 'kind' must be 'clme' or 'phase', found {kind!r}")


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration JSON written by :func:`save_calibration` or ``srlvic calibrate``."""
    return calibration_from_dict(read_json(path), str(path))


def save_calibration(cal: Calibration, path: str | Path) -> None:
    """Write a calibration (with its fit report and sources) as JSON."""
    write_json(cal.to_dict(), path)


def default_calibration(kind: str = DEFAULT_KIND) -> Calibration:
    """The calibration shipped with the package for ``kind`` (made by ``scripts/fit_clme.py``)."""
    if kind not in DEFAULT_FILES:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(ESTIMATOR_KINDS)}")
    res = importlib.resources.files("srlvic").joinpath(f"data/{DEFAULT_FILES[kind]}")
    import json

    return calibration_from_dict(
        json.loads(res.read_text(encoding="utf-8")), f"srlvic/data/{DEFAULT_FILES[kind]}"
    )


def make_estimator(
    kind: str = DEFAULT_KIND,
    calibration: Calibration | str | Path | None = None,
    dt: float = 0.001,
    **options: Any,
) -> CLMEEstimator | PhaseEstimator:
    """A reference estimator.

    Args:
        kind: ``"phase"`` (default) or ``"clme"``.
        calibration: a calibration object, a JSON file, or ``None`` for the shipped default.
        dt: control period [s].
        options: estimator options (phase: ``mode``, ``asymmetry``, ``bandwidth``, ``adapt``).
    """
    if kind not in ESTIMATOR_KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(ESTIMATOR_KINDS)}")
    if calibration is None:
        cal = default_calibration(kind)
    elif isinstance(calibration, (str, Path)):
        cal = load_calibration(calibration)
    else:
        cal = calibration
    if cal.kind != kind:
        raise ValueError(
            f"calibration is for {cal.kind!r}, not for the requested {kind!r} estimator"
        )
    if kind == "clme":
        if options:
            raise ValueError(f"the CLME estimator takes no options (got {', '.join(options)})")
        return CLMEEstimator(cal, dt=dt)  # type: ignore[arg-type]
    return PhaseEstimator(cal, dt=dt, **options)  # type: ignore[arg-type]


def reference_trajectory(
    rec: GaitRecording,
    estimator: ReferenceEstimator,
    dt: float,
    accel_cutoff: float = ACCEL_CUTOFF_HZ,
) -> tuple[Array, Array, Array]:
    """The SRL's desired ``q_d, q̇_d, q̈_d`` (each (N, 2)) over a recording, computed causally.

    The recording is resampled to ``dt`` (:func:`srlvic.gait.signal.cycles.resample`) if needed, the
    estimator reset and fed the healthy leg's state sample by sample; ``q̈_d`` is the causal
    derivative of ``q̇_d`` (:class:`~srlvic.gait.signal.filters.CausalDifferentiator`, ``accel_cutoff``).

    Args:
        rec: the walk.
        estimator: any :class:`ReferenceEstimator`; if its ``dt`` differs, its ``set_dt(dt)`` is
            called (srlvic's estimators have one), else it is an error.
        dt: control period [s].
        accel_cutoff: cutoff of the differentiation filter [Hz].
    """
    est_dt = getattr(estimator, "dt", dt)
    if abs(est_dt - dt) > 1e-12:
        set_dt = getattr(estimator, "set_dt", None)
        if set_dt is None:
            raise ValueError(f"the estimator was made for dt = {est_dt} s, not {dt} s")
        set_dt(dt)
    r = resample(rec, dt)
    x = r.healthy.state()
    if type(estimator) is PhaseEstimator:  # the same loop, compiled (not a subclass: its own)
        return estimator.trajectory(x, accel_cutoff)
    n = r.n
    q = np.empty((n, 2))
    v = np.empty((n, 2))
    a = np.empty((n, 2))
    diff = CausalDifferentiator(dt, 2, accel_cutoff)
    estimator.reset()
    for k in range(n):
        y = estimator.update(x[k])
        q[k, 0] = y[0]
        q[k, 1] = y[1]
        v[k, 0] = y[2]
        v[k, 1] = y[3]
        acc = diff.update(v[k])
        a[k, 0] = acc[0]
        a[k, 1] = acc[1]
    return q, v, a


__all__ = [
    "ACCEL_CUTOFF_HZ",
    "DEFAULT_FILES",
    "DEFAULT_KIND",
    "ESTIMATOR_KINDS",
    "ReferenceEstimator",
    "calibration_from_dict",
    "default_calibration",
    "load_calibration",
    "make_estimator",
    "reference_trajectory",
    "save_calibration",
]
