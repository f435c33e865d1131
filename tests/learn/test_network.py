"""NumPy inference, the model file format and its errors (no PyTorch needed)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from srlvic.control.hybrid import ControllerParams
from srlvic.control.phase import PhaseRuleParams
from srlvic.control.types import Measurement, Phase, Reference
from srlvic.errors import ConfigError, ModelFileError
from srlvic.learn.features import FeatureExtractor, FeatureLayout
from srlvic.learn.network import (
    MLP,
    MODEL_VERSION,
    NetworkPhaseSource,
    default_model_path,
    dwell_filter,
    load_model,
    save_model,
)
from srlvic.learn.phase_sources import make_phase_source

from .conftest import random_model


def _reference_logits(model, x):  # type: ignore[no-untyped-def]
    h = (x - model.input_mean) / model.input_scale
    for i, (W, b) in enumerate(model.weights):
        h = W @ h + b
        if i < len(model.weights) - 1:
            h = np.maximum(h, 0.0)
    return h


def test_roundtrip_and_forward_pass(layout: FeatureLayout, model_file: Path) -> None:
    model = load_model(model_file)
    ref = random_model(layout)
    for (W, b), (W2, b2) in zip(model.weights, ref.weights, strict=True):
        np.testing.assert_array_equal(W, W2)
        np.testing.assert_array_equal(b, b2)
    np.testing.assert_array_equal(model.input_mean, ref.input_mean)
    mlp = MLP(model)
    rng = np.random.default_rng(3)
    X = rng.normal(0, 30, (200, layout.n_features))
    labels = mlp.predict(X)
    for i in range(X.shape[0]):
        z = mlp.logits_into(X[i])
        np.testing.assert_allclose(z, _reference_logits(model, X[i]), rtol=1e-9, atol=1e-9)
        assert labels[i] == int(np.argmax(z))


def test_phase_source_matches_offline_predictions(model_file: Path) -> None:
    src = NetworkPhaseSource.load(model_file)
    model = src.model
    rng = np.random.default_rng(4)
    n = 300
    f = np.abs(rng.normal(0, 80, n))
    meas, ref = Measurement(), Reference()
    fx = FeatureExtractor(model.layout)
    fx.reset()
    mlp = MLP(model)
    src.reset()
    for i in range(n):
        meas.f_foot = float(f[i])
        meas.q_s[:] = rng.normal(0, 0.1, 2)
        meas.v_s[:] = rng.normal(0, 1, 2)
        ref.q_d[:] = rng.normal(0, 0.1, 2)
        ref.v_d[:] = rng.normal(0, 1, 2)
        ph = src.update(meas, ref, 1e-3)
        e = ref.q_d - meas.q_s
        ed = ref.v_d - meas.v_s
        x = fx.push(float(f[i]), e[0], ed[0], e[1], ed[1])
        assert isinstance(ph, Phase)
        assert int(ph) == int(np.argmax(mlp.logits_into(x)))
    with pytest.raises(ValueError, match="dt"):
        src.update(meas, ref, 2e-3)


def test_dwell_filter() -> None:
    y = np.array([0, 1, 0, 1, 1, 1, 2, 2, 0, 2, 2, 2], dtype=np.int8)
    assert dwell_filter(y, 0).tolist() == y.tolist()
    assert dwell_filter(y, 1).tolist() == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2, 2]
    assert dwell_filter(y, 2).tolist() == [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 2]


def test_min_dwell_online_equals_offline(layout: FeatureLayout, tmp_path: Path) -> None:
    m = random_model(layout, seed=5)
    m.min_dwell = 2
    src = NetworkPhaseSource.load(save_model(tmp_path / "m.npz", m))
    raw = NetworkPhaseSource(random_model(layout, seed=5))
    rng = np.random.default_rng(6)
    meas, ref = Measurement(), Reference()
    online, offline = [], []
    for _ in range(400):
        meas.f_foot = float(abs(rng.normal(0, 100)))
        offline.append(int(raw.update(meas, ref, 1e-3)))
        online.append(int(src.update(meas, ref, 1e-3)))
    assert online == dwell_filter(np.array(offline), 2).tolist()


def _write(path: Path, **arrays: object) -> Path:
    with path.open("wb") as fh:
        np.savez(fh, **arrays)  # type: ignore[arg-type]
    return path


def _entries(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"version": np.array(MODEL_VERSION + 1)}, "version"),
        ({"format": np.array("something-else")}, "format"),
        ({"feature_schema": np.array("rsg-ipgn-features/0")}, "feature layout"),
        ({"lags": np.array([1, 2, 3])}, "feature names"),
        ({"input_scale": np.zeros(1)}, "normalisation"),
        ({"W1": np.zeros((32, 7))}, "layer 1"),
        ({"classes": np.array(["A", "B", "C"])}, "classes"),
        ({"activation": np.array("gelu")}, "activation"),
    ],
)
def test_bad_model_files(model_file: Path, tmp_path: Path, change: dict, message: str) -> None:
    entries = _entries(model_file)
    entries.update(change)
    bad = _write(tmp_path / "bad.npz", **entries)
    with pytest.raises(ModelFileError, match=message):
        load_model(bad)


@pytest.mark.parametrize("key", ["input_mean", "input_scale"])
def test_model_without_normalisation_is_refused(model_file: Path, tmp_path: Path, key: str) -> None:
    entries = _entries(model_file)
    del entries[key]
    bad = _write(tmp_path / "nonorm.npz", **entries)
    with pytest.raises(ModelFileError, match="no input normalisation"):
        NetworkPhaseSource.load(bad)


def test_non_finite_weights_refused(model_file: Path, tmp_path: Path) -> None:
    entries = _entries(model_file)
    entries["W0"] = entries["W0"].copy()
    entries["W0"][0, 0] = np.nan
    with pytest.raises(ModelFileError, match="non-finite"):
        load_model(_write(tmp_path / "nan.npz", **entries))


def test_missing_truncated_and_foreign_files(model_file: Path, tmp_path: Path) -> None:
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "absent.npz")
    with pytest.raises(ModelFileError, match="directory"):
        load_model(tmp_path)
    data = model_file.read_bytes()
    for cut in (0, 10, len(data) // 2, len(data) - 5):
        trunc = tmp_path / f"trunc{cut}.npz"
        trunc.write_bytes(data[:cut])
        with pytest.raises(ModelFileError, match=r"cannot read|not an RSG-IPGN"):
            load_model(trunc)
    text = tmp_path / "text.npz"
    text.write_text("hello")
    with pytest.raises(ModelFileError):
        load_model(text)
    npy = tmp_path / "single.npy"
    np.save(npy, np.zeros(3))
    with pytest.raises(ModelFileError, match="not an RSG-IPGN"):
        load_model(npy)
    other = _write(tmp_path / "other.npz", a=np.zeros(2))
    with pytest.raises(ModelFileError, match="not an RSG-IPGN"):
        load_model(other)


def test_phase_rule_mismatch_warns(model_file: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        NetworkPhaseSource.load(model_file, PhaseRuleParams())
    with pytest.warns(UserWarning, match="retrain"):
        NetworkPhaseSource.load(model_file, PhaseRuleParams(stance_force=80.0))


def test_make_phase_source_selects_the_network(model_file: Path) -> None:
    p = ControllerParams(phase_source="network", network=str(model_file))
    assert isinstance(make_phase_source(p, "vic"), NetworkPhaseSource)
    assert not isinstance(make_phase_source(p, "iic_low"), NetworkPhaseSource)
    rule = ControllerParams(phase_source="rule", network=str(model_file))
    assert not isinstance(make_phase_source(rule, "vic"), NetworkPhaseSource)
    bad = ControllerParams(phase_source="network", network=str(model_file) + ".missing")
    with pytest.raises(ModelFileError, match="no such model file"):
        make_phase_source(bad, "vic")


@pytest.mark.parametrize(("period", "ticks"), [(None, 1), (0.001, 1), (0.01, 10), (0.1, 100)])
def test_network_period_in_control_ticks(
    model_file: Path, period: float | None, ticks: int
) -> None:
    p = ControllerParams(phase_source="network", network=str(model_file), network_period=period)
    src = make_phase_source(p, "vic")
    assert isinstance(src, NetworkPhaseSource) and src.period == ticks


@pytest.mark.parametrize("period", [0.0105, 0.0005])
def test_network_period_off_the_control_grid_is_refused(model_file: Path, period: float) -> None:
    p = ControllerParams(phase_source="network", network=str(model_file), network_period=period)
    with pytest.raises(ConfigError, match=r"controller\.network_period = .* whole number"):
        make_phase_source(p, "vic")


def test_network_in_the_control_loop(contact_cfg, model_file: Path) -> None:  # type: ignore[no-untyped-def]
    from srlvic.experiment.assemble import prepare, run_controllers

    cfg = contact_cfg.replace(
        controller=contact_cfg.controller.replace(phase_source="network", network=str(model_file)),
        simulation=contact_cfg.simulation.replace(duration=1.0, controllers=("vic",)),
    )
    res = run_controllers(cfg, prepare(cfg))
    log = res.logs["vic"]
    assert log.n == 1000 and res.summaries["vic"]["finite"]
    assert set(np.unique(log["phase"]).tolist()) <= {0, 1, 2}


shipped = pytest.mark.skipif(
    not default_model_path().exists(), reason="no model shipped in srlvic/data (run srlvic train)"
)


@shipped
def test_shipped_model_loads_and_met_its_targets() -> None:
    src = NetworkPhaseSource.load(None)
    meta = src.model.metadata
    held = meta["held_out"]
    assert held["accuracy"] >= 0.95
    assert all(v >= 0.90 for v in held["f1"].values()), held["f1"]
    assert held["delay_touchdown_median_ms"] <= 10.0
    assert meta["seed"] == 0 and "config" in meta
    json.dumps(meta)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_update_does_not_allocate_arrays(model_file: Path, backend: str) -> None:
    import tracemalloc

    src = NetworkPhaseSource.load(model_file, backend=backend)
    meas, ref = Measurement(), Reference()
    for i in range(300):
        meas.f_foot = float(i % 200)
        src.update(meas, ref, 1e-3)
    tracemalloc.start()
    snap0 = tracemalloc.take_snapshot()
    for i in range(2000):
        meas.f_foot = float(i % 200)
        src.update(meas, ref, 1e-3)
    snap1 = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in snap1.compare_to(snap0, "filename") if s.size_diff > 0)
    assert grown < 4096


def test_in_loop_comparison_runs(contact_cfg, model_file: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from srlvic.experiment.training.pipeline import in_loop, in_loop_lines

    rows = in_loop(contact_cfg, model_file, duration=4.0, shared=tmp_path)  # no recordings there
    assert [r["walk"] for r in rows] == ["default gait"]
    r = rows[0]
    assert set(r["peak_force_N"]) == {"iic_low", "iic_high", "vic_rule", "vic_network"}
    assert set(r["findings_network"]["holds"]) == set(r["findings_rule"]["holds"])
    assert 0.0 <= r["network_in_loop"]["accuracy"] <= 1.0
    assert r["rule_in_loop"]["accuracy"] > 0.95
    assert any("default gait" in line for line in in_loop_lines(rows))
