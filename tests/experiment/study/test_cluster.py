"""Studies on a multi-node Ray cluster without a shared file system.

One cluster (``ray.cluster_utils.Cluster``: a head and two worker nodes of one CPU each) serves the
module. Its worker processes cannot open the study's files: a setup hook (``runtime_env``) installs
an audit hook that refuses every ``open`` (and directory listing) under the folder holding the
studies, and their working directory is another folder (``runtime_env.working_dir``). The study
(two recorded walks, a calibration file, a network file and the normative gait) must complete
there with the same table as on the local pool, also when a node is lost mid-study.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from srlvic.cli import app
from srlvic.experiment.study.execute import ray_task, run_study
from srlvic.experiment.study.outputs import aggregate
from srlvic.experiment.study.runs import execute_run, read_record
from srlvic.experiment.study.spec import load_study

from .conftest import write_file_study

pytestmark = pytest.mark.slow

BLOCKED_ENV = "SRLVIC_TEST_BLOCKED"
ISOLATION = '''
"""Ray worker setup hook: no file under $SRLVIC_TEST_BLOCKED can be opened or listed."""
import errno
import os
import sys

EVENTS = ("open", "os.listdir", "os.scandir", "glob.glob")


def block():
    root = os.path.abspath(os.environ["SRLVIC_TEST_BLOCKED"])

    def hook(event, args):
        if event in EVENTS and args and isinstance(args[0], (str, bytes, os.PathLike)):
            path = os.path.abspath(os.fsdecode(args[0]))
            if path == root or path.startswith(root + os.sep):
                raise PermissionError(errno.EACCES, "not readable on this node (isolated)", path)

    sys.addaudithook(hook)
'''


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder the workers cannot read, with the study in ``study/``."""
    root = tmp_path_factory.mktemp("cluster-data")
    write_file_study(root / "study")
    return root


@pytest.fixture(scope="module")
def reference(data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The study on the local pool (2 workers); its output folder."""
    out = tmp_path_factory.mktemp("cluster-reference")
    plan = load_study(data / "study" / "s.toml")
    report = run_study(plan, out, workers=2)
    assert sorted(report.ok) == sorted(plan.runs) and not report.failed
    aggregate(plan, out, figures=False)
    return out


@pytest.fixture(scope="module")
def cluster(data: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """A head and two worker nodes (1 CPU each) whose workers cannot read ``data``."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'srlvic[cluster]')")
    from ray.cluster_utils import Cluster

    workdir = tmp_path_factory.mktemp("worker-cwd")
    (workdir / "srlvic_isolation.py").write_text(ISOLATION)
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        for _ in range(2):
            c.add_node(num_cpus=1)
        c.wait_for_nodes()
        ray.init(
            address=c.address,
            log_to_driver=False,
            runtime_env={
                "working_dir": str(workdir),
                "worker_process_setup_hook": "srlvic_isolation.block",
                "env_vars": {BLOCKED_ENV: str(data)},
            },
        )
        yield c
    finally:
        ray.shutdown()
        c.shutdown()


def _tables_equal(a: Path, b: Path) -> None:
    import pyarrow.parquet as pq

    assert (a / "table.csv").read_text() == (b / "table.csv").read_text()
    ta, tb = pq.read_table(a / "table.parquet"), pq.read_table(b / "table.parquet")
    assert ta.schema == tb.schema
    assert json.dumps(ta.to_pydict()) == json.dumps(tb.to_pydict())  # NaN equals NaN here


def test_workers_cannot_open_the_study_files(cluster: Any, data: Path) -> None:
    """The isolation is real: a run sent without its inputs fails to read its walk. And a node
    with another srlvic version than the driver's refuses the run."""
    import ray

    plan = load_study(data / "study" / "s.toml")
    spec = next(r.run for r in plan.rows if r.subject == "anna")
    rec = ray.get(ray.remote(num_cpus=1)(execute_run).remote(spec.payload()))
    assert rec["status"] == "failed"
    assert "not readable on this node" in rec["error"] and "anna.csv" in rec["error"]
    task = ray.remote(num_cpus=1)(ray_task)
    rec = ray.get(task.remote(spec.payload(), "0.0.0", None, None, None))
    assert rec["status"] == "failed" and "0.0.0 on the driver" in rec["error"]


def test_study_on_isolated_nodes_equals_the_local_pool(
    cluster: Any, data: Path, reference: Path, tmp_path: Path
) -> None:
    study = data / "copy"
    shutil.copytree(data / "study", study)
    plan = load_study(study / "s.toml")
    out = tmp_path / "out"

    def delete_inputs(report: Any) -> None:  # the driver has read them: gone before any run
        shutil.rmtree(study)

    report = run_study(plan, out, ray="auto", on_start=delete_inputs)
    assert not study.exists()
    assert report.inputs == 4  # two walks, the calibration, the network: each read once
    assert sorted(report.ok) == sorted(plan.runs) and not report.failed
    records = [read_record(out, h) for h in plan.runs]
    assert all(r is not None for r in records)
    nodes = {r["node"] for r in records if r is not None}
    assert len(nodes) >= 2, "the runs did not spread over the cluster's nodes"
    for r in records:  # the driver's paths are kept as provenance
        assert r is not None and r["config"]["gait"]["calibration"] == str(study / "phase.json")
    aggregate(plan, out, figures=False)
    _tables_equal(reference, out)


def _running_a_run(raylet_pid: int) -> bool:
    """A worker process of the raylet ``raylet_pid`` runs a study run now: Ray titles a worker
    after the task it executes (``ray::ray_task``; ``ray::IDLE`` between tasks)."""
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            title = (proc / "cmdline").read_bytes().split(b"\0")[0]
        except (OSError, ValueError, IndexError):
            continue  # the process ended meanwhile
        if ppid == raylet_pid and title.startswith(b"ray::ray_task"):
            return True
    return False


def _lose_a_node_mid_study(cluster: Any, study: Path, out: Path, attempts: int) -> Any:
    """Run the study on the cluster plus one more node, which is killed while one of its
    workers runs a study run (6 runs on 4 CPUs: every node is given one at the start)."""
    import threading
    import time

    node = cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    raylet_pid = node.all_processes["raylet"][0].process.pid
    lost = threading.Event()
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            if _running_a_run(raylet_pid):
                cluster.remove_node(node, allow_graceful=False)
                lost.set()
                return
            time.sleep(0.005)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        report = run_study(load_study(study), out, ray="auto", attempts=attempts)
    finally:
        done.set()
        watcher.join()
    assert lost.is_set(), "the added node never ran a study run"
    return report


def test_runs_of_a_lost_node_are_retried(
    cluster: Any, data: Path, reference: Path, tmp_path: Path
) -> None:
    study = data / "study" / "s.toml"
    report = _lose_a_node_mid_study(cluster, study, tmp_path, attempts=3)
    plan = load_study(study)
    assert sorted(report.ok) == sorted(plan.runs) and not report.failed
    aggregate(plan, tmp_path, figures=False)
    _tables_equal(reference, tmp_path)


def test_runs_of_a_lost_node_without_retries_fail_and_a_rerun_fills_them_in(
    cluster: Any, data: Path, reference: Path, tmp_path: Path
) -> None:
    study = data / "study" / "s.toml"
    report = _lose_a_node_mid_study(cluster, study, tmp_path, attempts=1)
    assert report.failed, "the run in flight on the lost node did not fail"
    for h in report.failed:
        rec = read_record(tmp_path, h)
        assert rec is not None and rec["status"] == "failed" and rec["error"].startswith("Ray: ")
    res = CliRunner().invoke(
        app, ["study", str(study), "--out", str(tmp_path), "--ray", "auto", "--no-figures"]
    )
    assert res.exit_code == 0, res.output
    n = len(report.failed)
    assert f"{n} runs done now, {6 - n} before, 0 failed" in res.output
    assert "read" in res.output and "input files here, shipped to the cluster" in res.output
    _tables_equal(reference, tmp_path)
