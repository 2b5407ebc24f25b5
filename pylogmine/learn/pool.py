"""Running the flow's independent jobs (model fits, goal classifiers, clustering algorithms) on every core, with a
time budget per model fit.

Why processes, one single-threaded job each: the flow's work is many independent fits of ~1-7 s. Threads inside a
fit (a forest's n_jobs) parallelise only that fit and leave cores idle between fits and during HistGradientBoosting,
whose OpenMP threads are capped at one anyway (their spin-waiting makes it 20x slower on a shared machine); one
fit per core keeps every core busy from the first fit to the last. Why spawned, not forked: a forked child of a
process that already ran OpenMP code can hang. Workers live across jobs and start before the datasets load, so
scikit-learn is imported once per worker while DuckDB computes the views.

A Python thread cannot be stopped, so a fit that exceeds its budget kills its worker; it is reported as a timeout and
a fresh worker takes the place. `workers=0` runs every job in this process, largest first (no budget possible).

A fit can take seconds with nothing finishing meanwhile: `on_wait` hears, every WAIT_REPORT_SECONDS that no job
ended, which jobs are running and for how long, so a progress bar names the work in hand instead of standing still.

Jobs finish in an order that depends on the machine's load. Callers key every result by its job and assemble
records in a fixed order, so what the flow writes does not depend on the scheduling.
"""

from __future__ import annotations

import heapq
import itertools
import multiprocessing as mp
import os
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any, Callable

import numpy as np

from ..errors import RunError

#: How long the pool waits with no job ending before it tells `on_wait` what is running
WAIT_REPORT_SECONDS = 2.0


@dataclass
class FitOutcome:
    status: str  # "ok", "failed" or "timeout"
    predicted: np.ndarray | None = None
    labels_true: np.ndarray | None = None
    labels_pred: np.ndarray | None = None
    error: str | None = None
    seconds: float = 0.0


def fit_and_predict(name: str, n_targets: int, seed: int, n_jobs: int | None, X_train: np.ndarray,
                    y_train: np.ndarray, X_test: np.ndarray, y_test: np.ndarray) -> FitOutcome:
    """Fit one named model and predict the test rows; the labels are filled for classifiers on bins."""
    from .models import DiscretisedClassifier, fit_predict, make_model

    started = time.perf_counter()
    try:
        model = make_model(name, n_targets, seed, n_jobs)
        fitted, predicted = fit_predict(model, X_train, y_train, X_test)
        outcome = FitOutcome("ok", predicted)
        if isinstance(fitted, DiscretisedClassifier):
            outcome.labels_true = fitted.labels(y_test)
            outcome.labels_pred = np.asarray(fitted.predict_labels(X_test))
    except Exception as error:  # reported in results.json, never hidden
        outcome = FitOutcome("failed", error=f"{type(error).__name__}: {error}".strip()[:500])
    outcome.seconds = time.perf_counter() - started
    return outcome


def default_workers() -> int:
    """One worker per core this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _serve(conn: Connection) -> None:
    from .models import (
        limited_threads,  # import scikit-learn before saying ready: not part of any budget
    )

    limited_threads(1)  # the worker's lifetime; a threadpool_limits object applies on creation
    conn.send(("ready", None))
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        fn, args = job
        try:
            conn.send(("ok", fn(*args)))
        except Exception:  # a bug in a job function: raised again in the parent with this traceback
            conn.send(("error", traceback.format_exc()))


@dataclass(order=True)
class _Job:
    rank: tuple[float, int]
    fn: Callable[..., Any] = field(compare=False)
    args: tuple[Any, ...] = field(compare=False)
    done: Callable[[Any], None] = field(compare=False)
    budget: float | None = field(compare=False, default=None)
    label: str = field(compare=False, default="")


class _Worker:
    def __init__(self) -> None:
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.ready = False
        self.job: _Job | None = None
        self.sent = 0.0

    def send(self, job: _Job) -> None:
        self.job, self.sent = job, time.perf_counter()
        self.conn.send((job.fn, job.args))

    def stop(self, kill: bool) -> None:
        if kill:
            self.process.kill()
        else:
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        self.process.join(timeout=5)
        self.conn.close()


class WorkerPool:
    """Runs submitted jobs, highest priority first, in `workers` spawned processes (default: one per core).

    `submit` queues a function call (module-level function or bound method, picklable arguments) and the callback
    that receives its result in this process; a callback may submit further jobs (a goal classifier's result
    releases the fits that use it). `submit_fit` queues `fit_and_predict` under the pool's time budget. Jobs start
    as soon as a worker is free, also while the caller is still submitting; `run` returns when every job,
    including those submitted meanwhile, is done.
    """

    def __init__(self, workers: int | None = None, budget: float | None = None) -> None:
        workers = default_workers() if workers is None else min(workers, default_workers())  # more would only queue
        self.budget = budget
        self.workers = max(workers, 1) if budget is not None else max(workers, 0)
        self._queue: list[_Job] = []
        self._order = itertools.count()
        self._pool: list[_Worker] = []
        self._pumping = False
        #: per job function: [jobs done, their wall seconds in a worker summed] (what a floor is made of)
        self.tallies: dict[str, list[float]] = {}
        #: told [(label, seconds running)] of the busy workers' jobs when none ended for WAIT_REPORT_SECONDS
        self.on_wait: Callable[[list[tuple[str, float]]], None] | None = None
        self._news = time.perf_counter()  # when a job last ended, or on_wait was last told

    def _count(self, job: _Job, seconds: float) -> None:
        tally = self.tallies.setdefault(job.fn.__name__, [0, 0.0])
        tally[0] += 1
        tally[1] += seconds
        self._news = time.perf_counter()

    @property
    def inline(self) -> bool:
        """Whether jobs run in this process (then a fit may use threads: nothing else runs beside it)."""
        return self.workers == 0

    @property
    def busy(self) -> bool:
        """Whether a job is queued or running."""
        return bool(self._queue) or any(w.job is not None for w in self._pool)

    def submit(self, fn: Callable[..., Any], *args: Any, done: Callable[[Any], None],
               priority: float = 0.0, label: str = "") -> None:
        """`label` names the job to `on_wait` (default: the function's name)."""
        self._push(_Job((-priority, next(self._order)), fn, args, done, label=label or fn.__name__))

    def submit_fit(self, args: tuple[Any, ...], done: Callable[[FitOutcome], None], priority: float = 0.0,
                   label: str = "") -> None:
        """`fit_and_predict(*args)`; past the budget, `done` gets a timeout outcome and the worker is replaced."""
        self._push(_Job((-priority, next(self._order)), fit_and_predict, args, done, self.budget,
                        label or f"fit {args[0]}"))

    def _push(self, job: _Job) -> None:
        heapq.heappush(self._queue, job)
        if not self.inline:
            self._pump(0.0)

    def start(self) -> None:
        """Spawn the workers now (they import scikit-learn while this process does something else)."""
        while len(self._pool) < self.workers:
            self._pool.append(_Worker())

    def run(self, until: Callable[[], bool] | None = None) -> None:
        """Run until every job is done or, with `until`, until it returns True with nothing left in the queue
        (the workers may still be busy): the caller then prepares more work while the last jobs run. `until` is
        asked before each wait and may submit jobs."""
        if self.inline:  # nothing runs beside the caller: every job now
            while self._queue:
                job = heapq.heappop(self._queue)
                started = time.perf_counter()
                value = job.fn(*job.args)
                self._count(job, time.perf_counter() - started)
                job.done(value)
            return
        self.start()
        while self.busy:
            if until is not None and until() and not self._queue:
                return
            now = time.perf_counter()
            deadlines = [w.sent + w.job.budget - now for w in self._pool if w.job is not None and w.job.budget]
            if self.on_wait is not None:
                deadlines.append(self._news + WAIT_REPORT_SECONDS - now)
            self._pump(max(min(deadlines), 0.0) if deadlines else None, until is not None)
            self._tell_waiting()

    def _tell_waiting(self) -> None:
        """Tell on_wait what runs, when no job ended (and it was not told) for WAIT_REPORT_SECONDS."""
        now = time.perf_counter()
        if self.on_wait is None or now - self._news < WAIT_REPORT_SECONDS:
            return
        running = [(w.job.label, now - w.sent) for w in self._pool if w.job is not None]
        if running:
            self._news = now
            self.on_wait(running)

    def _pump(self, timeout: float | None, return_when_handed_out: bool = False) -> None:
        """Hand queued jobs to free workers, then take in what arrives within `timeout` (None: until something
        does) and whatever else is already there; with `return_when_handed_out`, return at once when this
        hand-out emptied the queue (a caller waiting for that should not wait for a job to finish first).
        Callbacks run here; jobs they submit are only queued (no nesting), and handed out by this same loop."""
        if self._pumping:
            return
        self._pumping = True
        try:
            self.start()
            while True:
                queued = bool(self._queue)
                for worker in self._pool:
                    if worker.ready and worker.job is None and self._queue:
                        worker.send(heapq.heappop(self._queue))
                if return_when_handed_out and queued and not self._queue:
                    return
                waiting = {w.conn: w for w in self._pool if w.job is not None or not w.ready}
                arrived = wait(list(waiting), timeout=timeout) if waiting else []
                now = time.perf_counter()
                for worker in list(self._pool):
                    job = worker.job
                    if job is not None and job.budget and now - worker.sent > job.budget:
                        self._replace(worker)
                        self._count(job, now - worker.sent)
                        job.done(FitOutcome("timeout", error=f"exceeded the time budget of {job.budget:g} s",
                                            seconds=now - worker.sent))
                for conn in arrived:
                    if conn in waiting and waiting[conn] in self._pool:
                        self._receive(waiting[conn])
                if not arrived:
                    return
                timeout = 0.0
        finally:
            self._pumping = False

    def _receive(self, worker: _Worker) -> None:
        try:
            kind, value = worker.conn.recv()
        except (EOFError, OSError):  # the process died (killed from outside, out of memory): report, replace
            worker.process.join(timeout=1)
            job, code = worker.job, worker.process.exitcode
            self._replace(worker)
            if job is None:  # spawn runs the main script again in the child: unguarded top-level code fails there
                raise RunError(f"a fitting worker process exited while starting (exit code {code}); a script "
                                   "that runs the flow needs `if __name__ == \"__main__\":` around its top-level "
                                   "code, or workers=0 to fit in its own process")
            if job.fn is not fit_and_predict:
                raise RuntimeError(f"the worker process running {job.fn.__qualname__} exited (exit code {code})")
            self._count(job, time.perf_counter() - worker.sent)
            job.done(FitOutcome("failed", error=f"the worker process exited (exit code {code})",
                                seconds=time.perf_counter() - worker.sent))
            return
        if kind == "ready":
            worker.ready = True
            return
        job, worker.job = worker.job, None
        self._count(job, time.perf_counter() - worker.sent)
        if kind == "error":
            raise RuntimeError(f"{job.fn.__qualname__} failed in a worker process:\n{value}")
        job.done(value)

    def _replace(self, worker: _Worker) -> None:
        worker.stop(kill=True)
        self._pool[self._pool.index(worker)] = _Worker()

    def close(self) -> None:
        for worker in self._pool:  # a busy or still-starting worker has nothing to finish: killed, not waited for
            worker.stop(kill=worker.job is not None or not worker.ready)
        self._pool = []
        self._queue = []

    def __enter__(self) -> "WorkerPool":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
