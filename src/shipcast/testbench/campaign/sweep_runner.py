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

Workers: ``workers = 1`` runs in this process (a case of a plugin estimator in one worker process, so a
plugin calling ``os._exit`` or crashing cannot end the sweep); more use ``concurrent.futures.ProcessPoolExecutor`` with
a ``forkserver`` context (``spawn`` where forkserver does not exist): a fresh interpreter per worker,
no inherited MuJoCo or BLAS state.  The pool's processes never outlive the sweep
(:mod:`shipcast.testbench.campaign.lifeline`): workers ignore Ctrl-C (this process stops them), and they and
the fork server die with this process even when it is killed.  A Ctrl-C cancels the queued cases and
ends the running ones (their files are written atomically, so none is left half written) within a few
seconds.  A worker that dies (a plugin calling ``os._exit``, a crash) fails only the case it ran: the cases
that were running beside it are run again, one per fresh worker.  ``ray = "auto"`` starts an in-process local Ray cluster with
``num_cpus = workers``; any other string is a cluster address for ``ray.init(address=...)``.  Ray is
the optional extra ``shipcast[ray]``.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

from shipcast.conventions import ShipcastError
from shipcast.estimation.plugin_guard import TIMEOUT_ENV, printable

from . import lifeline
from ..run.runner import Interrupted, run_scenario
from .sweep import Case
from .truth_batch import batch_key, batch_truth, batchable

LOG = logging.getLogger(__name__)

__all__ = ["CaseOutcome", "SweepCounts", "run_cases", "run_one", "run_batch", "batches"]

Sink = Callable[[Case, object, "str | None"], None]
#: environment of every worker: one BLAS/OpenMP thread (see module doc)
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: after a Ctrl-C, running workers get this long (s) to end on SIGTERM before they are killed
STOP_GRACE_S = 2.0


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


def _one_line(exc: BaseException) -> str:
    return printable(f"{type(exc).__name__}: {exc}", limit=1000)


def run_one(case: Case, sink: Sink, engine: str = "mujoco") -> CaseOutcome:
    """Run ``case`` (truth ``engine``) and hand its Result (or its error) to ``sink``; never raises for a
    failing case (a Ctrl-C propagates, and nothing is written for the case it cut short)."""
    t0 = time.perf_counter()
    try:
        result = run_scenario(case.scenario, engine=engine)
    except Interrupted:  # Ctrl-C: no result for this case, and the sweep stops
        raise KeyboardInterrupt from None
    except Exception as exc:  # a failing case is recorded and the sweep goes on
        msg = _one_line(exc)
        LOG.warning("case %d (%s) failed: %s", case.index, case.config_hash, msg)
        sink(case, None, msg)
        return CaseOutcome(case.index, case.config_hash, "failed", msg, time.perf_counter() - t0)
    sink(case, result, None)
    return CaseOutcome(case.index, case.config_hash, "ok", "", time.perf_counter() - t0)


def run_batch(cases: Sequence[Case], sink: Sink, engine: str = "mujoco") -> list[CaseOutcome]:
    """Run ``cases`` with their truths as hulls of one MuJoCo model (:mod:`shipcast.testbench.run.truth_batch`),
    then score each (``run_scenario(scn, truth=...)``) and hand it to ``sink``.  If the batched truth fails,
    every case runs alone, so each failure is recorded with its own error.  With ``engine`` other than MuJoCo
every case runs alone."""
    if len(cases) == 1 or engine != "mujoco":
        return [run_one(c, sink, engine) for c in cases]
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
        except Interrupted:
            raise KeyboardInterrupt from None
        except Exception as exc:
            msg = _one_line(exc)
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


def _worker_init(parent_pid: int, env: dict[str, str]) -> None:
    for k, v in WORKER_ENV.items():
        os.environ.setdefault(k, v)
    os.environ.update(env)  # this process's settings now, not the fork server's from when it started
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the sweep's process decides what a Ctrl-C stops
    lifeline.die_with(parent_pid)


def _settings() -> dict[str, str]:
    """The environment settings a worker takes from this process (the plugin timeout)."""
    return {k: os.environ[k] for k in (TIMEOUT_ENV,) if k in os.environ}


def _pool_context():
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("forkserver" if "forkserver" in methods else "spawn")
    if ctx.get_start_method() == "forkserver":  # the fork server, too, dies with the process that started it
        ctx.set_forkserver_preload(["__main__", lifeline.PRELOAD])
    return ctx


def run_cases(cases: Sequence[Case], *, sink: Sink, workers: int = 1, ray: str | None = None,
              skip: Iterable[str] = (), on_outcome: Callable[[CaseOutcome], None] | None = None,
              hulls: int = 1, engine: str = "mujoco") -> SweepCounts:
    """Run every case whose ``config_hash`` is not in ``skip``; returns the :class:`SweepCounts`.

    ``workers`` ≥ 1 processes (or Ray CPUs); ``ray`` None (process pool), "auto" or an address.
    ``hulls`` > 1 runs up to that many cases' truths as hulls of one MuJoCo model per task (equal to the
    one-hull truth to round-off, ~1e-14, not to the bit: compare tables of the same ``hulls``).
    ``on_outcome`` is called in this process as each case ends (progress).  A Ctrl-C stops the sweep:
    cases not started are not run, running ones are stopped, the counts say ``interrupted``; every finished
    case has its files.  ``engine``: the truth engine of every case ("mujoco" or "linear").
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
            _run_ray(groups, sink=sink, workers=workers, address=ray, done=done, engine=engine)
        elif not any(_is_plugin(c) for c in todo) and (workers == 1 or len(groups) <= 1):
            for g in groups:
                for o in run_batch(g, sink, engine):
                    done(o)
        else:
            _run_pool(groups, sink=sink, workers=workers, done=done, engine=engine)
    except KeyboardInterrupt:
        counts.interrupted = True
    return counts


def _is_plugin(case: Case) -> bool:
    """A case whose estimator is a plugin (an import path or a file): it runs in a worker process even with
    one worker, so that a plugin that ends its process ends only its case."""
    return ":" in case.estimator


def _run_pool(groups: Sequence[Sequence[Case]], *, sink: Sink, workers: int, done, engine: str) -> None:
    broken = _pool_round(groups, sink=sink, workers=workers, done=done, engine=engine)
    if broken:  # a worker died: the cases it took down run again; twice broken, each runs in a worker of its own
        broken = _pool_round(broken, sink=sink, workers=workers, done=done, engine=engine)
    for g in broken:
        if _pool_round([g], sink=sink, workers=1, done=done, engine=engine):
            for c in g:  # it killed its own worker: that is this case's failure
                msg = ("the worker process died while running this case (os._exit, a crash or the memory limit: "
                       "a process-level failure of the estimator or the truth)")
                LOG.warning("case %d (%s) failed: %s", c.index, c.config_hash, msg)
                sink(c, None, msg)
                done(CaseOutcome(c.index, c.config_hash, "failed", msg, 0.0))


def _pool_round(groups: Sequence[Sequence[Case]], *, sink: Sink, workers: int, done, engine: str) -> list:
    """Run ``groups`` on one pool; returns the groups whose worker died (the pool broke) unfinished."""
    ex = ProcessPoolExecutor(max_workers=min(workers, len(groups)), mp_context=_pool_context(),
                             initializer=_worker_init, initargs=(os.getpid(), _settings()))
    broken = []
    try:
        futures = {ex.submit(run_batch, g, sink, engine): g for g in groups}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                try:
                    outcomes = f.result()
                except BrokenProcessPool:
                    broken.append(futures[f])
                    continue
                for o in outcomes:
                    done(o)
    except BaseException:
        _stop_pool(ex)
        raise
    if broken:
        _stop_pool(ex)
    else:
        ex.shutdown(wait=True)
    return sorted(broken, key=lambda g: g[0].index)


def _stop_pool(ex: ProcessPoolExecutor) -> None:
    """Cancel the queued cases and end the workers now: SIGTERM, then SIGKILL after :data:`STOP_GRACE_S`
    (a second Ctrl-C meanwhile is ignored, so no worker is left running)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        previous = None
    try:
        procs = list((getattr(ex, "_processes", None) or {}).values())
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + STOP_GRACE_S
        for p in procs:
            p.join(max(0.0, deadline - time.monotonic()))
        for p in procs:
            if p.is_alive():
                p.kill()
                p.join(1.0)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def _import_ray():
    try:
        import ray  # optional extra
    except ImportError:
        raise ShipcastError("--ray needs the optional extra: pip install 'shipcast[ray]'") from None
    return ray


def _run_ray(groups: Sequence[Sequence[Case]], *, sink: Sink, workers: int, address: str, done,
             engine: str = "mujoco") -> None:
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
        pending = [remote.remote(list(g), sink_ref, engine) for g in groups]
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
