"""Running a study's runs: a local process pool (default) or Ray tasks; resumable.

:func:`run_study` writes the study's output folder as runs finish:

- ``study.toml`` (the study file as given) and ``plan.json`` (every run: hash and configuration);
- ``runs/<hash>.json``: one record per run, written atomically by the driver as soon as the run
  returns (:mod:`srlvic.experiment.study.runs`);
- ``log.jsonl``: one line per invocation (the runs it will execute and the ones it skips) and per
  finished run.

Runs whose record says ``ok`` are skipped (resume after a crash or a preempted node); failed runs
are tried again; ``force`` reruns everything. A failing run is recorded with its error and the
others go on. The local pool uses the ``forkserver`` start method where there is one (``spawn``
otherwise): workers never inherit the driver's threads or Pinocchio/numba state. ``workers=0`` runs
in the calling process (debugging). A worker process that dies (a crash, the OOM killer) breaks
the pool: it is restarted and the unfinished runs resubmitted, up to ``attempts`` times
(:data:`MAX_ATTEMPTS`).

On Ray the nodes need no shared file system: the driver reads every distinct input of the runs
(each recording, calibration and network file; :func:`read_inputs`) once, puts it into Ray's
object store and passes it to the tasks, which open no file; each task returns its record, which
the driver writes as above. A task whose worker or node dies is run again by Ray
(``max_retries = attempts - 1``) and recorded as failed after that.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import pickle
import time
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from srlvic.errors import ConfigError
from srlvic.experiment.study.runs import (
    STATUS_OK,
    execute_run,
    failed_record,
    is_done,
    write_json_atomic,
    write_record,
)
from srlvic.experiment.study.spec import RunSpec, StudyPlan

if TYPE_CHECKING:
    from srlvic.experiment.assemble import RunInputs

MAX_ATTEMPTS = 3
"""How often a run is submitted again after its worker process died."""
LOG_FILE = "log.jsonl"
PLAN_FILE = "plan.json"
STUDY_FILE = "study.toml"

ResultFn = Callable[[dict[str, Any]], None]


@dataclass
class RunReport:
    """What one invocation of :func:`run_study` did."""

    total: int
    """Unique runs of the study."""
    skipped: list[str] = field(default_factory=list)
    """Hashes already done (not run again)."""
    todo: list[str] = field(default_factory=list)
    """Hashes this invocation executed."""
    ok: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0
    backend: str = "local"
    inputs: int = 0
    """Distinct inputs (recordings, calibrations, networks) read by the driver and shipped (Ray)."""
    input_bytes: int = 0
    """Their size, pickled [bytes]."""


def default_workers() -> int:
    """All cores (``os.cpu_count()``)."""
    return os.cpu_count() or 1


def _log(out: Path, event: dict[str, Any]) -> None:
    with (out / LOG_FILE).open("a") as f:
        f.write(json.dumps({"time": time.time(), **event}) + "\n")


def _mp_context() -> Any:
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("forkserver" if "forkserver" in methods else "spawn")
    if ctx.get_start_method() == "forkserver":
        ctx.set_forkserver_preload(["srlvic.experiment.study.runs", "srlvic.experiment.assemble"])
    return ctx


LOOPS = ("compiled", "python")
"""How :func:`run_study` runs local runs: ``compiled`` (default: scenarios prepared in the
worker processes, runs stepped in batches parallel over cores, :mod:`.batched`; a run the compiled
loop does not cover runs on the reference path) or ``python`` (each run on the reference loop in a
worker process)."""


def _run_local(
    todo: list[RunSpec], workers: int, emit: ResultFn, attempts: int, loop: str = "compiled"
) -> None:
    if loop == "compiled":
        from srlvic.experiment.study.batched import run_batched

        run_batched(todo, workers, emit, _mp_context() if workers else None)
        return
    if workers == 0:
        for spec in todo:
            emit(execute_run(spec.payload(), loop=loop))
        return
    tries: dict[str, int] = {}
    pending = list(todo)
    while pending:
        n = max(1, min(workers, len(pending)))
        retry: list[RunSpec] = []
        ex = ProcessPoolExecutor(max_workers=n, mp_context=_mp_context())
        try:
            futures: dict[Future[dict[str, Any]], RunSpec] = {
                ex.submit(execute_run, spec.payload(), None, loop): spec for spec in pending
            }
            for fut in as_completed(futures):
                spec = futures[fut]
                try:
                    rec = fut.result()
                except BrokenProcessPool as exc:
                    tries[spec.hash] = tries.get(spec.hash, 0) + 1
                    if tries[spec.hash] >= attempts:
                        msg = f"worker process died ({tries[spec.hash]} attempts): {exc}"
                        emit(failed_record(spec.payload(), msg))
                    else:
                        retry.append(spec)
                    continue
                except Exception as exc:  # e.g. a result that could not be unpickled
                    emit(failed_record(spec.payload(), f"{type(exc).__name__}: {exc}"))
                    continue
                emit(rec)
        except BaseException:
            ex.shutdown(wait=False, cancel_futures=True)
            raise
        ex.shutdown(wait=True)
        pending = retry


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "--ray needs Ray, which is not installed: pip install 'srlvic[cluster]'"
        ) from None
    return ray


@dataclass
class Inputs:
    """The distinct inputs of a set of runs, each read once (:func:`read_inputs`)."""

    keys: dict[str, dict[str, str]] = field(default_factory=dict)
    """Per run hash: input name (a field of :class:`~srlvic.experiment.assemble.RunInputs`) → key."""
    values: dict[str, Any] = field(default_factory=dict)
    """Per key: the input as read, or the :class:`~srlvic.experiment.assemble.InputReadError` of a
    read that failed (the runs needing it fail where they use it, as they would reading it)."""

    def run_inputs(self, run_hash: str) -> RunInputs:
        """The :class:`~srlvic.experiment.assemble.RunInputs` of a run."""
        from srlvic.experiment.assemble import RunInputs

        return RunInputs(**{n: self.values[k] for n, k in self.keys[run_hash].items()})


def read_inputs(todo: list[RunSpec]) -> Inputs:
    """Read every distinct file input of ``todo`` once (in run order, on this machine)."""
    from srlvic.experiment.assemble import InputReadError, input_keys, read_input
    from srlvic.experiment.config import Config

    out = Inputs()
    for spec in todo:
        cfg = Config.model_validate(spec.config)
        names = {n: f"{n}:{k}" for n, k in input_keys(cfg).items()}
        out.keys[spec.hash] = names
        for name, key in names.items():
            if key not in out.values:
                try:
                    out.values[key] = read_input(cfg, name)
                except Exception as exc:  # the runs that need it fail with this error
                    out.values[key] = InputReadError.of(exc)
    return out


def ray_task(
    payload: dict[str, Any], driver_version: str, gait: Any, calibration: Any, network: Any
) -> dict[str, Any]:
    """One run as a Ray task: its inputs given (Ray resolves their object references).

    The record also names the Ray node it ran on (``node``).
    """
    import platform

    import ray

    from srlvic import __version__
    from srlvic.experiment.assemble import RunInputs

    if __version__ != driver_version:
        rec = failed_record(
            payload,
            f"srlvic {__version__} on node {platform.node()}, {driver_version} on the driver: "
            "install the same srlvic version on every node",
        )
    else:
        inputs = RunInputs(gait=gait, calibration=calibration, network=network)
        rec = execute_run(payload, inputs)
    rec["node"] = ray.get_runtime_context().get_node_id()
    return rec


def _connect_ray(address: str, workers: int | None) -> bool:
    """Initialise Ray unless it is; whether this call did."""
    ray = _import_ray()
    if ray.is_initialized():
        return False
    # "local" is passed on: Ray then starts an instance of its own even when RAY_ADDRESS or the
    # last cluster's file (/tmp/ray/ray_current_cluster, left behind by one that died) names
    # another; without an address, ray.init would try to join that one
    kwargs: dict[str, Any] = {
        "address": address,
        "log_to_driver": False,
        "include_dashboard": False,
    }
    if address == "local" and workers:
        kwargs["num_cpus"] = workers
    try:
        ray.init(**kwargs)
    except ConnectionError as exc:
        raise ConfigError(f"--ray {address}: cannot connect ({exc})") from None
    return True


def _run_ray(todo: list[RunSpec], inputs: Inputs, emit: ResultFn, attempts: int) -> None:
    from srlvic import __version__
    from srlvic.experiment.assemble import INPUT_NAMES  # the order of ray_task's last arguments

    ray = _import_ray()
    refs = {k: ray.put(v) for k, v in inputs.values.items()}
    task = ray.remote(num_cpus=1, max_retries=attempts - 1)(ray_task)
    runs: dict[Any, RunSpec] = {}
    for spec in todo:
        keys = inputs.keys.get(spec.hash, {})
        args = [refs[keys[n]] if n in keys else None for n in INPUT_NAMES]
        runs[task.remote(spec.payload(), __version__, *args)] = spec
    waiting = list(runs)
    try:
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            for ref in ready:
                spec = runs[ref]
                try:
                    rec = ray.get(ref)
                except Exception as exc:  # its worker or node died (after Ray's retries)
                    rec = failed_record(spec.payload(), f"Ray: {type(exc).__name__}: {exc}")
                emit(rec)
    finally:
        for ref in waiting:  # interrupted: the cluster is not left running them
            ray.cancel(ref)


@contextmanager
def _ray_session(address: str, workers: int | None) -> Iterator[None]:
    """Connected to Ray for the block (and disconnected after it, if this connected)."""
    started = _connect_ray(address, workers)
    try:
        yield
    finally:
        if started:
            _import_ray().shutdown()


def _ship_inputs(todo: list[RunSpec], out: Path, invocation: str, report: RunReport) -> Inputs:
    """Read the inputs of ``todo`` (:func:`read_inputs`), count them into ``report``, log them."""
    inputs = read_inputs(todo)
    report.inputs = len(inputs.values)
    report.input_bytes = sum(len(pickle.dumps(v, protocol=5)) for v in inputs.values.values())
    event = {"event": "inputs", "invocation": invocation, "inputs": sorted(inputs.values)}
    _log(out, {**event, "bytes": report.input_bytes})
    return inputs


def _emitter(out: Path, report: RunReport, invocation: str, on_result: ResultFn | None) -> ResultFn:
    """What is done with each record: written, counted into ``report``, logged, passed on."""

    def emit(rec: dict[str, Any]) -> None:
        write_record(out, rec)
        (report.ok if rec["status"] == STATUS_OK else report.failed).append(rec["hash"])
        _log(
            out,
            {
                "event": "run",
                "invocation": invocation,
                "hash": rec["hash"],
                "status": rec["status"],
                "error": rec.get("error"),
                "elapsed_s": rec.get("elapsed_s"),
            },
        )
        if on_result is not None:
            on_result(rec)

    return emit


def write_plan(plan: StudyPlan, out: Path) -> None:
    """``study.toml`` (the file as given) and ``plan.json`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    if plan.text is not None:
        tmp = out / f".{STUDY_FILE}.tmp"
        tmp.write_text(plan.text)
        os.replace(tmp, out / STUDY_FILE)
    doc = {
        "name": plan.name,
        "study_file": str(plan.path) if plan.path is not None else None,
        "experiments": [
            {
                "name": e.name,
                "variation_keys": e.variation_keys,
                "subjects": e.subjects,
                "controllers": e.controllers,
            }
            for e in plan.experiments
        ],
        "rows": [
            {
                "experiment": r.experiment,
                "subject": r.subject,
                "source": r.source,
                "controller": r.controller,
                "seed": r.seed,
                "variation": r.variation,
                "hash": r.run.hash,
            }
            for r in plan.rows
        ],
        "runs": {h: spec.config for h, spec in plan.runs.items()},
    }
    write_json_atomic(out / PLAN_FILE, doc)


def pending_runs(
    plan: StudyPlan, out: Path, force: bool = False
) -> tuple[list[RunSpec], list[str]]:
    """The runs still to do and the hashes already done."""
    todo: list[RunSpec] = []
    done: list[str] = []
    for h, spec in plan.runs.items():
        if not force and is_done(out, h):
            done.append(h)
        else:
            todo.append(spec)
    return todo, done


def run_study(
    plan: StudyPlan,
    out: str | Path,
    *,
    workers: int | None = None,
    ray: str | None = None,
    force: bool = False,
    on_start: Callable[[RunReport], None] | None = None,
    on_result: ResultFn | None = None,
    attempts: int = MAX_ATTEMPTS,
    loop: str = "compiled",
) -> RunReport:
    """Run every run of ``plan`` not yet done, writing each record into ``out/runs`` as it finishes.

    Args:
        plan: the expanded study (:func:`srlvic.experiment.study.load_study`).
        out: the study's output folder (created).
        workers: local processes (default: all cores; 0: in this process). With ``ray = "local"``,
            the CPUs of the Ray instance started.
        ray: run as Ray tasks: a cluster address, ``"auto"`` (the running cluster) or ``"local"``
            (start a Ray instance here). ``None``: the local process pool. A Ray instance already
            initialised in this process is used as it is.
        force: rerun the runs already done.
        on_start: called once with the report before any run (the counts to do and skipped).
        on_result: called with each record as it is written.
        attempts: how often a run is started when its worker process (or Ray node) dies before
            it is recorded as failed.
        loop: local runs on the compiled loop in batches (``compiled``) or each on the reference
            loop (``python``); see :data:`LOOPS`. Ray tasks take the compiled loop when it covers
            the run.
    """
    out = Path(out)
    t0 = time.perf_counter()
    n_workers = default_workers() if workers is None else workers
    if n_workers < 0:
        raise ConfigError(f"--workers {n_workers}: must be >= 0")
    if attempts < 1:
        raise ConfigError(f"--attempts {attempts}: must be >= 1")
    if loop not in LOOPS:
        raise ConfigError(f"--loop {loop}: expected one of {', '.join(LOOPS)}")
    if ray is not None:
        _import_ray()  # fail before anything is written or run
    write_plan(plan, out)
    (out / "runs").mkdir(exist_ok=True)
    todo, done = pending_runs(plan, out, force)
    report = RunReport(
        total=len(plan.runs),
        skipped=done,
        todo=[s.hash for s in todo],
        backend=f"ray:{ray}" if ray is not None else f"local:{n_workers}:{loop}",
    )
    invocation = uuid.uuid4().hex[:12]
    _log(
        out,
        {
            "event": "start",
            "invocation": invocation,
            "backend": report.backend,
            "pid": os.getpid(),
            "todo": report.todo,
            "skipped": report.skipped,
        },
    )
    session = _ray_session(ray, workers) if ray is not None and todo else nullcontext()
    with session:
        inputs = _ship_inputs(todo, out, invocation, report) if ray is not None else Inputs()
        if on_start is not None:
            on_start(report)
        emit = _emitter(out, report, invocation, on_result)
        if todo and ray is not None:
            _run_ray(todo, inputs, emit, attempts)
        elif todo:
            _run_local(todo, n_workers, emit, attempts, loop)
    report.elapsed_s = time.perf_counter() - t0
    _log(
        out,
        {
            "event": "end",
            "invocation": invocation,
            "ok": len(report.ok),
            "failed": len(report.failed),
            "elapsed_s": report.elapsed_s,
        },
    )
    return report


__all__ = [
    "LOOPS",
    "MAX_ATTEMPTS",
    "Inputs",
    "RunReport",
    "default_workers",
    "pending_runs",
    "ray_task",
    "read_inputs",
    "run_study",
    "write_plan",
]
