"""Run the cases of a sweep: in this process, on a local process pool, or on a Ray cluster.

Each case is :func:`shipcast.testbench.run.runner.run_scenario` of its resolved scenario; its random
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

from ..run.runner import run_scenario
from .sweep import Case
from ..run.truth_batch import batch_key, batch_truth, batchable

LOG = logging.getLogger(__name__)

__all__ = ["CaseOutcome", "SweepCounts", "run_cases", "run_one", "run_batch", "batches"]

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


def run_batch(cases: Sequence[Case], sink: Sink) -> list[CaseOutcome]:
    """Run ``cases`` with their truths as hulls of one MuJoCo model (:mod:`shipcast.testbench.run.truth_batch`),
    then score each (``run_scenario(scn, truth=...)``) and hand it to ``sink``.  If the batched truth fails,
    every case runs alone, so each failure is recorded with its own error."""
    if len(cases) == 1:
        return [run_one(cases[0], sink)]
    t0 = time.perf_counter()
    try:
        tds = batch_truth([c.scenario for c in cases])
    except Exception as exc:
        LOG.warning("batched truth of %d cases failed (%s: %s); running them one by one", len(cases),
                    type(exc).__name__, exc)
        return [run_one(c, sink) for c in cases]
    t_truth = (time.perf_counter() - t0) / len(cases)
    out = []
    for c, td in zip(cases, tds):
        t1 = time.perf_counter()
        try:
            result = run_scenario(c.scenario, truth=td)
        except Exception as exc:
            msg = " ".join(f"{type(exc).__name__}: {exc}".split())
            LOG.warning("case %d (%s) failed: %s", c.index, c.config_hash, msg)
            sink(c, None, msg)
            out.append(CaseOutcome(c.index, c.config_hash, "failed", msg, t_truth + time.perf_counter() - t1))
            continue
        sink(c, result, None)
        out.append(CaseOutcome(c.index, c.config_hash, "ok", "", t_truth + time.perf_counter() - t1))
    return out


def batches(cases: Sequence[Case], hulls: int) -> list[list[Case]]:
    """Groups of at most ``hulls`` cases that can share one K-hull model, in case order within a group;
    cases that cannot be batched (not the DD-963 truth) are groups of one."""
    groups: dict[tuple, list[Case]] = {}
    out: list[list[Case]] = []
    for c in cases:
        if hulls <= 1 or not batchable(c.scenario):
            out.append([c])
            continue
        g = groups.setdefault(batch_key(c.scenario), [])
        g.append(c)
        if len(g) == hulls:
            out.append(list(g))
            g.clear()
    out.extend(list(g) for g in groups.values() if g)
    return out


def _worker_init() -> None:
    for k, v in WORKER_ENV.items():
        os.environ.setdefault(k, v)


def _pool_context():
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


def run_cases(cases: Sequence[Case], *, sink: Sink, workers: int = 1, ray: str | None = None,
              skip: Iterable[str] = (), on_outcome: Callable[[CaseOutcome], None] | None = None,
              hulls: int = 1) -> SweepCounts:
    """Run every case whose ``config_hash`` is not in ``skip``; returns the :class:`SweepCounts`.

    ``workers`` ≥ 1 processes (or Ray CPUs); ``ray`` None (process pool), "auto" or an address.
    ``hulls`` > 1 runs up to that many cases' truths as hulls of one MuJoCo model per task (equal to the
    one-hull truth to round-off, ~1e-14, not to the bit: compare tables of the same ``hulls``).
    ``on_outcome`` is called in this process as each case ends (progress).  A Ctrl-C stops the sweep:
    cases not started are not run, the counts say ``interrupted``; every finished case has its files.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ShipcastError(f"--workers must be a positive integer, got {workers!r}")
    if isinstance(hulls, bool) or not isinstance(hulls, int) or hulls < 1:
        raise ShipcastError(f"--hulls must be a positive integer, got {hulls!r}")
    skip = set(skip)
    todo = [c for c in cases if c.config_hash not in skip]
    counts = SweepCounts(cases=len(cases), skipped=len(cases) - len(todo))

    def done(o: CaseOutcome) -> None:
        counts.add(o)
        if on_outcome is not None:
            on_outcome(o)

    groups = batches(todo, hulls)
    try:
        if ray is not None:
            _run_ray(groups, sink=sink, workers=workers, address=ray, done=done)
        elif workers == 1 or len(groups) <= 1:
            for g in groups:
                for o in run_batch(g, sink):
                    done(o)
        else:
            _run_pool(groups, sink=sink, workers=workers, done=done)
    except KeyboardInterrupt:
        counts.interrupted = True
    return counts


def _run_pool(groups: Sequence[Sequence[Case]], *, sink: Sink, workers: int, done) -> None:
    ex = ProcessPoolExecutor(max_workers=min(workers, len(groups)), mp_context=_pool_context(),
                             initializer=_worker_init)
    try:
        pending = {ex.submit(run_batch, g, sink) for g in groups}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                for o in f.result():
                    done(o)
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


def _run_ray(groups: Sequence[Sequence[Case]], *, sink: Sink, workers: int, address: str, done) -> None:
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
        remote = ray.remote(num_cpus=1, max_retries=0)(run_batch)
        sink_ref = ray.put(sink)
        pending = [remote.remote(list(g), sink_ref) for g in groups]
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for r in ready:
                    for o in ray.get(r):
                        done(o)
        except BaseException:
            for r in pending:
                ray.cancel(r)
            raise
    finally:
        if started:
            ray.shutdown()
