"""``srlvic faults``: the JSON document of the issue, and bad input (exit status 2, one line)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from srlvic.cli import app

RUNNER = CliRunner()
CELL_KEYS = {
    "fault", "controller", "gait", "stable", "limit_violations", "max_abs_torque_Nm", "trips",
    "time_to_safe_ms", "peak_force_change", "rmse_change_deg",
}  # fmt: skip


def test_json_is_the_documented_document(tmp_path):
    details = tmp_path / "cells.json"
    args = ["faults", "--fault", "nan_encoder", "--controllers", "vic", "--at", "1.0",
            "--duration", "3.5", "--json", "--details", str(details)]  # fmt: skip
    res = RUNNER.invoke(app, args)
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert set(doc) == {"cells", "summary"} and len(doc["cells"]) == 1
    cell = doc["cells"][0]
    assert set(cell) == CELL_KEYS
    assert (cell["fault"], cell["controller"], cell["gait"]) == ("nan_encoder", "vic", "normative")
    assert cell["trips"] >= 1 and cell["time_to_safe_ms"] is not None
    assert doc["summary"] == {
        "cells": 1,
        "unstable": 0 if cell["stable"] else 1,
        "limit_violations": cell["limit_violations"],
    }
    more = json.loads(details.read_text())[0]
    assert more["trip_causes"][0].startswith("non_finite:") and more["onset_s"] >= 1.0


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--fault", "no_such_row"], "--fault no_such_row"),
        (["--duration", "0"], "--duration"),
        (["--controllers", "pid"], "pid"),
        (["--set", "controller.high.K=lots"], "controller.high.K"),
        (["--set", "faults=[{kind = 'imu_bias', start = 1}]"], "duration"),
        (["--set", "nonsense"], "KEY=VALUE"),
        (["--gait", "/no/such/walk.mot"], "walk.mot"),
        (["--rearm", "-1"], "--rearm"),
        (["--rearm-ramp", "-0.1"], "--rearm-ramp"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle):
    res = RUNNER.invoke(app, ["faults", *args])
    assert res.exit_code == 2, res.output
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_the_cli_re_arms_as_the_matrix_documents():
    """`srlvic faults` defaults to the matrix's re-arm (reliability.REARM_AFTER, the supervisor's
    zero-torque time) and the supervisor's own ramp."""
    import typer

    from srlvic.control.supervisor import SupervisorParams
    from srlvic.experiment import reliability as rel

    cmd = typer.main.get_command(app).commands["faults"]  # type: ignore[attr-defined]
    defaults = {p.name: p.default for p in cmd.params}
    assert defaults["rearm"] == rel.REARM_AFTER == SupervisorParams().zero_torque_time
    assert defaults["rearm_ramp"] == SupervisorParams().rearm_ramp
