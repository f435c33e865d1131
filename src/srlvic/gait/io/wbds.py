"""WBDS gait-cycle files (Fukuchi, Fukuchi & Duarte 2018, *PeerJ* 6:e4640, CC BY 4.0).

Each ``WBDS{NN}walkT{TT}ang.txt`` holds one averaged gait cycle per side: 101 rows at 0…100 % of
the cycle, sagittal angles in the ``Z`` columns (degrees; hip and knee flexion +, ankle
dorsiflexion +, anterior pelvis tilt +). **Each side is normalised to its own heel strike.**

Replay as a time series (:func:`load_wbds`):

1. **Closing the cycle.** Row 100 is the next heel strike; it differs a little from row 0 (the
   cycle is an average). The mismatch is removed by a linear ramp over the cycle, then row 100 is
   dropped, so the cycle repeats without a jump.
2. **Pairing the legs.** The right leg's heel strike falls at a *step phase* ``s`` of the left
   cycle (about 0.5). The pelvis is one body seen from both sides' normalisations, so ``s`` is the
   shift that best aligns the pelvis angles of the two halves: ``LPelvis(φ) ≈ RPelvis(φ − s)``
   (tilt Z with the same sign, obliquity X and rotation Y with opposite signs; circular
   cross-correlation, resolved to 0.1 % by zero-padded FFT). The right leg at left phase φ is
   then ``R(φ − s)``, shifted by Fourier interpolation (exact for the band-limited cycle).
3. **Stride time.** The files carry none; it follows from the walking speed (``subjects.csv``)
   and leg length through :func:`stride_time_from_speed`.
4. The replay (``n_strides`` cycles) goes through the common chain with periodic filtering;
   the torso stays at x = 0 (treadmill), its height is derived from the legs, its pitch is the
   left-normalised pelvis tilt.

**Stride time from speed** (:func:`stride_time_from_speed`): the dimensionless preferred
step-length relation ``ŝ = v̂^0.42`` with ``ŝ = step length / L`` and ``v̂ = v / √(g L)`` (Grieve
1968, *Biomed. Eng.* 3:119, in the dimensionless form used by Kuo 2001, *J. Biomech. Eng.*
123:264); stride time
``T = 2 ŝ L / v``. Check against the one measured stride in the data (WBDS01, T01, 0.49 m/s,
L = 0.89 m: 1.69 s): the relation gives 1.71 s (+1 %). Alexander's (1976, *Nature* 261:129)
``λ/L = 2.3 (v²/gL)^0.3`` is offered as ``relation="alexander1976"``; it gives 1.42 s there (−16 %).
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from srlvic.errors import GaitFileError, read_text_file
from srlvic.gait.io.checks import (
    check_angle_units,
    read_lines,
    refuse_duplicates,
    refuse_odd_rows,
    refuse_time_options,
    require_columns,
)
from srlvic.gait.recording import GaitRecording, Provenance
from srlvic.gait.signal.assemble import RawWalk, build_recording
from srlvic.gait.signal.onecycle import close_cycle
from srlvic.gait.signal.options import LoadOptions
from srlvic.units import deg2rad

Array = npt.NDArray[np.float64]

G = 9.81
"""Gravitational acceleration [m/s²]."""
KUO_EXPONENT = 0.42
"""Exponent of the dimensionless step length–speed relation (Grieve 1968; Kuo 2001)."""
WBDS_CITATION = (
    "Fukuchi, Fukuchi & Duarte 2018, PeerJ 6:e4640, doi 10.7717/peerj.4640; "
    "data figshare doi 10.6084/m9.figshare.5722711"
)
WBDS_LICENSE = "CC BY 4.0"
_NAME = re.compile(r"WBDS(\d+)walkT(\d+)(ang|knt)", re.IGNORECASE)


def stride_time_from_speed(
    speed: float, leg_length: float = 0.9, relation: str = "kuo2001"
) -> float:
    """Stride time [s] of preferred walking at ``speed`` [m/s] for leg length ``leg_length`` [m].

    ``relation="kuo2001"``: ``ŝ = v̂^0.42`` (step length/L vs v/√(gL)); ``"alexander1976"``:
    stride length ``λ = 2.3 L (v²/(g L))^0.3``. See the module docstring for sources and check.
    """
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed = {speed!r}: must be a positive walking speed [m/s]")
    if not (0.3 <= leg_length <= 1.5):
        raise ValueError(f"leg_length = {leg_length!r}: must lie in 0.3 … 1.5 m")
    if relation == "kuo2001":
        v_hat = speed / math.sqrt(G * leg_length)
        step = v_hat**KUO_EXPONENT * leg_length
        return 2.0 * step / speed
    if relation == "alexander1976":
        stride = 2.3 * leg_length * (speed**2 / (G * leg_length)) ** 0.3
        return stride / speed
    raise ValueError(f"relation = {relation!r}: must be 'kuo2001' or 'alexander1976'")


@dataclass(frozen=True)
class WBDSSubject:
    """One row of ``subjects.csv``."""

    subject: str
    leg_length: float
    """Leg length [m]."""
    height: float
    """Body height [m]."""
    mass: float
    """Body mass [kg]."""
    speeds: dict[str, float]
    """Treadmill speed [m/s] per trial (``"T01"`` …)."""


def read_wbds_subjects(path: str | Path) -> dict[str, WBDSSubject]:
    """Read WBDS ``subjects.csv`` (leg length, height, mass, trial speeds)."""
    path = Path(path)
    text = read_text_file(path, GaitFileError)
    rows = list(csv.DictReader(text.splitlines()))
    if not rows:
        raise GaitFileError(path, "the file is empty")
    require_columns(path, ["subject", "leg_length_m"], rows[0].keys())
    out = {}
    for r in rows:
        try:
            speeds = {
                k[:3]: float(v) for k, v in r.items() if re.fullmatch(r"T\d\d_mps", k or "") and v
            }
            out[r["subject"]] = WBDSSubject(
                subject=r["subject"],
                leg_length=float(r["leg_length_m"]),
                height=float(r.get("height_cm") or "nan") / 100.0,
                mass=float(r.get("mass_kg") or "nan"),
                speeds=speeds,
            )
        except ValueError as exc:
            raise GaitFileError(path, f"subject {r.get('subject')!r}: {exc}") from None
    return out


def read_cycles(path: str | Path) -> dict[str, Array]:
    """Columns of a WBDS cycle file (101 rows), as read (degrees, percent of cycle)."""
    path = Path(path)
    lines = read_lines(path)
    names = [n.strip() for n in lines[0].split("\t")]
    refuse_duplicates(path, names, dict.fromkeys(names))
    rows = []
    for k, line in enumerate(lines[1:]):
        cells = line.split("\t")
        if len(cells) < len(names):
            raise GaitFileError(
                path,
                f"row {k + 2} has {len(cells)} of the header's {len(names)} cells "
                "(an averaged cycle must be complete: is the file cut short?)",
            )
        refuse_odd_rows(path, [cells], len(names), k + 2)
        try:
            rows.append([float(c) if c.strip() else np.nan for c in cells[: len(names)]])
        except ValueError:
            raise GaitFileError(path, f"row {k + 2} is not numeric") from None
    data = np.asarray(rows, dtype=float).reshape(len(rows), len(names))
    if data.shape[0] < 11:
        raise GaitFileError(path, f"expected 101 rows of a gait cycle, found {data.shape[0]}")
    cols = {n: data[:, i] for i, n in enumerate(names)}
    require_columns(path, ["Time"], cols)
    pct = cols["Time"]
    if abs(pct[0]) > 1e-6 or abs(pct[-1] - 100.0) > 1e-6 or np.any(np.diff(pct) <= 0):
        raise GaitFileError(
            path, "the Time column must run from 0 to 100 % of the gait cycle, increasing"
        )
    step = np.diff(pct)
    odd = np.flatnonzero(np.abs(step - np.median(step)) > 1e-3 * np.median(step))
    if odd.size:
        k = int(odd[0])
        raise GaitFileError(
            path,
            f"the Time column steps by {step[k]:g} % after {pct[k]:g} % (elsewhere by "
            f"{np.median(step):g} %): a row missing or repeated?",
        )
    for n, v in cols.items():
        if np.any(~np.isfinite(v)):
            raise GaitFileError(
                path, f"column {n!r} has missing values (an averaged cycle must be complete)"
            )
    return cols


def circular_shift(x: Array, frac: float) -> Array:
    """``y(φ) = x(φ − frac)`` for one period sampled uniformly (Fourier interpolation)."""
    n = x.shape[0]
    k = np.fft.rfftfreq(n, d=1.0 / n)
    spec = np.fft.rfft(x) * np.exp(-2j * np.pi * k * frac)
    if n % 2 == 0:
        spec[-1] = spec[-1].real * np.cos(np.pi * n * frac)  # keep the Nyquist term real
    return np.asarray(np.fft.irfft(spec, n), dtype=float)


def step_phase(cols: dict[str, Array]) -> float:
    """Fraction of the left cycle at which the right heel strike falls (from the pelvis angles)."""
    pairs = [("Z", 1.0), ("X", -1.0), ("Y", -1.0)]
    total = None
    for ax, sign in pairs:
        left = close_cycle(cols[f"LPelvisAngle{ax}"])
        right = sign * close_cycle(cols[f"RPelvisAngle{ax}"])
        left = left - left.mean()
        right = right - right.mean()
        norm = math.sqrt(float(np.dot(left, left) * np.dot(right, right))) or 1.0
        # c(s) = Σ_φ L(φ) R(φ − s), upsampled ×10
        n = left.shape[0]
        spec = np.fft.rfft(left) * np.conj(np.fft.rfft(right))
        up = 10 * n
        c = np.fft.irfft(spec, up) * (up / n) / norm
        total = c if total is None else total + c
    assert total is not None
    k = int(np.argmax(total))
    return float(k / (10 * left.shape[0]))


def parse_name(path: Path) -> tuple[str, str]:
    """``WBDS01walkT03ang.txt`` → ``("WBDS01", "T03")``."""
    m = _NAME.search(path.name)
    if not m:
        raise GaitFileError(path, "not a WBDS file name (WBDS{NN}walkT{TT}ang.txt)")
    return f"WBDS{int(m.group(1)):02d}", f"T{int(m.group(2)):02d}"


def load_wbds(
    path: str | Path,
    options: LoadOptions | None = None,
    subjects: str | Path | None = "auto",
    relation: str = "kuo2001",
    n_strides: int = 10,
) -> GaitRecording:
    """Replay a WBDS averaged cycle as a walk of ``n_strides`` strides (see the module docstring).

    Args:
        path: ``WBDS{NN}walkT{TT}ang.txt``.
        options: the shared options; its ``speed`` is the treadmill speed [m/s] (default: from
            ``subjects.csv``), ``leg_length`` [m] (default: from ``subjects.csv``, else 0.9),
            ``stride_time`` [s] (default: :func:`stride_time_from_speed`).
        subjects: ``subjects.csv`` for speed and leg length (``"auto"``: beside the file).
        relation: cadence–speed relation for the default stride time.
        n_strides: strides to replay.
    """
    path = Path(path)
    opts = options if options is not None else LoadOptions()
    refuse_time_options(path, opts, "a WBDS cycle (0–100 %)", stride_time=False)
    if "knt" in path.name.lower():
        raise GaitFileError(
            path,
            "a WBDS kinetics file (knt): load the matching '...ang.txt' (load_wbds_kinetics reads this one)",
        )
    cols = read_cycles(path)
    try:
        subject, trial = parse_name(path)
    except GaitFileError:
        subject, trial = path.stem, ""
    require_columns(path, [f"{s}{j}AngleZ" for s in "LR" for j in ("Hip", "Knee")], cols)
    info = _subject_info(path, subjects, subject)
    v = _speed(path, opts.speed, info, subject, trial)
    ll = opts.leg_length or (info.leg_length if info is not None else 0.9)
    period = opts.stride_time or stride_time_from_speed(v, ll, relation)
    s = step_phase(cols) if all(f"{a}PelvisAngle{x}" in cols for a in "LR" for x in "XYZ") else 0.5
    n = cols["Time"].shape[0] - 1
    angles = _cycle_angles(path, cols, s)
    pitch = deg2rad(close_cycle(cols["LPelvisAngleZ"])) if "LPelvisAngleZ" in cols else None
    timing = "(given)" if opts.stride_time else f"from {v:.2f} m/s, leg {ll:.3f} m ({relation})"
    raw = RawWalk(
        path=path,
        t=period * np.arange(n) / n,
        angles=angles,
        provenance=Provenance(
            source=path.name,
            subject=f"{subject} {trial}".strip(),
            license=WBDS_LICENSE,
            citation=WBDS_CITATION,
        ),
        pelvis_euler={} if pitch is None else {"pitch": pitch},
        events={"left": np.array([0.0]), "right": np.array([s * period])},
        events_source="cycle normalisation (left at 0 %, right at the step phase)",
        speed=v,
        treadmill=True,
        leg_length=ll,
        periodic=True,
        notes=[
            f"averaged cycle replayed {n_strides}×, stride time {period:.3f} s {timing}",
            f"right leg shifted by the step phase {100 * s:.1f} % (from the pelvis angles)",
        ],
    )
    return build_recording(raw, opts, n_cycles=n_strides)


def _subject_info(path: Path, subjects: str | Path | None, subject: str) -> WBDSSubject | None:
    """The subject's row of ``subjects.csv`` (``"auto"``: the one beside ``path``, if any)."""
    if subjects == "auto":
        cand = path.with_name("subjects.csv")
        subjects = cand if cand.exists() else None
    if subjects is None:
        return None
    return read_wbds_subjects(subjects).get(subject)


def _speed(
    path: Path, given: float | None, info: WBDSSubject | None, subject: str, trial: str
) -> float:
    """The treadmill speed [m/s]: as given, else the trial's from ``subjects.csv``."""
    if given is not None:
        return given
    if info is None or trial not in info.speeds:
        raise GaitFileError(
            path,
            f"walking speed unknown: pass speed= or put subjects.csv (with {subject} {trial}) beside the file",
        )
    return info.speeds[trial]


def _cycle_angles(path: Path, cols: dict[str, Array], step: float) -> dict[str, Array]:
    """Hip, knee and ankle flexion of both sides [rad] over the closed cycle, the right side
    shifted by the step phase ``step`` [cycles]; the angles' unit checked."""
    angles: dict[str, Array] = {}
    for side, letter, shift in (("left", "L", 0.0), ("right", "R", step)):
        for joint, name in (("hip", "Hip"), ("knee", "Knee"), ("ankle", "Ankle")):
            col = f"{letter}{name}AngleZ"
            if col not in cols:
                continue
            x = deg2rad(close_cycle(cols[col]))
            check_angle_units(path, col, x, "degrees")
            angles[f"{side}_{joint}"] = circular_shift(x, shift) if shift else x
    return angles


@dataclass(frozen=True)
class WBDSKinetics:
    """What a WBDS kinetics cycle file gives: vertical GRF per side and the end of stance."""

    percent: Array
    """Cycle percent 0…100 (101 rows)."""
    grf_vertical: dict[str, Array]
    """Vertical GRF per side normalised to body mass [N/kg]."""
    stance_end: dict[str, float]
    """End of stance (vertical GRF below 5 % of its peak) as a fraction of the cycle."""


def load_wbds_kinetics(path: str | Path) -> WBDSKinetics:
    """Read a ``WBDS{NN}walkT{TT}knt.txt`` file (stance duration per side)."""
    path = Path(path)
    cols = read_cycles(path)
    require_columns(path, ["RGRFY", "LGRFY"], cols)
    grf = {"right": cols["RGRFY"], "left": cols["LGRFY"]}
    ends = {}
    for side, f in grf.items():
        thr = 0.05 * float(np.max(f))
        below = np.flatnonzero((f < thr) & (np.arange(f.shape[0]) > 10))
        ends[side] = float(cols["Time"][below[0]] / 100.0) if below.size else 1.0
    return WBDSKinetics(percent=cols["Time"], grf_vertical=grf, stance_end=ends)


__all__ = [
    "WBDS_CITATION",
    "WBDS_LICENSE",
    "WBDSKinetics",
    "WBDSSubject",
    "circular_shift",
    "close_cycle",
    "load_wbds",
    "load_wbds_kinetics",
    "parse_name",
    "read_cycles",
    "read_wbds_subjects",
    "step_phase",
    "stride_time_from_speed",
]
