"""OpenSim files: inverse-kinematics ``.mot``/``.sto`` tables, force files (events), IMU orientations.

**Coordinates file** (IK ``.mot`` or a Moco ``.sto``): a header up to ``endheader`` (its
``inDegrees=yes|no`` gives the angle unit), one tab-separated row of column names, then numbers.
Column names may be coordinate names (``hip_flexion_r``) or full paths as Moco writes them
(``/jointset/hip_r/hip_flexion_r/value``; ``/speed`` columns are ignored, rates are recomputed).
Read: ``hip_flexion_r/l``, ``knee_angle_r/l``, ``ankle_angle_r/l``, ``pelvis_tilt/list/rotation``,
``pelvis_tx/ty/tz``, ``lumbar_extension``.

- Knee sign: Gait2392 (and Gait2354) measure knee flexion negative, Rajagopal positive.
  ``knee_sign="auto"`` flips the knee when its median over the file is negative.
- Frames: OpenSim's ground is x forward, y up, z right; ours is x forward, y left, z up
  (:data:`~srlvic.gait.signal.kinematics.OPENSIM_TO_WORLD`). The pelvis origin is moved to the midpoint
  of the hip joints (``pelvis_to_hip``, in the pelvis frame; default Gait2392's
  (−0.0707, −0.0661, 0) m) so the torso frame sits at hip-joint height, then the horizontal start
  is moved to x = y = 0 (the height above the floor is kept).
- Treadmill or overground: a pelvis that advances less than 0.2 m/s on average is on a treadmill;
  overground, the speed is the pelvis' mean forward speed.

**Force file** (``*_grf.mot``): vertical forces ``*_vy`` give heel strikes (threshold in
:mod:`srlvic.gait.signal.events`). Columns ``r_``/``_r``/``l_``/``_l`` name the side; OpenSim's example
naming (``ground_force_*`` and ``1_ground_force_*``) is right then left, and the assignment is
checked against the kinematics. Next to ``name_ik.mot``, ``name_grf.mot`` is used automatically.

**IMU orientations** (``.sto`` with ``DataType=Quaternion``): per sensor a ``w,x,y,z`` quaternion of
the sensor in an earth frame with z up (Xsens). With the calibration pose (the
``placement_orientations.sto`` row, or the first sample) as the standing posture where all joint
angles are zero, the rotation of each segment since the calibration is ``A_i = R_i(t)·R_i(0)ᵀ``.
The knees' relative rotations ``A_femurᵀ·A_tibia`` turn almost only about the lateral axis, so
their principal axis is the lateral axis ``u`` (sign: knee flexion mostly positive). Then
hip flexion = −rotvec(A_pelvisᵀ A_femur)·u, knee flexion = rotvec(A_femurᵀ A_tibia)·u,
ankle dorsiflexion = −rotvec(A_tibiaᵀ A_calcn)·u, and the torso pitch is the Z-Y-X pitch of the
pelvis sensor's rotation in the calibration body frame (x forward, y = u, z up), so heading
changes (turns) do not leak into it. Such a file has no translation (derived, see
:mod:`srlvic.gait.signal.assemble`), no events (detected from kinematics) and no speed (estimated from
the step length). Roll and yaw are dropped: the walk is treated as straight and planar.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from srlvic.errors import GaitFileError
from srlvic.gait.io.checks import (
    check_angle_units,
    check_range,
    drop_short_last_row,
    last_line_note,
    read_lines,
    refuse_duplicates,
    refuse_odd_rows,
    refuse_time_options,
)
from srlvic.gait.recording import GaitRecording, Provenance
from srlvic.gait.signal import events as ev
from srlvic.gait.signal.assemble import RawWalk, build_recording
from srlvic.gait.signal.filters import check_time
from srlvic.gait.signal.kinematics import (
    OPENSIM_TO_WORLD,
    opensim_pelvis_rotation,
    world_euler_from_opensim,
)
from srlvic.gait.signal.options import LoadOptions
from srlvic.units import deg2rad

Array = npt.NDArray[np.float64]

GAIT2392_PELVIS_TO_HIP = (-0.0707, -0.0661, 0.0)
"""Midpoint of Gait2392's hip joints in its pelvis frame (x fwd, y up, z right) [m]."""

OPENSIM_CITATION = "Delp et al. 2007, IEEE TBME 54:1940 (OpenSim); opensim-org/opensim-models"


def _provenance(path: Path) -> Provenance:
    return Provenance(
        source=path.name, license="CC BY 3.0 (OpenSim models)", citation=OPENSIM_CITATION
    )


def read_header(path: Path) -> tuple[dict[str, str], list[str], list[str]]:
    """Split an OpenSim table into header keys, column names and the data lines."""
    lines = read_lines(path, keep_blank=True)
    end = next((i for i, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise GaitFileError(path, "no 'endheader' line: not an OpenSim .mot/.sto table")
    header: dict[str, str] = {}
    for line in lines[:end]:
        if "=" in line:
            k, _, v = line.partition("=")
            header[k.strip().lower()] = v.strip()
    rest = [line for line in lines[end + 1 :] if line.strip()]
    if not rest:
        raise GaitFileError(path, "no column names after 'endheader'")
    names = [c.strip() for c in re.split(r"\t", rest[0].strip("\n"))]
    if len(names) < 2:
        names = rest[0].split()
    if len(rest) < 2:
        raise GaitFileError(path, "no data rows after the column names")
    return header, names, rest[1:]


def _first_data_row(path: Path) -> int:
    """File row number (1-based) of the first data line (for messages)."""
    lines = read_lines(path, keep_blank=True)
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    names = next(i for i in range(end + 1, len(lines)) if lines[i].strip())
    return names + 2


def _numeric(path: Path, names: list[str], rows: list[str]) -> tuple[Array, str | None]:
    """The numbers of the data lines, and a note if a cut-short last row was dropped."""
    split = []
    for line in rows:
        cells = line.split("\t") if "\t" in line else line.split()
        split.append(cells if "\t" in line else [c for c in cells if c.strip() != ""])
    split, note = drop_short_last_row(path, split, len(names))
    refuse_odd_rows(path, split, len(names), _first_data_row(path))
    if note is None:
        note = last_line_note(path)
    data = []
    for k, cells in enumerate(split):
        if len(cells) < len(names):
            cells = cells + [""] * (len(names) - len(cells))
        try:
            data.append(
                [
                    float(c) if c.strip() not in ("", "nan", "NaN") else np.nan
                    for c in cells[: len(names)]
                ]
            )
        except ValueError:
            raise GaitFileError(
                path, f"row {k + 1} after the column names is not numeric"
            ) from None
    return np.asarray(data, dtype=float), note


def coordinate_name(column: str) -> str:
    """``/jointset/hip_r/hip_flexion_r/value`` → ``hip_flexion_r``; other names unchanged."""
    c = column.strip()
    if c.startswith("/"):
        parts = [p for p in c.split("/") if p]
        if len(parts) >= 2 and parts[-1] in ("value", "speed", "acceleration"):
            return parts[-2] if parts[-1] == "value" else f"{parts[-2]}/{parts[-1]}"
        return parts[-1] if parts else c
    return c


def _is_degrees(path: Path, header: dict[str, str]) -> bool | None:
    v = header.get("indegrees")
    if v is None:
        return None
    if v.lower() in ("yes", "true", "1"):
        return True
    if v.lower() in ("no", "false", "0"):
        return False
    raise GaitFileError(path, f"inDegrees={v!r} in the header: expected yes or no")


READ_COORDINATES = frozenset(
    [f"{c}_{s}" for c in ("hip_flexion", "knee_angle", "ankle_angle") for s in "rl"]
    + [f"pelvis_{a}" for a in ("tilt", "list", "rotation", "tx", "ty", "tz")]
    + ["lumbar_extension"]
)
"""Coordinates :func:`load_opensim` reads (besides time)."""


def _columns(path: Path) -> tuple[dict[str, str], dict[str, Array], Array, list[str]]:
    """Header, columns by coordinate name, time, and notes on what was dropped."""
    header, names, rows = read_header(path)
    if any("," in c for c in rows[0].split("\t")[1:2]):
        raise GaitFileError(path, "holds quaternions (an IMU orientations file), not coordinates")
    data, note = _numeric(path, names, rows)
    coords = [coordinate_name(n) for n in names]
    used = [
        n
        for n in dict.fromkeys(coords)
        if n.lower() == "time" or n in READ_COORDINATES or n.lower().endswith(("_vy", "force_y"))
    ]
    refuse_duplicates(path, coords, used)
    cols = {c: data[:, i] for i, c in enumerate(coords)}
    tname = next((n for n in cols if n.lower() == "time"), None)
    if tname is None:
        raise GaitFileError(path, f"no 'time' column (found: {', '.join(list(cols)[:12])})")
    t = check_time(cols.pop(tname), path)
    return header, cols, t, [note] if note else []


def load_grf_events(path: str | Path) -> tuple[dict[str, Array], tuple[float, float]]:
    """Heel strikes per side from an OpenSim ground-reaction-force file.

    Returns:
        ``({"right": times, "left": times}, (t_first, t_last))`` [s], sides as named in the file
        (OpenSim's example naming ``ground_force_*`` = right, ``1_ground_force_*`` = left).
    """
    path = Path(path)
    _, cols, t, _ = _columns(path)
    vy = [n for n in cols if n.lower().endswith("_vy") or n.lower().endswith("force_y")]
    if not vy:
        raise GaitFileError(
            path, f"no vertical force column (*_vy) found (found: {', '.join(list(cols)[:12])})"
        )
    out: dict[str, Array] = {}
    unnamed = []
    for n in vy:
        low = n.lower()
        if re.search(r"(^|_)r(_|$)|right", low):
            out["right"] = ev.heel_strikes_from_grf(t, cols[n])
        elif re.search(r"(^|_)l(_|$)|left", low):
            out["left"] = ev.heel_strikes_from_grf(t, cols[n])
        else:
            unnamed.append(n)
    if unnamed and len(out) < 2:
        unnamed.sort(key=lambda s: (s[0].isdigit(), s))  # ground_force_vy before 1_ground_force_vy
        for side, n in zip([s for s in ("right", "left") if s not in out], unnamed, strict=False):
            out[side] = ev.heel_strikes_from_grf(t, cols[n])
    return out, (float(t[0]), float(t[-1]))


def _check_event_sides(
    events: dict[str, Array], kin: dict[str, Array]
) -> tuple[dict[str, Array], bool]:
    """Swap the force file's sides if the kinematic heel strikes match the swapped pairing better."""
    if set(events) != {"left", "right"} or set(kin) != {"left", "right"}:
        return events, False

    def cost(a: Array, b: Array) -> float:
        if a.size == 0 or b.size == 0:
            return np.inf
        return float(np.median(np.min(np.abs(a[:, None] - b[None, :]), axis=1)))

    same = cost(events["left"], kin["left"]) + cost(events["right"], kin["right"])
    swapped = cost(events["left"], kin["right"]) + cost(events["right"], kin["left"])
    if swapped < 0.5 * same:
        return {"left": events["right"], "right": events["left"]}, True
    return events, False


def load_opensim(
    path: str | Path,
    options: LoadOptions | None = None,
    events: str | Path | None = "auto",
    knee_sign: str | int = "auto",
    pelvis_to_hip: Sequence[float] = GAIT2392_PELVIS_TO_HIP,
) -> GaitRecording:
    """Load an OpenSim coordinates file (IK ``.mot`` or Moco ``.sto``) as a :class:`GaitRecording`.

    Args:
        path: the file.
        options: the shared options (:class:`~srlvic.gait.signal.options.LoadOptions`); its
            ``speed`` (default: from the pelvis, or the step length on a treadmill) and
            ``treadmill`` override what the file shows; ``rate`` and ``stride_time`` do not
            apply (the file has its own time).
        events: a force file for heel strikes; ``"auto"`` uses ``<name>_grf.mot`` beside an
            ``<name>_ik.mot`` when it exists; ``None`` detects them from kinematics.
        knee_sign: ``"auto"``, ``1`` (flexion positive, Rajagopal) or ``-1`` (Gait2392).
        pelvis_to_hip: hip-joint midpoint in the pelvis frame [m] (OpenSim axes).
    """
    path = Path(path)
    opts = options if options is not None else LoadOptions()
    refuse_time_options(path, opts, "an OpenSim table")
    header, cols, t, notes = _columns(path)
    if any(n.endswith("_vy") for n in cols) and not any(n.startswith("hip_flexion") for n in cols):
        raise GaitFileError(
            path,
            "holds ground reaction forces, not joint angles: pass it as the events file of an IK "
            "file (load_opensim(ik, events=...)) or read it with load_grf_events",
        )
    deg = _degrees(path, header, cols, notes)

    def ang(name: str) -> Array:
        v = np.asarray(cols[name], dtype=float)
        return deg2rad(v) if deg else v

    angles = _leg_angles(path, cols, ang, deg, knee_sign, notes)
    _check_trunk(path, cols, ang, deg)
    euler, pos, v, tm = _pelvis(cols, ang, t, opts, pelvis_to_hip, notes)
    raw = RawWalk(
        path=path,
        t=t,
        angles=angles,
        provenance=_provenance(path),
        pelvis_euler=euler,
        lumbar=-ang("lumbar_extension") if "lumbar_extension" in cols else None,
        pelvis_pos=pos,
        speed=v,
        treadmill=tm,
        notes=notes,
    )
    _attach_grf_events(raw, path, events)
    return build_recording(raw, opts)


TRUNK_ANGLE_LIMIT = {"pelvis_rotation": 20.0 * math.pi}
"""Largest pelvis or lumbar angle that a walk can hold [rad]: ±π, but the heading
(``pelvis_rotation``) of a walk that turns may wind up (ten turns)."""
PELVIS_POSITION_LIMIT = 1.0e4
"""Largest pelvis coordinate that a walk can hold [m]."""


def _check_trunk(
    path: Path, cols: dict[str, Array], ang: Callable[[str], Array], deg: bool
) -> None:
    """The pelvis and lumbar angles and the pelvis position are plausible."""
    unit = "degrees" if deg else "radians"
    for name in ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "lumbar_extension"):
        if name not in cols:
            continue
        limit = TRUNK_ANGLE_LIMIT.get(name)
        if limit is None:
            check_angle_units(path, name, ang(name), unit, swings=False)
        else:
            scale = math.degrees(1.0) if deg else 1.0
            check_range(path, name, cols[name], limit * scale, unit[:3], "a heading")
    for name in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
        if name in cols:
            check_range(path, name, cols[name], PELVIS_POSITION_LIMIT, "m", "a pelvis position")


def _degrees(path: Path, header: dict[str, str], cols: dict[str, Array], notes: list[str]) -> bool:
    """Whether the angles are in degrees: the header's ``inDegrees``, else their size."""
    needed = [f"hip_flexion_{s}" for s in ("r", "l")] + [f"knee_angle_{s}" for s in ("r", "l")]
    have = [n for n in needed if n in cols]
    if not any(n.startswith("hip") for n in have):
        raise GaitFileError(
            path,
            f"no hip_flexion_r/l or knee_angle_r/l column (found: {', '.join(list(cols)[:16])})",
        )
    deg = _is_degrees(path, header)
    if deg is None:
        big = max(float(np.nanmax(np.abs(cols[n]))) for n in have)
        deg = big > 2.0 * np.pi
        notes.append(
            f"no inDegrees in the header: angles taken as {'degrees' if deg else 'radians'}"
        )
    return deg


def _leg_angles(
    path: Path,
    cols: dict[str, Array],
    ang: Callable[[str], Array],
    deg: bool,
    knee_sign: str | int,
    notes: list[str],
) -> dict[str, Array]:
    """Hip, knee and ankle of each leg [rad], the knee signed flexion +, units checked."""
    angles: dict[str, Array] = {}
    for s, side in {"l": "left", "r": "right"}.items():
        for joint, coord in (
            ("hip", "hip_flexion"),
            ("knee", "knee_angle"),
            ("ankle", "ankle_angle"),
        ):
            if f"{coord}_{s}" in cols:
                angles[f"{side}_{joint}"] = ang(f"{coord}_{s}")
    knees = [angles[k] for k in ("left_knee", "right_knee") if k in angles]
    if knee_sign == "auto":
        sign = -1 if knees and float(np.nanmedian(np.concatenate(knees))) < 0 else 1
        if sign < 0:
            notes.append("knee_angle is negative in flexion (Gait2392 convention): sign flipped")
    elif knee_sign in (1, -1, "1", "-1"):
        sign = int(knee_sign)
    else:
        raise ValueError(f"knee_sign = {knee_sign!r}: must be 'auto', 1 or -1")
    for k in ("left_knee", "right_knee"):
        if k in angles:
            angles[k] = sign * angles[k]
    unit = "degrees" if deg else "radians"
    for k, vals in angles.items():
        check_angle_units(path, k, vals, unit)
    return angles


def _pelvis(
    cols: dict[str, Array],
    ang: Callable[[str], Array],
    t: Array,
    opts: LoadOptions,
    pelvis_to_hip: Sequence[float],
    notes: list[str],
) -> tuple[dict[str, Array], Array | None, float | None, bool | None]:
    """Pelvis angles (world Z-Y-X), position (hip-joint midpoint, world axes), speed, treadmill."""
    euler: dict[str, Array] = {}
    rotations = all(f"pelvis_{a}" in cols for a in ("tilt", "list", "rotation"))
    if rotations:
        e = world_euler_from_opensim(ang("pelvis_tilt"), ang("pelvis_list"), ang("pelvis_rotation"))
        euler = {"roll": e[:, 0], "pitch": e[:, 1], "yaw": e[:, 2]}
    elif "pelvis_tilt" in cols:
        euler = {"pitch": -ang("pelvis_tilt")}
    tm, v = opts.treadmill, opts.speed
    if not all(f"pelvis_t{a}" in cols for a in "xyz"):
        return euler, None, v, tm
    p_os = np.column_stack([cols["pelvis_tx"], cols["pelvis_ty"], cols["pelvis_tz"]])
    if rotations:
        r_os = opensim_pelvis_rotation(
            ang("pelvis_tilt"), ang("pelvis_list"), ang("pelvis_rotation")
        )
        p_os = p_os + np.einsum("nij,j->ni", r_os, np.asarray(pelvis_to_hip, dtype=float))
    pos = p_os @ OPENSIM_TO_WORLD.T
    known = np.flatnonzero(np.isfinite(pos[:, 0]))  # a missing cell is a gap, not the speed
    i0, i1 = (int(known[0]), int(known[-1])) if known.size else (0, 0)
    dur = float(t[i1] - t[i0])
    mean_v = float((pos[i1, 0] - pos[i0, 0]) / dur) if dur > 0 else 0.0
    if tm is None:
        tm = abs(mean_v) < 0.2
    if v is None and not tm:
        v = abs(mean_v)
    notes.append(
        f"pelvis translation recorded ({'treadmill' if tm else 'overground'}: mean forward "
        f"speed {mean_v:.2f} m/s)"
    )
    return euler, pos, v, tm


def _attach_grf_events(raw: RawWalk, path: Path, events: str | Path | None) -> None:
    """Heel strikes from the force file (``"auto"``: ``<name>_grf.mot`` beside ``<name>_ik.mot``),
    their sides checked against kinematic detection."""
    ev_path: Path | None = None
    if events == "auto":
        m = re.match(r"(.*)_ik$", path.stem)
        cand = path.with_name(f"{m.group(1)}_grf.mot") if m else None
        ev_path = cand if cand is not None and cand.exists() else None
    elif events is not None:
        ev_path = Path(events)
    if ev_path is None:
        return
    strikes, cover = load_grf_events(ev_path)
    kin = {
        side: ev.heel_strikes_from_kinematics(
            raw.t, raw.angles[f"{side}_hip"], raw.angles[f"{side}_knee"]
        )
        for side in ("left", "right")
        if f"{side}_hip" in raw.angles and f"{side}_knee" in raw.angles
    }
    strikes, swapped = _check_event_sides(strikes, kin)
    raw.events = strikes
    raw.events_cover = cover
    raw.events_source = (
        f"vertical GRF in {ev_path.name} ({cover[0]:.2f}–{cover[1]:.2f} s), kinematics elsewhere"
    )
    if swapped:
        raw.notes.append(f"{ev_path.name}: force sides swapped to match the kinematics")


# ---------------------------------------------------------------- IMU orientations


def read_imu_orientations(path: str | Path) -> tuple[Array, dict[str, Rotation]]:
    """Times [s] and per-sensor orientations (sensor → earth) of an OpenSim quaternion table."""
    path = Path(path)
    header, names, rows = read_header(path)
    if header.get("datatype", "").lower() not in ("quaternion", ""):
        raise GaitFileError(path, f"DataType={header.get('datatype')!r}: expected Quaternion")
    t_list: list[float] = []
    quats: dict[str, list[list[float]]] = {n: [] for n in names[1:]}
    for k, line in enumerate(rows):
        cells = line.split("\t")
        if len(cells) < len(names):
            raise GaitFileError(path, f"row {k + 1} has {len(cells)} cells, expected {len(names)}")
        try:
            t_list.append(float(cells[0]))
            for n, c in zip(names[1:], cells[1:], strict=False):
                w, x, y, z = (float(v) for v in c.split(","))
                quats[n].append([x, y, z, w])
        except ValueError:
            raise GaitFileError(path, f"row {k + 1}: cells must be 'w,x,y,z' quaternions") from None
    t = np.asarray(t_list)
    if t.shape[0] > 1:
        t = check_time(t, path)
    rots = {}
    for n, q in quats.items():
        arr = np.asarray(q)
        norm = np.linalg.norm(arr, axis=1)
        if np.any(~np.isfinite(norm)) or np.any(norm < 1e-6):
            raise GaitFileError(path, f"column {n!r} holds a zero or non-numeric quaternion")
        rots[n] = Rotation.from_quat(arr / norm[:, None])
    return t, rots


def _sensor(rots: dict[str, Rotation], seg: str) -> str | None:
    for n in rots:
        if n.lower().startswith(seg):
            return n
    return None


_IMU_SEGMENTS = ("pelvis", "femur_r", "femur_l", "tibia_r", "tibia_l", "calcn_r", "calcn_l")
"""The segments read from an IMU orientations table (the calcn sensors are optional)."""


def _calibration_pose(
    rots: dict[str, Rotation], calibration: str | Path | None
) -> dict[str, Rotation]:
    """Per sensor, its standing orientation: the calibration file's row, or the walk's first."""
    if calibration is not None:
        _, cal_rots = read_imu_orientations(calibration)
        return {n: r[0] for n, r in cal_rots.items()}
    return {n: r[0] for n, r in rots.items()}


def _segment_sensors(path: Path, rots: dict[str, Rotation]) -> dict[str, str]:
    """Segment → sensor column; refuses a file without the pelvis or without a whole leg."""
    seg = {}
    for name in _IMU_SEGMENTS:
        s = _sensor(rots, name)
        if s is not None:
            seg[name] = s
    missing = [n for n in ("pelvis", "femur_r", "femur_l", "tibia_r", "tibia_l") if n not in seg]
    if "pelvis" in missing or (
        ("femur_l" in missing or "tibia_l" in missing)
        and ("femur_r" in missing or "tibia_r" in missing)
    ):
        raise GaitFileError(path, f"missing sensors {missing} (found: {', '.join(rots)})")
    return seg


def _since_calibration(
    rots: dict[str, Rotation],
    cal: dict[str, Rotation],
    seg: dict[str, str],
    cal_path: str | Path,
) -> dict[str, Rotation]:
    """Per segment, its rotation since the calibration pose ``A_i = R_i(t)·R_i(0)ᵀ``."""
    for n in seg.values():
        if n not in cal:
            raise GaitFileError(cal_path, f"calibration has no sensor {n!r}")
    return {k: rots[n] * cal[n].inv() for k, n in seg.items()}


def _rel(A: dict[str, Rotation], a: str, b: str) -> Array:
    """Rotation vectors of segment ``b`` relative to segment ``a``."""
    return np.asarray((A[a].inv() * A[b]).as_rotvec())


def _vertical(vertical: int) -> Array:
    """The unit vector along the earth frame's vertical axis."""
    up = np.zeros(3)
    up[vertical] = 1.0
    return up


def _knee_axis(path: Path, A: dict[str, Rotation], vertical: int) -> Array:
    """The knees' principal (lateral) axis ``u``, signed for mostly positive knee flexion;
    refused if it is not horizontal."""
    knee_rv = [
        _rel(A, f"femur_{s}", f"tibia_{s}")
        for s in ("r", "l")
        if f"femur_{s}" in A and f"tibia_{s}" in A
    ]
    allk = np.vstack(knee_rv)
    _, _, vt = np.linalg.svd(allk, full_matrices=False)
    u = vt[0]
    if float(np.mean(allk @ u)) < 0:
        u = -u
    up = _vertical(vertical)
    if abs(float(u @ up)) > 0.35:
        raise GaitFileError(
            path,
            f"the knees' flexion axis is not horizontal (component {float(u @ up):.2f} along the "
            f"vertical axis {'xyz'[vertical]}): wrong vertical axis?",
        )
    return np.asarray(u)


def _joint_angles(A: dict[str, Rotation], u: Array) -> dict[str, Array]:
    """Hip, knee (and ankle) flexion of each leg with both thigh and shank sensors [rad]."""
    angles: dict[str, Array] = {}
    for s, side in (("l", "left"), ("r", "right")):
        if f"femur_{s}" in A and f"tibia_{s}" in A:
            angles[f"{side}_hip"] = -_rel(A, "pelvis", f"femur_{s}") @ u
            angles[f"{side}_knee"] = _rel(A, f"femur_{s}", f"tibia_{s}") @ u
            if f"calcn_{s}" in A:
                angles[f"{side}_ankle"] = -_rel(A, f"tibia_{s}", f"calcn_{s}") @ u
    return angles


def _torso_pitch(pelvis: Rotation, u: Array, vertical: int) -> Array:
    """Z-Y-X pitch of the pelvis sensor's rotation in the calibration body frame (x forward,
    y = u, z up) [rad]."""
    up = _vertical(vertical)
    uh = u - (u @ up) * up
    uh /= np.linalg.norm(uh)
    fwd = np.cross(uh, up)
    body = np.column_stack([fwd, uh, up])  # calibration body frame in earth axes
    m = Rotation.from_matrix(body.T) * pelvis * Rotation.from_matrix(body)
    e = np.asarray(m.as_euler("ZYX"))
    return np.asarray(e[:, 1])


def load_imu_orientations(
    path: str | Path,
    options: LoadOptions | None = None,
    calibration: str | Path | None = None,
    vertical: int = 2,
) -> GaitRecording:
    """Joint angles and torso pitch from IMU segment orientations (see the module docstring).

    Args:
        path: the orientations ``.sto`` (``DataType=Quaternion``) with pelvis, femur_r/l,
            tibia_r/l (and optionally calcn_r/l, torso) sensors.
        options: the shared options; ``treadmill`` defaults to false (overground).
        calibration: a one-row file with the standing calibration pose (default: the first row).
        vertical: index of the earth frame's vertical axis (2 = z, Xsens; 1 = y).
    """
    path = Path(path)
    opts = options if options is not None else LoadOptions()
    refuse_time_options(path, opts, "an IMU orientations table")
    t, rots = read_imu_orientations(path)
    if t.shape[0] < 2:
        raise GaitFileError(path, "holds a single pose (a calibration file), not a walk")
    cal = _calibration_pose(rots, calibration)
    seg = _segment_sensors(path, rots)
    A = _since_calibration(rots, cal, seg, calibration or path)
    u = _knee_axis(path, A, vertical)
    angles = _joint_angles(A, u)
    pitch = _torso_pitch(A["pelvis"], u, vertical)
    for k, vals in angles.items():
        check_angle_units(path, k, vals, "radians")
    raw = RawWalk(
        path=path,
        t=t,
        angles=angles,
        provenance=_provenance(path),
        pelvis_euler={"pitch": pitch},
        treadmill=False if opts.treadmill is None else opts.treadmill,
        notes=[
            "joint angles from relative IMU orientations about the knees' principal axis "
            f"(calibration pose: {'file ' + Path(calibration).name if calibration else 'first row'})",
            "roll and yaw dropped (walk treated as straight and planar)",
        ],
    )
    return build_recording(raw, opts)


__all__ = [
    "GAIT2392_PELVIS_TO_HIP",
    "READ_COORDINATES",
    "coordinate_name",
    "load_grf_events",
    "load_imu_orientations",
    "load_opensim",
    "read_header",
    "read_imu_orientations",
]
