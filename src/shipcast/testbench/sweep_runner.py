"""Run the cases of a sweep: in this process, on a local process pool, or on a Ray cluster.

Each case is :func:`shipcast.testbench.runner.run_scenario` of its resolved scenario; its random
numbers come only from its own seed (``truth.seed``), so a case gives the same bits whichever worker
runs it and in whatever order: the results table is identical for 1 or N workers, pool or Ray.  The
BLAS is kept to one thread per worker (the matrices are at most ~16×16; extra threads only compete
for the cores the workers use).

What a finished case produces is handed to a *sink* ``sink(case, result, error)`` that the caller
passes in (the command line passes :class:`shipcast.io.results_table.CaseWriter`): the worker itself
calls it, so every case's files are written by exactly one worker, and this module needs no I/O code.
A case that raises is reported to the sink with its one-line error and the sweep goes on.

Workers: ``workers = 1`` runs in this process; more use ``concurrent.futures.ProcessPoolExecutor`` with
a ``forkserver`` context (``spawn`` where forkserver does not exist): a fresh interpreter per worker,
no inherited MuJoCo or BLAS state.  ``ray = "auto"`` starts an in-process local Ray cluster with
``num_cpus = workers``; any other string is a cluster address for ``ray.init(address=...)``.  Ray is
the optional extra ``shipcast[ray]``.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

from shipcast.conventions import ShipcastError

from .runner import run_scenario
from .sweep import Case

LOG = logging.getLogger(__name__)

__all__ = ["CaseOutcome", "SweepCounts", "run_cases", "run_one"]

Sink = Callable[[Case, object, "str | None"], None]
#: environment of every worker: one BLAS/OpenMP thread (see module doc)
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class CaseOutcome:
    """How one case ended: ``status`` "ok" or "failed", the error (one line) and the wall time (s)."""

    index: int
    config_hash: str
    status: str
    error: str = ""
    seconds: float = 0.0


@dataclass
class SweepCounts:
    """The counts of one invocation: cases in the sweep, completed now, skipped (already complete), failed."""

    cases: int = 0
    completed: int = 0
    skipped: int = 0
    failed: int = 0
    interrupted: bool = False
    outcomes: list[CaseOutcome] = field(default_factory=list)

    def add(self, o: CaseOutcome) -> None:
        self.outcomes.append(o)
        if o.status == "ok":
            self.completed += 1
        else:
            self.failed += 1


def run_one(case: Case, sink: Sink) -> CaseOutcome:
    """Run ``case`` and hand its Result (or its error) to ``sink``; never raises for a failing case."""
    t0 = time.perf_counter()
    try:
        result = run_scenario(case.scenario)
    except Exception as exc:  # a failing case is recorded and the sweep goes on
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        LOG.warning("case %d (%s) failed: %s", case.index, case.config_hash, msg)
        sink(case, None, msg)
        return CaseOutcome(case.index, case.config_hash, "failed", msg, time.perf_counter() - t0)
    sink(case, result, None)
    return CaseOutcome(case.index, case.config_hash, "ok", "", time.perf_counter() - t0)


def _worker_init() -> None:
    for k, v in WORKER_ENV.items():
        os.environ.setdefault(k, v)


def _pool_context():
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


def run_cases(cases: Sequence[Case], *, sink: Sink, workers: int = 1, ray: str | None = None,
              skip: Iterable[str] = (), on_outcome: Callable[[CaseOutcome], None] | None = None) -> SweepCounts:
    """Run every case whose ``config_hash`` is not in ``skip``; returns the :class:`SweepCounts`.

    ``workers`` ≥ 1 processes (or Ray CPUs); ``ray`` None (process pool), "auto" or an address.
    ``on_outcome`` is called in this process as each case ends (progress).  A Ctrl-C stops the sweep:
    cases not started are not run, the counts say ``interrupted``; every finished case has its files.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ShipcastError(f"--workers must be a positive integer, got {workers!r}")
    skip = set(skip)
    todo = [c for c in cases if c.config_hash not in skip]
    counts = SweepCounts(cases=len(cases), skipped=len(cases) - len(todo))

    def done(o: CaseOutcome) -> None:
        counts.add(o)
        if on_outcome is not None:
            on_outcome(o)

    try:
        if ray is not None:
            _run_ray(todo, sink=sink, workers=workers, address=ray, done=done)
        elif workers == 1 or len(todo) <= 1:
            for c in todo:
                done(run_one(c, sink))
        else:
            _run_pool(todo, sink=sink, workers=workers, done=done)
    except KeyboardInterrupt:
        counts.interrupted = True
    return counts


def _run_pool(todo: Sequence[Case], *, sink: Sink, workers: int, done) -> None:
    ex = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=_pool_context(), initializer=_worker_init)
    try:
        pending = {ex.submit(run_one, c, sink) for c in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                done(f.result())
    except BaseException:
        ex.shutdown(wait=True, cancel_futures=True)  # running cases finish (their files are complete)
        raise
    ex.shutdown(wait=True)


def _import_ray():
    try:
        import ray  # optional extra
    except ImportError:
        raise ShipcastError("--ray needs the optional extra: pip install 'shipcast[ray]'") from None
    return ray


def _run_ray(todo: Sequence[Case], *, sink: Sink, workers: int, address: str, done) -> None:
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        env = {"env_vars": dict(WORKER_ENV)}
        if address == "auto":
            # an in-process local cluster: no dashboard, no external services
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, runtime_env=env,
                     configure_logging=False)
        else:
            ray.init(address=address, runtime_env=env, log_to_driver=False, configure_logging=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_one)
        sink_ref = ray.put(sink)
        pending = [remote.remote(c, sink_ref) for c in todo]
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for r in ready:
                    done(ray.get(r))
        except BaseException:
            for r in pending:
                ray.cancel(r)
            raise
    finally:
        if started:
            ray.shutdown()
