"""RSG-IPGN phase source: a small MLP that names the gait phase, run compiled inside the tick.

The network (paper Fig. NNmodel) maps the features of a tick (:mod:`srlvic.learn.features`) to
one of SW / CM / ST; the controller turns the label into an impedance level, smooths it with the
sigmoid schedule and checks it with the stability guard (label → level → schedule → guard).

Model file (NumPy ``.npz``, read with ``allow_pickle=False``; written by ``srlvic train``):

=====================  ===================================================================
key                    content
=====================  ===================================================================
``format``             ``"srlvic-rsg-ipgn"``
``version``            file-format version (:data:`MODEL_VERSION`)
``feature_schema``     feature layout identifier (:data:`~srlvic.learn.features.FEATURE_SCHEMA`)
``feature_names``      input names in order (checked against the layout)
``lags``               force-history lags [ticks]; ``rate_ticks``; ``dt`` [s]
``input_mean``         input normalisation: ``x_n = (x − input_mean) / input_scale``
``input_scale``        (both required: a file without them is refused)
``W0, b0, W1, b1 …``   dense layers, ``W`` of shape (out, in); hidden activation ``activation``
``classes``            output classes in order (``SW``, ``CM``, ``ST``)
``min_dwell``          ticks a new label must persist before it is taken (0: off)
``metadata``           JSON: training settings, data summary, held-out metrics, phase rule
=====================  ===================================================================

Inference folds the normalisation into the first layer once at load. The tick runs one compiled
kernel (:func:`srlvic.learn._kernels.network_tick`: feature push, forward pass, label, dwell) on
preallocated buffers (issue 7); ``backend="numpy"`` runs the reference path instead —
:class:`~srlvic.learn.features.FeatureExtractor` and :class:`MLP`, each layer with
``np.dot(W, x, out=h)`` into preallocated buffers. Both give the same features and labels, the
same logits to rounding, and allocate nothing per tick.
"""

from __future__ import annotations

import json
import math
import warnings
import zipfile
import zlib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from srlvic.control.phase import PhaseRuleParams
from srlvic.control.types import Measurement, Phase, Reference
from srlvic.errors import ModelFileError
from srlvic.learn import _kernels
from srlvic.learn.features import FEATURE_SCHEMA, FeatureExtractor, FeatureLayout

Array = npt.NDArray[np.float64]

MODEL_FORMAT = "srlvic-rsg-ipgn"
"""Value of the ``format`` key of a model file."""
MODEL_VERSION = 1
"""File-format version written and read by this code."""
CLASSES: tuple[str, ...] = tuple(p.name for p in Phase)
"""Output classes in order: SW, CM, ST."""
DEFAULT_MODEL = "rsg_ipgn_default.npz"
"""File name of the model shipped in ``srlvic/data``."""
ACTIVATIONS = ("relu", "tanh")
BACKENDS = ("numba", "numpy")
"""Inference paths of :class:`NetworkPhaseSource`: compiled kernel (default), NumPy reference."""
network_tick = _kernels.network_tick
"""The compiled tick (:func:`srlvic.learn._kernels.network_tick`) on the arrays of
:meth:`NetworkPhaseSource.kernel_arrays`, for compiled loops (:mod:`srlvic.sim.compiled`)."""


@dataclass
class ModelFile:
    """Contents of a model file."""

    layout: FeatureLayout
    weights: list[tuple[Array, Array]]
    """Dense layers ``(W, b)``, ``W`` of shape (out, in)."""
    input_mean: Array
    input_scale: Array
    activation: str = "relu"
    min_dwell: int = 0
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def hidden(self) -> tuple[int, ...]:
        """Widths of the hidden layers."""
        return tuple(int(W.shape[0]) for W, _ in self.weights[:-1])


def default_model_path() -> Path:
    """Path of the model shipped with the package (it may be absent in a source tree)."""
    return Path(str(resources.files("srlvic") / "data" / DEFAULT_MODEL))


def model_path(path: str | Path | None) -> Path:
    """The model file ``path`` names (``None``: the shipped default).

    Raises:
        ModelFileError: ``None`` and the default model is not installed.
    """
    if path is not None:
        return Path(path)
    p = default_model_path()
    if not p.exists():
        raise ModelFileError(
            f"{p}: the default RSG-IPGN model is not installed (train one with "
            "`srlvic train` and set controller.network to its path)"
        )
    return p


def save_model(path: str | Path, model: ModelFile) -> Path:
    """Write ``model`` to ``path`` (``.npz``), atomically (temporary file renamed)."""
    path = Path(path)
    arrays: dict[str, Any] = {
        "format": np.array(MODEL_FORMAT),
        "version": np.array(MODEL_VERSION, dtype=np.int64),
        "feature_schema": np.array(model.layout.schema),
        "feature_names": np.array(model.layout.names),
        "lags": np.array(model.layout.lags, dtype=np.int64),
        "rate_ticks": np.array(model.layout.rate_ticks, dtype=np.int64),
        "dt": np.array(model.layout.dt, dtype=np.float64),
        "input_mean": np.asarray(model.input_mean, dtype=np.float64),
        "input_scale": np.asarray(model.input_scale, dtype=np.float64),
        "n_layers": np.array(len(model.weights), dtype=np.int64),
        "activation": np.array(model.activation),
        "classes": np.array(CLASSES),
        "min_dwell": np.array(int(model.min_dwell), dtype=np.int64),
        "metadata": np.array(json.dumps(model.metadata, sort_keys=True)),
    }
    for i, (W, b) in enumerate(model.weights):
        arrays[f"W{i}"] = np.asarray(W, dtype=np.float64)
        arrays[f"b{i}"] = np.asarray(b, dtype=np.float64)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    with tmp.open("wb") as fh:
        np.savez_compressed(fh, **arrays)
    tmp.replace(path)
    return path


def _scalar(z: Any, key: str, path: Path, kind: type) -> Any:
    if key not in z.files:
        raise ModelFileError(f"{path}: not an RSG-IPGN model file (no '{key}' entry)")
    a = z[key]
    if a.shape != ():
        raise ModelFileError(f"{path}: entry '{key}' should be a single value, has shape {a.shape}")
    try:
        return kind(a.item())
    except (TypeError, ValueError):
        raise ModelFileError(
            f"{path}: entry '{key}' = {a.item()!r} is not a {kind.__name__}"
        ) from None


def load_model(path: str | Path) -> ModelFile:
    """Read and check a model file.

    Raises:
        ModelFileError: the file is missing, unreadable or truncated, is not an RSG-IPGN model,
            has another format version or feature layout, lacks its input normalisation, or has
            inconsistent or non-finite weights.
    """
    path = Path(path)
    if not path.exists():
        raise ModelFileError(f"{path}: no such model file")
    if path.is_dir():
        raise ModelFileError(f"{path}: is a directory, not a model file")
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ModelFileError(
                f"{path}: not an RSG-IPGN model file (a single array, not an .npz)"
            )
        with z:
            return _read(z, path)
    except ModelFileError:
        raise
    except (
        zipfile.BadZipFile,
        zlib.error,
        EOFError,
        OSError,
        ValueError,
        KeyError,
        NotImplementedError,
        OverflowError,
        TypeError,
    ) as exc:  # (zlib.error: a damaged compressed entry; NotImplementedError: a zip method)
        raise ModelFileError(
            f"{path}: cannot read the model file (truncated or not a .npz written by srlvic "
            f"train: {type(exc).__name__}: {exc})"
        ) from None


def _read(z: Any, path: Path) -> ModelFile:
    """Check and read the entries of an open model file (the first problem found is raised)."""
    _check_identity(z, path)
    _check_normalisation_present(z, path)
    layout = _read_layout(z, path)
    mean, scale = _read_normalisation(z, path, layout.n_features)
    _check_classes(z, path)
    weights = _read_layers(z, path, layout.n_features)
    activation = _read_activation(z, path)
    min_dwell = _scalar(z, "min_dwell", path, int) if "min_dwell" in z.files else 0
    meta = _read_metadata(z, path)
    return ModelFile(
        layout=layout,
        weights=weights,
        input_mean=mean,
        input_scale=scale,
        activation=activation,
        min_dwell=max(0, min_dwell),
        metadata=meta,
    )


def _check_identity(z: Any, path: Path) -> None:
    """Refuse a file of another format, format version or feature layout identifier."""
    fmt = _scalar(z, "format", path, str)
    if fmt != MODEL_FORMAT:
        raise ModelFileError(f"{path}: format {fmt!r}, expected {MODEL_FORMAT!r}")
    version = _scalar(z, "version", path, int)
    if version != MODEL_VERSION:
        raise ModelFileError(
            f"{path}: model file version {version}, this srlvic reads version {MODEL_VERSION} "
            "(retrain with `srlvic train`)"
        )
    schema = _scalar(z, "feature_schema", path, str)
    if schema != FEATURE_SCHEMA:
        raise ModelFileError(
            f"{path}: feature layout {schema!r}, this srlvic computes {FEATURE_SCHEMA!r} "
            "(retrain with `srlvic train`)"
        )


def _check_normalisation_present(z: Any, path: Path) -> None:
    """Refuse a file without ``input_mean`` or ``input_scale``."""
    for key in ("input_mean", "input_scale"):
        if key not in z.files:
            raise ModelFileError(
                f"{path}: no input normalisation ('{key}' missing): refusing a model whose "
                "inputs would be used unnormalised"
            )


def _check_lags(z: Any, path: Path) -> None:
    """Refuse ``lags`` that are not whole numbers of ticks (a missing entry is left to the layout)."""
    if "lags" not in z.files:
        return
    raw = np.asarray(z["lags"])
    whole = raw.dtype.kind in "iu" or (
        raw.dtype.kind == "f" and bool(np.all(np.isfinite(raw) & (raw == np.round(raw))))
    )
    if not whole or raw.size == 0 or np.any(np.abs(raw) > 1e6):
        shown = np.array2string(raw.ravel()[:6], separator=", ").replace("\n", "")
        raise ModelFileError(
            f"{path}: entry 'lags' should hold whole numbers of ticks (dtype {raw.dtype}, "
            f"{raw.size} values starting {shown})"
        )


def _read_layout(z: Any, path: Path) -> FeatureLayout:
    """The feature layout (lags, rate, time step), checked against the stored feature names."""
    _check_lags(z, path)
    try:
        layout = FeatureLayout(
            lags=tuple(int(v) for v in np.asarray(z["lags"]).ravel()),
            rate_ticks=_scalar(z, "rate_ticks", path, int),
            dt=_scalar(z, "dt", path, float),
        )
    except KeyError:
        raise ModelFileError(f"{path}: no 'lags' entry (feature layout incomplete)") from None
    except ValueError as exc:
        raise ModelFileError(f"{path}: feature layout not valid ({exc})") from None
    names = tuple(str(v) for v in np.asarray(z["feature_names"]).ravel())
    if names != layout.names:
        raise ModelFileError(
            f"{path}: feature names do not match the layout {FEATURE_SCHEMA} with lags "
            f"{list(layout.lags)} ({len(names)} names, {layout.n_features} expected)"
        )
    return layout


def _read_normalisation(z: Any, path: Path, n_in: int) -> tuple[Array, Array]:
    """``input_mean`` and ``input_scale``: ``n_in`` finite values each, the scales positive."""
    mean = np.asarray(z["input_mean"], dtype=np.float64)
    scale = np.asarray(z["input_scale"], dtype=np.float64)
    if mean.shape != (n_in,) or scale.shape != (n_in,):
        raise ModelFileError(
            f"{path}: input normalisation of shape {mean.shape}/{scale.shape}, expected ({n_in},)"
        )
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(scale)) and np.all(scale > 0)):
        raise ModelFileError(f"{path}: input normalisation not finite or scale not positive")
    return mean, scale


def _check_classes(z: Any, path: Path) -> None:
    """Refuse output classes other than :data:`CLASSES` in order."""
    classes = tuple(str(v) for v in np.asarray(z["classes"]).ravel())
    if classes != CLASSES:
        raise ModelFileError(f"{path}: classes {classes}, expected {CLASSES}")


def _read_layers(z: Any, path: Path, n_in: int) -> list[tuple[Array, Array]]:
    """The dense layers ``(W, b)``, chained from ``n_in`` inputs to one output per class."""
    n_layers = _scalar(z, "n_layers", path, int)
    if n_layers < 1:
        raise ModelFileError(f"{path}: n_layers = {n_layers}: at least one layer is needed")
    weights: list[tuple[Array, Array]] = []
    width = n_in
    for i in range(n_layers):
        W, b = _read_layer(z, path, i, width)
        weights.append((W, b))
        width = W.shape[0]
    if width != len(CLASSES):
        raise ModelFileError(f"{path}: {width} outputs, expected {len(CLASSES)}")
    return weights


def _read_layer(z: Any, path: Path, i: int, width: int) -> tuple[Array, Array]:
    """Layer ``i``: ``W`` of shape (out, ``width``) and ``b`` of shape (out,), all finite."""
    if f"W{i}" not in z.files or f"b{i}" not in z.files:
        raise ModelFileError(f"{path}: layer {i} missing (W{i}/b{i})")
    W = np.asarray(z[f"W{i}"], dtype=np.float64)
    b = np.asarray(z[f"b{i}"], dtype=np.float64)
    if W.ndim != 2 or W.shape[1] != width or b.shape != (W.shape[0],):
        raise ModelFileError(
            f"{path}: layer {i} has W {W.shape}, b {b.shape}; expected W (·, {width})"
        )
    if not (np.all(np.isfinite(W)) and np.all(np.isfinite(b))):
        raise ModelFileError(f"{path}: layer {i} has non-finite weights")
    return W, b


def _read_activation(z: Any, path: Path) -> str:
    """The hidden activation, one of :data:`ACTIVATIONS`."""
    activation: str = _scalar(z, "activation", path, str)
    if activation not in ACTIVATIONS:
        raise ModelFileError(f"{path}: activation {activation!r}, expected one of {ACTIVATIONS}")
    return activation


def _read_metadata(z: Any, path: Path) -> dict[str, Any]:
    """The JSON metadata (empty when the file has none)."""
    if "metadata" not in z.files:
        return {}
    try:
        meta: dict[str, Any] = json.loads(str(z["metadata"].item()))
    except (json.JSONDecodeError, ValueError):
        raise ModelFileError(f"{path}: metadata is not valid JSON") from None
    return meta


class MLP:
    """NumPy forward pass of a model, normalisation folded into the first layer."""

    def __init__(self, model: ModelFile) -> None:
        W0, b0 = model.weights[0]
        inv = 1.0 / model.input_scale
        W0f = W0 * inv[None, :]
        b0f = b0 - W0f @ model.input_mean
        self.layers: list[tuple[Array, Array]] = [
            (np.ascontiguousarray(W0f), b0f.copy()),
            *((np.ascontiguousarray(W), b.copy()) for W, b in model.weights[1:]),
        ]
        self.relu = model.activation == "relu"
        self._h = [np.zeros(W.shape[0]) for W, _ in self.layers]

    def logits_into(self, x: Array) -> Array:
        """Output logits for one feature vector (a buffer owned by the MLP)."""
        h_in = x
        last = len(self.layers) - 1
        for i, (W, b) in enumerate(self.layers):
            h = self._h[i]
            np.dot(W, h_in, out=h)
            np.add(h, b, out=h)
            if i < last:
                if self.relu:
                    np.maximum(h, 0.0, out=h)
                else:
                    np.tanh(h, out=h)
            h_in = h
        return h_in

    def predict(self, X: Array, batch: int = 65536) -> npt.NDArray[np.int8]:
        """Labels of many feature rows (batched; the same arithmetic as per tick)."""
        X = np.asarray(X, dtype=np.float64)
        out = np.empty(X.shape[0], dtype=np.int8)
        for s in range(0, X.shape[0], batch):
            h = X[s : s + batch]
            last = len(self.layers) - 1
            for i, (W, b) in enumerate(self.layers):
                h = h @ W.T + b
                if i < last:
                    h = np.maximum(h, 0.0) if self.relu else np.tanh(h)
            out[s : s + batch] = np.argmax(h, axis=1)
        return out


def dwell_filter(labels: npt.NDArray[np.integer[Any]], min_dwell: int) -> npt.NDArray[np.int8]:
    """Apply the minimum-dwell filter of :class:`NetworkPhaseSource` to a label sequence."""
    out = np.empty(labels.shape[0], dtype=np.int8)
    cur = 0
    cand = -1
    count = 0
    for i, lab in enumerate(labels.tolist()):
        cur, cand, count = _dwell_step(lab, cur, cand, count, min_dwell)
        out[i] = cur
    return out


def _dwell_step(lab: int, cur: int, cand: int, count: int, min_dwell: int) -> tuple[int, int, int]:
    if lab == cur:
        return cur, -1, 0
    if lab != cand:
        cand, count = lab, 0
    count += 1
    if count > min_dwell:
        return lab, -1, 0
    return cur, cand, count


class NetworkPhaseSource:
    """Phase source backed by an RSG-IPGN model (the same interface as the rule-based source).

    Each :meth:`update` pushes the tick's measurements into the feature ring buffer, runs the
    MLP and takes the most likely class; with ``min_dwell = m > 0`` a new label replaces the
    current one only once the network has answered it on ``m + 1`` consecutive classifications.

    ``period``: classify every ``period`` control ticks, counted from :meth:`reset` (1, the
    default: every tick; 10 at 1 kHz: a 100 Hz classifier). The features are pushed at every
    tick; between classifications the last label is held.

    ``backend``: ``"numba"`` (default) runs the tick as one compiled kernel
    (:func:`srlvic.learn._kernels.network_tick`); ``"numpy"`` runs the reference path
    (:attr:`features`, a :class:`~srlvic.learn.features.FeatureExtractor`, and :attr:`mlp`, an
    :class:`MLP`). Both compute the same features bit for bit, the same logits to rounding (the
    sums run in another order) and so the same labels. :attr:`x` and :attr:`logits` show the last
    tick's features and logits of whichever backend runs.
    """

    def __init__(
        self, model: ModelFile, path: Path | None = None, backend: str = "numba", period: int = 1
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend {backend!r}: expected one of {BACKENDS}")
        if isinstance(period, bool) or not isinstance(period, int) or period < 1:
            raise ValueError(f"period {period!r}: expected a whole number of ticks >= 1")
        self.period = period
        self.model = model
        self.path = path
        self.backend = backend
        self.layout = model.layout
        self.features = FeatureExtractor(model.layout)
        self.mlp = MLP(model)
        self.min_dwell = int(model.min_dwell)
        self._dt = model.layout.dt
        self._phases = tuple(Phase)
        self._compiled = backend == "numba"
        self._buf, self._meta = _kernels.pack(
            self.mlp.layers,
            self.mlp.relu,
            model.layout.lags,
            model.layout.rate_ticks,
            model.layout.dt,
            self.min_dwell,
            period,
        )
        self._x, self._logits = _kernels.views(self._buf, self._meta)
        if self._compiled:  # compile or load from the cache now, not at the first tick of a run
            zero = np.zeros(2)
            _kernels.network_tick(self._buf, self._meta, zero, zero, zero, zero, 0.0)
        self.reset()

    @classmethod
    def load(
        cls,
        path: str | Path | None = None,
        phase_rule: PhaseRuleParams | None = None,
        backend: str = "numba",
        period: int = 1,
    ) -> NetworkPhaseSource:
        """Load a model file (``None``: the model shipped with srlvic).

        ``phase_rule``: the controller's phase-rule thresholds; a warning is given when the model
        was trained on labels from other thresholds (retrain with ``srlvic train``).
        ``backend``, ``period``: see :class:`NetworkPhaseSource`.
        """
        p = model_path(path)
        return cls.from_model(load_model(p), p, phase_rule, backend, period)

    @classmethod
    def from_model(
        cls,
        model: ModelFile,
        path: Path | None = None,
        phase_rule: PhaseRuleParams | None = None,
        backend: str = "numba",
        period: int = 1,
    ) -> NetworkPhaseSource:
        """A source of a model already read (:func:`load_model`) from ``path``; see :meth:`load`."""
        if phase_rule is not None:
            trained = model.metadata.get("phase_rule")
            if isinstance(trained, dict) and trained != phase_rule.to_dict():
                warnings.warn(
                    f"{path}: the network was trained on labels of the phase rule {trained}; the "
                    f"controller's is {phase_rule.to_dict()} (retrain with `srlvic train`)",
                    stacklevel=3,
                )
        return cls(model, path, backend, period)

    def kernel_arrays(self) -> tuple[Array, npt.NDArray[np.int64]]:
        """Fresh copies of the compiled tick's ``buf`` and ``meta`` (weights, ring buffer, dwell
        state; see :mod:`srlvic.learn._kernels`) as after :meth:`reset`, for :data:`network_tick`
        in a compiled loop: the copies carry their own state, this source is not changed."""
        buf, meta = self._buf.copy(), self._meta.copy()
        _kernels.reset(buf, meta)
        return buf, meta

    @property
    def x(self) -> Array:
        """Feature vector of the last tick (a buffer of the running backend)."""
        return self._x if self._compiled else self.features.x

    @property
    def logits(self) -> Array:
        """Output logits of the last tick (a buffer of the running backend)."""
        return self._logits if self._compiled else self.mlp._h[-1]

    def reset(self) -> None:
        """Start of a run: empty history, swing."""
        self.features.reset()
        for h in self.mlp._h:
            h[:] = 0.0
        _kernels.reset(self._buf, self._meta)
        self._cur = 0
        self._cand = -1
        self._count = 0
        self._tick = 0
        self.phase = Phase.SW

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Phase:
        """Phase at this tick from the measured force, joint errors and their rates."""
        if dt != self._dt and not math.isclose(dt, self._dt, rel_tol=1e-9):
            raise ValueError(f"the network was trained for dt = {self._dt} s, not {dt} s")
        if self._compiled:
            lab = _kernels.network_tick(
                self._buf, self._meta, ref.q_d, ref.v_d, meas.q_s, meas.v_s, meas.f_foot
            )
        else:
            lab = self._label_numpy(meas, ref)
        self.phase = self._phases[lab]
        return self.phase

    def _label_numpy(self, meas: Measurement, ref: Reference) -> int:
        """The reference path of a tick: features, forward pass and label in NumPy, then dwell."""
        qd, vd, q, v = ref.q_d, ref.v_d, meas.q_s, meas.v_s
        x = self.features.push(
            meas.f_foot,
            qd.item(0) - q.item(0),
            vd.item(0) - v.item(0),
            qd.item(1) - q.item(1),
            vd.item(1) - v.item(1),
        )
        if self.period > 1:
            t = self._tick
            self._tick = t + 1 if t + 1 < self.period else 0
            if t != 0:
                return self._cur
        z = self.mlp.logits_into(x)
        z0, z1, z2 = z.item(0), z.item(1), z.item(2)
        lab = 0 if (z0 >= z1 and z0 >= z2) else (1 if z1 >= z2 else 2)
        if self.min_dwell > 0:
            self._cur, self._cand, self._count = _dwell_step(
                lab, self._cur, self._cand, self._count, self.min_dwell
            )
            lab = self._cur
        else:
            self._cur = lab
        return lab


__all__ = [
    "BACKENDS",
    "CLASSES",
    "DEFAULT_MODEL",
    "MLP",
    "MODEL_FORMAT",
    "MODEL_VERSION",
    "ModelFile",
    "NetworkPhaseSource",
    "default_model_path",
    "dwell_filter",
    "load_model",
    "model_path",
    "network_tick",
    "save_model",
]
