"""Choosing the phase source a controller uses (rule-based, or the RSG-IPGN network)."""

from __future__ import annotations

import math
from pathlib import Path

from srlvic.control.hybrid import ControllerParams
from srlvic.control.phase import PhaseSource, RulePhaseSource
from srlvic.errors import ConfigError
from srlvic.learn.network import (
    ModelFile,
    NetworkPhaseSource,
    default_model_path,
    load_model,
    model_path,
)


def uses_network(params: ControllerParams, kind: str) -> bool:
    """A controller of ``kind`` with ``params`` runs the network (and reads its model file)."""
    return kind == "vic" and params.phase_source != "rule"


def make_phase_source(
    params: ControllerParams, kind: str, model: ModelFile | None = None
) -> PhaseSource:
    """The phase source of ``params`` for a controller of ``kind``.

    IIC controllers use the rule-based source only to label phases for logging (their impedance
    does not depend on it); VIC uses the configured source. ``model``: the network's model file
    (``params.network``) as already read, so that no file is opened (``None``: read it).
    """
    if not uses_network(params, kind):
        return RulePhaseSource(params.phase_rule)
    if model is None:
        path = model_path(params.network)
        model = load_model(path)
    else:
        path = Path(params.network) if params.network is not None else default_model_path()
    period = network_period_ticks(params.network_period, model.layout.dt)
    return NetworkPhaseSource.from_model(model, path, params.phase_rule, period=period)


def network_period_ticks(period: float | None, dt: float) -> int:
    """``controller.network_period`` [s] in ticks of the network's control period ``dt`` [s]
    (``None``: 1, every tick).

    Raises:
        ConfigError: the period is not a whole number of control periods.
    """
    if period is None:
        return 1
    n = round(period / dt)
    if n < 1 or not math.isclose(n * dt, period, rel_tol=1e-9, abs_tol=1e-12):
        raise ConfigError(
            f"controller.network_period = {period:g} s: expected a whole number of control "
            f"periods ({dt:g} s)"
        )
    return n


__all__ = ["make_phase_source", "network_period_ticks", "uses_network"]
