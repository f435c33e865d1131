"""Training RSG-IPGN in PyTorch (optional extra ``pip install srlvic[train]``).

PyTorch is imported only inside :func:`train_model`; everything else (features, export, inference)
is NumPy.

**The network.** A multilayer perceptron, 2 hidden layers of 32 ReLU units (``hidden``), 3 logits.
The inputs already hold the history the decision needs (the force at chosen lags, see
:mod:`srlvic.learn.features`), so a feed-forward net suffices: it has no state to carry between
ticks, its cost per tick is fixed and small (about 3 000 multiply-adds), and it runs in NumPy in a
few microseconds. A recurrent net or a temporal convolution would need more work per tick and
state handling for no gain on a decision that depends on the last ~100 ms only.

**Training.** Weighted cross-entropy (class weights ``n / (3 n_c)`` from the training ticks, so the
short CM phase counts as much as the others), Adam, mini-batches in a seeded order, early stopping
on the validation subject's loss (patience ``patience`` epochs, best epoch kept). Ticks far from a
label change (more than ``keep_window`` away) are subsampled by ``stride`` for training and
validation; the test metrics use every tick of the held-out subject.

**Reproducibility.** ``torch.manual_seed(seed)``, ``torch.use_deterministic_algorithms(True)`` and
one thread: the same seed and data give the same weights.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from srlvic.control.phase import PhaseRuleParams
from srlvic.errors import SrlvicError
from srlvic.experiment.training.dataset import Dataset
from srlvic.learn.features import FeatureLayout, features_of_run
from srlvic.learn.network import ModelFile
from srlvic.parameters import Params

Array = npt.NDArray[np.float64]


class TrainParams(Params):
    """Network size and optimisation settings."""

    hidden: tuple[int, ...] = (32, 32)
    """Widths of the hidden layers."""
    activation: Literal["relu", "tanh"] = "relu"
    lr: float = Field(3e-3, gt=0.0)
    """Adam learning rate."""
    weight_decay: float = Field(0.0, ge=0.0)
    batch: int = Field(512, ge=8)
    max_epochs: int = Field(60, ge=1)
    patience: int = Field(8, ge=1)
    """Epochs without a better validation loss before stopping."""
    keep_window: float = Field(0.05, ge=0.0)
    """Ticks within this of a label change are all kept [s]."""
    stride: int = Field(4, ge=1)
    """Other ticks: one in ``stride`` is kept."""
    min_dwell: int = Field(0, ge=0)
    """Minimum dwell written into the model (see :class:`NetworkPhaseSource`)."""
    seed: int = Field(0, ge=0)


@dataclass
class Prepared:
    """Feature matrices of a data set, per split."""

    X: dict[str, Array]
    y: dict[str, npt.NDArray[np.int64]]
    layout: FeatureLayout
    run_features: dict[int, Array]
    """Full-resolution features of the test runs (for the test metrics)."""


def sample_mask(labels: np.ndarray, dt: float, keep_window: float, stride: int) -> np.ndarray:
    """Ticks kept for training: all within ``keep_window`` of a label change, one in ``stride``
    elsewhere (deterministic)."""
    n = labels.shape[0]
    keep = np.zeros(n, dtype=bool)
    keep[::stride] = True
    w = round(keep_window / dt)
    changes = np.flatnonzero(np.diff(labels.astype(np.int16)) != 0) + 1
    if changes.size and w > 0:
        near = np.zeros(n + 1, dtype=np.int32)
        np.add.at(near, np.clip(changes - w, 0, n), 1)
        np.add.at(near, np.clip(changes + w + 1, 0, n), -1)
        keep |= np.cumsum(near[:n]) > 0
    return keep


def prepare_features(
    ds: Dataset,
    layout: FeatureLayout,
    params: TrainParams,
    progress: Callable[[str], None] | None = None,
) -> Prepared:
    """Features of every run (tick by tick, as online), subsampled for train and validation."""
    Xs: dict[str, list[Array]] = {"train": [], "val": [], "test": []}
    ys: dict[str, list[np.ndarray]] = {"train": [], "val": [], "test": []}
    test_feats: dict[int, Array] = {}
    for r in ds.runs:
        if progress is not None:
            progress(f"features {r.recording} {r.controller}")
        X = features_of_run(ds.signals(r), layout)
        y = ds.labels(r).astype(np.int64)
        if r.split == "test":
            test_feats[r.run] = X
            Xs["test"].append(X)
            ys["test"].append(y)
            continue
        m = sample_mask(y, ds.dt, params.keep_window, params.stride)
        Xs[r.split].append(X[m])
        ys[r.split].append(y[m])
    X_out = {k: np.concatenate(v) if v else np.zeros((0, layout.n_features)) for k, v in Xs.items()}
    y_out = {k: np.concatenate(v) if v else np.zeros(0, np.int64) for k, v in ys.items()}
    return Prepared(X=X_out, y=y_out, layout=layout, run_features=test_feats)


def class_weights(y: np.ndarray) -> Array:
    """``n / (3 n_c)`` per class (1 for an absent class)."""
    counts = np.bincount(y, minlength=3).astype(np.float64)
    w = np.where(counts > 0, counts.sum() / (3.0 * np.maximum(counts, 1.0)), 1.0)
    return w


def normalisation(X: Array) -> tuple[Array, Array]:
    """Mean and scale (SD, 1 where a feature is constant) of the training inputs."""
    mean = X.mean(axis=0)
    sd = X.std(axis=0)
    scale = np.where(sd > 1e-9, sd, 1.0)
    return mean, scale


def train_model(
    prep: Prepared,
    params: TrainParams,
    phase_rule: PhaseRuleParams,
    progress: Callable[[str], None] | None = None,
) -> tuple[ModelFile, dict[str, Any]]:
    """Train the MLP; return the model (weights as NumPy, normalisation included) and a history.

    Raises:
        SrlvicError: PyTorch is not installed (``pip install srlvic[train]``), or a split is
            empty.
    """
    try:
        import torch
    except ModuleNotFoundError:
        raise SrlvicError(
            "training needs PyTorch: pip install 'srlvic[train]' (torch==2.13.0, CPU build)"
        ) from None
    for sp in ("train", "val"):
        if prep.X[sp].shape[0] == 0:
            raise SrlvicError(f"no {sp} samples")
    t0 = time.perf_counter()
    torch.manual_seed(params.seed)
    torch.use_deterministic_algorithms(True)
    n_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _fit(torch, prep, params, phase_rule, progress, t0)
    finally:
        torch.set_num_threads(n_threads)


def _input_tensors(
    torch: Any, prep: Prepared, mean: Array, scale: Array
) -> tuple[Any, Any, Any, Any]:
    """Training inputs and labels, then validation inputs and labels, as tensors (inputs
    normalised by ``mean`` and ``scale``, float32)."""

    def tensor(X: Array) -> Any:
        return torch.from_numpy(((X - mean) / scale).astype(np.float32))

    Xtr, ytr = tensor(prep.X["train"]), torch.from_numpy(prep.y["train"])
    Xva, yva = tensor(prep.X["val"]), torch.from_numpy(prep.y["val"])
    return Xtr, ytr, Xva, yva


def _build_net(nn: Any, n_features: int, params: TrainParams) -> Any:
    """The MLP: the ``hidden`` layers with the activation, then 3 logits (initialised from
    torch's global random generator, layer by layer)."""
    layers: list[Any] = []
    width = n_features
    act = nn.ReLU if params.activation == "relu" else nn.Tanh
    for h in params.hidden:
        layers += [nn.Linear(width, h), act()]
        width = h
    layers.append(nn.Linear(width, 3))
    return nn.Sequential(*layers)


def _train_epoch(
    torch: Any, net: Any, loss_fn: Any, opt: Any, Xtr: Any, ytr: Any, gen: Any, batch: int
) -> float:
    """One pass over the training set in a random order drawn from ``gen``; the summed loss
    (each mini-batch's mean loss times its size)."""
    net.train()
    n = Xtr.shape[0]
    perm = torch.randperm(n, generator=gen)
    total = 0.0
    for s in range(0, n, batch):
        idx = perm[s : s + batch]
        opt.zero_grad()
        loss = loss_fn(net(Xtr[idx]), ytr[idx])
        loss.backward()
        opt.step()
        total += float(loss.detach()) * idx.shape[0]
    return total


def _validate(torch: Any, net: Any, loss_fn: Any, Xva: Any, yva: Any) -> tuple[float, float]:
    """Validation loss and accuracy."""
    net.eval()
    with torch.no_grad():
        logits = net(Xva)
        vloss = float(loss_fn(logits, yva))
        vacc = float((logits.argmax(1) == yva).float().mean())
    return vloss, vacc


def _epoch_message(epoch: int, train_loss: float, vloss: float, vacc: float) -> str:
    """The progress line of an epoch (1-based)."""
    return (
        f"epoch {epoch:3d}  train loss {train_loss:.4f}  val loss {vloss:.4f}  val acc {vacc:.4f}"
    )


def _train_early_stopping(
    torch: Any,
    net: Any,
    loss_fn: Any,
    data: tuple[Any, Any, Any, Any],
    params: TrainParams,
    progress: Callable[[str], None] | None,
) -> tuple[list[dict[str, float]], tuple[float, int]]:
    """Adam epochs until ``patience`` epochs bring no better validation loss; leave the best
    epoch's weights in ``net``. Returns the per-epoch history and (best validation loss, its
    1-based epoch)."""
    Xtr, ytr, Xva, yva = data
    opt = torch.optim.Adam(net.parameters(), lr=params.lr, weight_decay=params.weight_decay)
    gen = torch.Generator().manual_seed(params.seed)
    n = Xtr.shape[0]
    best = (float("inf"), -1)
    best_state: dict[str, Any] = {}
    history: list[dict[str, float]] = []
    bad = 0
    for epoch in range(params.max_epochs):
        total = _train_epoch(torch, net, loss_fn, opt, Xtr, ytr, gen, params.batch)
        vloss, vacc = _validate(torch, net, loss_fn, Xva, yva)
        history.append(
            {"epoch": epoch + 1, "train_loss": total / n, "val_loss": vloss, "val_accuracy": vacc}
        )
        if progress is not None:
            progress(_epoch_message(epoch + 1, total / n, vloss, vacc))
        if vloss < best[0] - 1e-6:
            best = (vloss, epoch + 1)
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
            bad = 0
        else:
            bad += 1
            if bad >= params.patience:
                break
    net.load_state_dict(best_state)
    return history, best


def _linear_weights(nn: Any, net: Any) -> list[tuple[Array, Array]]:
    """Weight matrix and bias of each linear layer, as float64 NumPy copies."""
    return [
        (
            m.weight.detach().numpy().astype(np.float64).copy(),
            m.bias.detach().numpy().astype(np.float64).copy(),
        )
        for m in net
        if isinstance(m, nn.Linear)
    ]


def _train_info(
    torch: Any,
    prep: Prepared,
    history: list[dict[str, float]],
    best: tuple[float, int],
    w: Array,
    t0: float,
) -> dict[str, Any]:
    """The training history and summary; ``train_seconds`` counts from ``t0`` [s]."""
    return {
        "epochs_run": len(history),
        "best_epoch": best[1],
        "best_val_loss": best[0],
        "history": history,
        "class_weights": w.tolist(),
        "samples": {k: int(v.shape[0]) for k, v in prep.X.items()},
        "train_seconds": time.perf_counter() - t0,
        "torch_version": str(torch.__version__),
    }


def _model_file(
    prep: Prepared,
    weights: list[tuple[Array, Array]],
    mean: Array,
    scale: Array,
    params: TrainParams,
    phase_rule: PhaseRuleParams,
) -> ModelFile:
    """The model: layout, weights, input normalisation, activation, minimum dwell and the
    settings it was trained with."""
    return ModelFile(
        layout=prep.layout,
        weights=weights,
        input_mean=mean,
        input_scale=scale,
        activation=params.activation,
        min_dwell=params.min_dwell,
        metadata={"phase_rule": phase_rule.to_dict(), "train_params": params.to_dict()},
    )


def _fit(
    torch: Any,
    prep: Prepared,
    params: TrainParams,
    phase_rule: PhaseRuleParams,
    progress: Callable[[str], None] | None,
    t0: float,
) -> tuple[ModelFile, dict[str, Any]]:
    """Train the MLP (``torch`` already seeded) and export the best epoch as a model; ``t0``:
    start time of the training [s] (:func:`time.perf_counter`)."""
    nn = torch.nn
    mean, scale = normalisation(prep.X["train"])
    data = _input_tensors(torch, prep, mean, scale)
    w = class_weights(prep.y["train"])
    net = _build_net(nn, prep.layout.n_features, params)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(w, dtype=torch.float32))
    history, best = _train_early_stopping(torch, net, loss_fn, data, params, progress)
    weights = _linear_weights(nn, net)
    info = _train_info(torch, prep, history, best, w, t0)
    return _model_file(prep, weights, mean, scale, params, phase_rule), info


__all__ = [
    "Prepared",
    "TrainParams",
    "class_weights",
    "normalisation",
    "prepare_features",
    "sample_mask",
    "train_model",
]
