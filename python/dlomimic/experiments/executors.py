"""Run many trials: in this process, on local worker processes, or on a Dask cluster.

`run_trials(specs, trial_function, cache=..., workers=W, scheduler=None)` skips what the cache
already holds, runs the rest, stores every trial the moment it finishes (so an interrupted run
resumes where it stopped) and returns the records in the order of `specs`. Each trial is a pure
function of its spec (the seed fixes the perturbation and the noise), so the records do not depend
on the number of workers, their order of completion or the executor.

- `workers=1`, no scheduler: in this process, one after the other.
- `workers>1`: a `ProcessPoolExecutor` with the "spawn" start method: every worker starts a fresh
  interpreter, so no MuJoCo or OpenGL state is ever forked mid-use; the workers get one BLAS /
  OpenMP / llvmpipe thread each (WORKER_THREAD_ENV) unless those variables are set.
- `scheduler="tcp://HOST:PORT"`: a `distributed.Client` on that scheduler (Debian's
  python3-distributed); the workers must be able to import dlomimic and the trial function, and
  must see the demonstration file at the same path.
"""
from __future__ import annotations

import concurrent.futures
import contextlib
import json
import os
import multiprocessing
import time
from pathlib import Path
from typing import Sequence

from .._core import ParameterError
from .cache import ExperimentError, TrialCache, record_line
from .trials import TrialFunction, TrialSpec, run_execution_trial

__all__ = ["run_trials", "timed_call"]


def timed_call(trial_function: TrialFunction, spec: TrialSpec) -> tuple[dict, float, float]:
    """Run one trial; return (result dict, wall time [s], CPU time of the process [s]).
    Module-level so that it pickles."""
    start, cpu = time.perf_counter(), time.process_time()
    result = dict(trial_function(spec))
    return result, time.perf_counter() - start, time.process_time() - cpu


def _progress(total: int, initial: int, enabled: bool, description: str):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, disable=not enabled, desc=description, unit="trial",
                dynamic_ncols=True, smoothing=0.1)


def run_trials(specs: Sequence[TrialSpec], trial_function: TrialFunction = run_execution_trial, *,
               cache: TrialCache | str | Path | None = None, workers: int = 1, scheduler: str | None = None,
               progress: bool = True, description: str = "trials") -> list[dict]:
    """Records (see `TrialCache.append`) for `specs`, in order; runs only what `cache` lacks.

    A trial that raises (or whose worker process dies) stops the run with `ExperimentError` naming
    its spec; trials not yet started are cancelled, those finished or running at that moment are
    stored in the cache. Holds the cache's lock for the whole run."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an int >= 1; got {workers!r}")
    if scheduler is not None and not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ParameterError(f"scheduler must be an address like tcp://HOST:PORT; got {scheduler!r}")
    if cache is None:
        return _run(specs, trial_function, None, workers, scheduler, progress, description)
    if not isinstance(cache, TrialCache):
        cache = TrialCache(cache)
    with cache.exclusive():
        return _run(specs, trial_function, cache, workers, scheduler, progress, description)


def _run(specs, trial_function, cache, workers, scheduler, progress, description) -> list[dict]:
    store: dict[str, dict] = {}
    pending: list[TrialSpec] = []
    seen: set[str] = set()
    for spec in specs:
        if spec.key in seen:
            continue
        seen.add(spec.key)
        if cache is not None and spec.key in cache:
            store[spec.key] = cache.get(spec.key)
        else:
            pending.append(spec)

    def finish(spec: TrialSpec, outcome: tuple[dict, float, float]) -> None:
        result, wall_s, cpu_s = outcome
        if cache is not None:
            store[spec.key] = cache.append(spec, result, wall_s, cpu_s)
        else:
            store[spec.key] = json.loads(record_line(spec, result, wall_s, cpu_s))

    bar = _progress(len(seen), len(seen) - len(pending), progress, description)
    try:
        if pending:
            if scheduler is not None:
                _run_dask(pending, trial_function, scheduler, finish, bar)
            elif workers == 1:
                for spec in pending:
                    finish(spec, _guarded(trial_function, spec))
                    bar.update(1)
            else:
                _run_processes(pending, trial_function, workers, finish, bar)
    finally:
        bar.close()
    return [store[spec.key] for spec in specs]


def _failure(spec: TrialSpec, error: BaseException) -> ExperimentError:
    return ExperimentError(f"trial {spec.condition} seed {spec.seed} ({spec.key}) failed: "
                           f"{type(error).__name__}: {error}")


def _guarded(trial_function: TrialFunction, spec: TrialSpec) -> tuple[dict, float, float]:
    try:
        return timed_call(trial_function, spec)
    except Exception as error:  # noqa: BLE001 - re-raised with the spec named
        raise _failure(spec, error) from error


def _collect(futures: dict, finish, bar, cancel_pending, wait) -> None:
    """Store results as they complete. After a failing trial: cancel what has not started, still
    store the trials that were running (they finish; nothing finished is lost), then raise."""
    failure: ExperimentError | None = None
    for future in wait(list(futures)):
        spec = futures[future]
        if future.cancelled():
            continue
        try:
            outcome = future.result()
        except Exception as error:  # noqa: BLE001 - re-raised below, naming the spec
            if failure is None:
                failure = _failure(spec, error)
                failure.__cause__ = error
                cancel_pending()
            continue
        finish(spec, outcome)
        bar.update(1)
    if failure is not None:
        raise failure


#: One thread per worker process for the libraries that would otherwise start one per core (BLAS,
#: OpenMP, Mesa's llvmpipe renderer): W workers on W cores must not oversubscribe them. Set only
#: where the user has not set them (as Dask's nanny does for its workers).
WORKER_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "LP_NUM_THREADS": "1"}


@contextlib.contextmanager
def _worker_environment():
    added = {k: v for k, v in WORKER_THREAD_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for key in added:
            os.environ.pop(key, None)


def _run_processes(pending: Sequence[TrialSpec], trial_function: TrialFunction, workers: int, finish, bar) -> None:
    context = multiprocessing.get_context("spawn")
    with _worker_environment(), concurrent.futures.ProcessPoolExecutor(max_workers=min(workers, len(pending)),
                                                mp_context=context) as pool:
        futures = {pool.submit(timed_call, trial_function, spec): spec for spec in pending}

        def cancel_pending() -> None:
            for future in futures:
                future.cancel()  # only those not yet running

        try:
            _collect(futures, finish, bar, cancel_pending, concurrent.futures.as_completed)
        except KeyboardInterrupt:
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _run_dask(pending: Sequence[TrialSpec], trial_function: TrialFunction, scheduler: str, finish, bar) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as error:  # pragma: no cover - distributed is a declared Debian dependency
        raise ParameterError(f"--scheduler needs Dask's distributed package: {error}") from None
    with Client(scheduler) as client, client.as_current():
        submitted = client.map(timed_call, [trial_function] * len(pending), pending, pure=False)
        futures = dict(zip(submitted, pending))
        try:
            # Dask cannot tell queued from running tasks here: after a failure the remaining ones run on.
            _collect(futures, finish, bar, lambda: None, as_completed)
        except BaseException:
            client.cancel(submitted)
            raise
