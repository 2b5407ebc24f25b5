"""Fitting an estimator under a time budget, so a slow one in the sweep is reported as a timeout, not waited for.

A Python thread cannot be stopped, so the fit runs in a worker process that is killed when the budget runs out and
started again for the next estimator. The worker is spawned (not forked): a forked child of a process that already
ran OpenMP code (HistGradientBoosting) can hang. It lives across fits, so the import cost is paid once.
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np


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


def _serve(conn: Any) -> None:
    from .models import limited_threads  # import scikit-learn before saying ready: not part of any budget

    limited_threads(1)  # the worker's lifetime; a threadpool_limits object applies on creation
    conn.send("ready")
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        try:
            name, n_targets, seed, _n_jobs, *arrays = job
            # a daemon worker cannot start joblib's processes: fit single-process instead of warning every time
            conn.send(fit_and_predict(name, n_targets, seed, 1, *arrays))
        except Exception:  # pragma: no cover - the pipe itself broke
            conn.send(FitOutcome("failed", error=traceback.format_exc(limit=1)))


class BudgetRunner:
    """Runs fits in a spawned worker with a per-fit time budget; `None` budget fits in this process."""

    def __init__(self, budget: float | None) -> None:
        self.budget = budget
        self._process: Any = None
        self._conn: Any = None

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(child,), daemon=True)
        self._process.start()
        child.close()
        if not self._conn.poll(120) or self._conn.recv() != "ready":
            raise RuntimeError("the fitting worker process did not start")

    def run(self, *job: Any) -> FitOutcome:
        if self.budget is None:
            return fit_and_predict(*job)
        if self._process is None or not self._process.is_alive():
            self._start()
        started = time.perf_counter()
        self._conn.send(job)
        if self._conn.poll(self.budget):
            return self._conn.recv()
        self.close(kill=True)
        return FitOutcome("timeout", error=f"exceeded the time budget of {self.budget:g} s",
                          seconds=time.perf_counter() - started)

    def close(self, kill: bool = False) -> None:
        if self._process is None:
            return
        if kill:
            self._process.kill()
        else:
            try:
                self._conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        self._process.join(timeout=5)
        self._conn.close()
        self._process = self._conn = None

    def __enter__(self) -> "BudgetRunner":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
