"""Running studies: local pool and in-process give one table, failures are recorded, resume,
kill-and-resume, and ``--ray local`` (a Ray instance the study starts and stops)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from srlvic.cli import app
from srlvic.experiment.study.execute import run_study
from srlvic.experiment.study.outputs import aggregate
from srlvic.experiment.study.runs import read_record, record_path
from srlvic.experiment.study.spec import load_study

from .conftest import SMALL, write


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small study file."""
    return write(tmp_path_factory.mktemp("study") / "small.toml", SMALL)


@pytest.fixture(scope="module")
def reference(small: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small study run uninterrupted on a local pool of 2 workers; its output folder."""
    out = tmp_path_factory.mktemp("reference")
    plan = load_study(small)
    report = run_study(plan, out, workers=2)
    assert sorted(report.ok) == sorted(plan.runs) and not report.failed
    aggregate(plan, out, figures=False)
    return out


def _tables_equal(a: Path, b: Path) -> None:
    import pyarrow.parquet as pq

    assert (a / "table.csv").read_text() == (b / "table.csv").read_text()
    ta, tb = pq.read_table(a / "table.parquet"), pq.read_table(b / "table.parquet")
    assert ta.schema == tb.schema
    # NaN (a metric of a run without steps) equals NaN here, unlike in Table.equals
    assert json.dumps(ta.to_pydict()) == json.dumps(tb.to_pydict())


def test_every_run_recorded(reference: Path, small: Path) -> None:
    plan = load_study(small)
    for h in plan.runs:
        rec = read_record(reference, h)
        assert rec is not None and rec["status"] == "ok" and rec["error"] is None
        assert rec["config"] == plan.runs[h].config and "rmsj" in rec["summary"]
    text = (reference / "table.csv").read_text().splitlines()
    assert len(text) == 1 + 8
    header = text[0].split(",")
    for col in ("experiment", "subject", "controller", "seed", "gait.speed_m_s", "hash", "status"):
        assert col in header
    assert "elapsed_s" not in header and "host" not in header


def test_in_process_equals_pool(reference: Path, small: Path, tmp_path: Path) -> None:
    plan = load_study(small)
    run_study(plan, tmp_path, workers=0)
    aggregate(plan, tmp_path, figures=False)
    _tables_equal(reference, tmp_path)


def test_resume_skips_done_runs_and_force_reruns(small: Path, tmp_path: Path) -> None:
    plan = load_study(small)
    first = run_study(plan, tmp_path, workers=0)
    assert len(first.todo) == 8
    mtimes = {h: record_path(tmp_path, h).stat().st_mtime_ns for h in plan.runs}
    again = run_study(plan, tmp_path, workers=0)
    assert again.todo == [] and sorted(again.skipped) == sorted(plan.runs)
    assert {h: record_path(tmp_path, h).stat().st_mtime_ns for h in plan.runs} == mtimes
    # a lost record is the only run done again
    lost = plan.rows[5].run.hash
    record_path(tmp_path, lost).unlink()
    third = run_study(plan, tmp_path, workers=0)
    assert third.todo == [lost] and third.ok == [lost]
    forced = run_study(plan, tmp_path, workers=0, force=True)
    assert sorted(forced.todo) == sorted(plan.runs)
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    starts = [e for e in log if e["event"] == "start"]
    assert [len(e["todo"]) for e in starts] == [8, 0, 1, 8]


def test_failing_run_is_recorded_and_others_go_on(tmp_path: Path) -> None:
    (tmp_path / "broken.csv").write_text("this,is\nnot,a walk\n")
    study = write(
        tmp_path / "s.toml",
        """
        name = "fails"
        duration = 2.0
        controllers = ["vic"]
        [[sources]]
        file = "broken.csv"
        [[sources]]
        speeds = [0.5, 0.8]
        """,
    )
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["study", str(study), "--out", str(out), "--workers", "2", "-q"])
    assert res.exit_code == 1, res.output
    plan = load_study(study)
    statuses = {r.subject + str(r.variation): read_record(out, r.run.hash) for r in plan.rows}
    broken = statuses["broken{}"]
    assert broken is not None and broken["status"] == "failed"
    assert "broken.csv" in broken["error"] and "Traceback" in broken["traceback"]
    assert sum(1 for r in statuses.values() if r is not None and r["status"] == "ok") == 2
    table = (out / "table.csv").read_text()
    assert ",failed," in table and table.count(",ok,") == 2
    assert "Failed runs" in (out / "report.md").read_text()
    # the failed run is tried again on the next invocation, the ok ones are not
    report = run_study(plan, out, workers=0)
    assert report.todo == [plan.rows[0].run.hash] and report.failed == report.todo


def _srlvic(*args: str) -> list[str]:
    return [sys.executable, "-c", "from srlvic.cli import main; main()", *args]


def test_killed_study_resumes_with_only_the_missing_runs(
    reference: Path, small: Path, tmp_path: Path
) -> None:
    plan = load_study(small)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        _srlvic("study", str(small), "--out", str(out), "--workers", "1", "-q"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the kill takes its workers too
    )
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            done = list((out / "runs").glob("*.json")) if (out / "runs").exists() else []
            if len(done) >= 2 or proc.poll() is not None:
                break
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, "the study finished before it could be killed"
    before = {p.stem: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert 2 <= len(before) < len(plan.runs)
    missing = sorted(set(plan.runs) - set(before))

    report = run_study(plan, out, workers=1)
    assert sorted(report.todo) == missing and sorted(report.ok) == missing
    assert sorted(report.skipped) == sorted(before)
    assert {h: record_path(out, h).stat().st_mtime_ns for h in before} == before
    starts = [
        json.loads(line)
        for line in (out / "log.jsonl").read_text().splitlines()
        if '"start"' in line
    ]
    assert len(starts) == 2 and sorted(starts[1]["todo"]) == missing
    aggregate(plan, out, figures=False)
    _tables_equal(reference, out)


def test_ray_local_gives_the_same_table_as_the_local_pool(
    reference: Path, small: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``ray = "local"``: the study starts a Ray instance of its own and stops it at the end (the
    multi-node cluster: test_cluster.py), also when the environment names a cluster that is
    gone (``RAY_ADDRESS``, as the file a dead cluster leaves in /tmp/ray: Ray would try to join
    it and refuse ``num_cpus``)."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'srlvic[cluster]')")
    assert not ray.is_initialized()
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:9")  # the discard port: no cluster there
    plan = load_study(small)
    try:
        report = run_study(plan, tmp_path, ray="local", workers=2)
    finally:
        started = ray.is_initialized()
        ray.shutdown()
    assert not started, "the study left its Ray instance running"
    assert report.backend == "ray:local" and sorted(report.ok) == sorted(plan.runs)
    assert report.inputs == 0  # the normative gait: nothing to read
    aggregate(plan, tmp_path, figures=False)
    _tables_equal(reference, tmp_path)


def test_ray_missing_is_a_clear_error(
    small: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import builtins

    real = builtins.__import__

    def no_ray(name: str, *args: object, **kwargs: object) -> object:
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real(name, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", no_ray)
    res = CliRunner().invoke(
        app, ["study", str(small), "--out", str(tmp_path / "o"), "--ray", "auto"]
    )
    assert res.exit_code == 2 and "pip install 'srlvic[cluster]'" in res.output
    assert not (tmp_path / "o").exists()


def test_cli_runs_then_resumes(small: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["study", str(small), "--out", str(out), "--workers", "0", "--no-figures"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "8 runs done now, 0 before, 0 failed" in res.output
    for name in ("table.csv", "table.parquet", "conditions.csv", "comparisons.csv", "report.md"):
        assert (out / name).is_file()
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0 and "0 runs done now, 8 before" in res.output


def test_compiled_batches_equal_the_reference_loop(
    reference: Path, small: Path, tmp_path: Path
) -> None:
    """The default local path (compiled batches) against each run on the Python loop: every
    metric of the table within 1 %."""
    import pyarrow.parquet as pq

    plan = load_study(small)
    for h in plan.runs:
        assert read_record(reference, h)["loop"] == "compiled-batch"
    report = run_study(plan, tmp_path, workers=2, loop="python")
    assert report.backend.endswith(":python") and not report.failed
    for h in plan.runs:
        assert read_record(tmp_path, h)["loop"] == "python"
    aggregate(plan, tmp_path, figures=False)
    a = pq.read_table(reference / "table.parquet").to_pydict()
    b = pq.read_table(tmp_path / "table.parquet").to_pydict()
    assert a.keys() == b.keys() and a["hash"] == b["hash"]
    checked = 0
    for col, values in a.items():
        for x, y in zip(values, b[col], strict=True):
            if isinstance(x, float) and isinstance(y, float):
                assert y == pytest.approx(x, rel=0.01, abs=1e-9, nan_ok=True), col
                checked += 1
            else:
                assert x == y, col
    assert checked > 50
