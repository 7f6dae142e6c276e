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

Local workers are bounded by the machine (`check_workers`): more than its cores is an error (a
simulation keeps one core busy; more processes only share them), more than its available memory
holds (WORKER_MEMORY_MB per worker, `DLOMIMIC_WORKER_MEMORY_MB` to change it) is reduced to what
fits, with a `WorkersReducedWarning`.

Ctrl-C (KeyboardInterrupt) stops a run promptly with any executor: every finished trial is stored,
trials not started are cancelled, running ones are stopped (local worker processes ignore SIGINT
and are terminated by the scheduling process; Dask tasks are cancelled), and `TrialsInterrupted`
(a KeyboardInterrupt) says "interrupted after N of M trials; re-run the same command to resume".
"""
from __future__ import annotations

import concurrent.futures
import contextlib
import json
import os
import multiprocessing
import signal
import time
import warnings
from pathlib import Path
from typing import Callable, Sequence

from .._core import ParameterError
from .cache import ExperimentError, TrialCache, TrialRecord, record_line
from .trials import TrialFunction, TrialSpec, run_execution_trial

__all__ = ["run_trials", "TrialProgress", "timed_call", "check_workers", "TrialsInterrupted", "WorkersReducedWarning",
           "WORKER_MEMORY_MB"]

#: Resident memory of one local worker running the simulation [MB]: measured about 450 MB (the
#: scene, the renderer and the recorded streams); DLOMIMIC_WORKER_MEMORY_MB overrides it.
WORKER_MEMORY_MB = 450.0


class TrialsInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped `run_trials`; the finished trials are stored. The message says how many."""


class WorkersReducedWarning(UserWarning):
    """`run_trials` starts fewer local workers than asked: the available memory holds no more."""


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))  # the cores this process may use
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _available_memory_mb() -> float | None:
    """MemAvailable of /proc/meminfo [MB]; None where there is no such file."""
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def _worker_memory_mb() -> float:
    text = os.environ.get("DLOMIMIC_WORKER_MEMORY_MB")
    if text is None:
        return WORKER_MEMORY_MB
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0.0 and value < float("inf")):
        raise ParameterError(f"DLOMIMIC_WORKER_MEMORY_MB must be a number of megabytes > 0; got {text!r}")
    return value


def check_workers(workers: int) -> int:
    """The number of local worker processes to start for `workers`: ParameterError if it is more
    than the machine's cores; reduced, with a WorkersReducedWarning, to what the available memory
    holds at WORKER_MEMORY_MB per worker (at least 1)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an int >= 1; got {workers!r}")
    cores = _cores()
    if workers > cores:
        raise ParameterError(f"workers = {workers} is more than the {cores} cores of this machine; use at "
                             f"most --workers {cores} (each worker keeps one core busy)")
    available, per_worker = _available_memory_mb(), _worker_memory_mb()
    if workers > 1 and available is not None:
        fits = max(1, int(available // per_worker))
        if workers > fits:
            warnings.warn(WorkersReducedWarning(
                f"starting {fits} workers instead of {workers}: {available:.0f} MB of memory is available "
                f"and a worker needs about {per_worker:.0f} MB"), stacklevel=3)
            return fits
    return workers


def timed_call(trial_function: TrialFunction, spec: TrialSpec) -> tuple[dict, float, float]:
    """Run one trial; return (result dict, wall time [s], CPU time of the process [s]).
    Module-level so that it pickles."""
    start, cpu = time.perf_counter(), time.process_time()
    result = dict(trial_function(spec))
    return result, time.perf_counter() - start, time.process_time() - cpu


#: A report of a run's progress: on_trial(done, total, record) after each finished trial (its
#: record) and once at the start (done: what the cache already held; record None).
TrialProgress = Callable[[int, int, "dict | None"], None]


def run_trials(specs: Sequence[TrialSpec], trial_function: TrialFunction = run_execution_trial, *,
               cache: TrialCache | str | Path | None = None, workers: int = 1, scheduler: str | None = None,
               on_trial: TrialProgress | None = None) -> list[dict]:
    """Records (see `TrialCache.append`) for `specs`, in order; runs only what `cache` lacks.

    `on_trial(done, total, record)`: called once at the start with the trials the cache holds
    (record None) and after each trial that finished, with its record (the command line draws it
    as a progress bar).

    A trial that raises (or whose worker process dies) stops the run with `ExperimentError` naming
    its spec; trials not yet started are cancelled, those finished or running at that moment are
    stored in the cache. Holds the cache's lock for the whole run. `workers` is bounded by the
    machine (`check_workers`). Ctrl-C raises `TrialsInterrupted` after storing what finished."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an int >= 1; got {workers!r}")
    if scheduler is not None and not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ParameterError(f"scheduler must be an address like tcp://HOST:PORT; got {scheduler!r}")
    if scheduler is None:
        workers = check_workers(workers)
    if cache is None:
        return _run(specs, trial_function, None, workers, scheduler, on_trial)
    if not isinstance(cache, TrialCache):
        cache = TrialCache(cache)
    with cache.exclusive():
        return _run(specs, trial_function, cache, workers, scheduler, on_trial)


def _run(specs, trial_function, cache, workers, scheduler, on_trial) -> list[dict]:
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
            store[spec.key] = TrialRecord(json.loads(record_line(spec, result, wall_s, cpu_s)))
        if on_trial is not None:
            on_trial(len(store), len(seen), store[spec.key])

    if on_trial is not None:
        on_trial(len(store), len(seen), None)
    try:
        if pending:
            if scheduler is not None:
                _run_dask(pending, trial_function, scheduler, finish)
            elif workers == 1:
                for spec in pending:
                    finish(spec, _guarded(trial_function, spec))
            else:
                _run_processes(pending, trial_function, workers, finish)
    except KeyboardInterrupt:
        resume = ("re-run the same command to resume" if cache is not None
                  else "nothing was cached (run with a cache to resume)")
        raise TrialsInterrupted(f"interrupted after {len(store)} of {len(seen)} trials; {resume}") from None
    return [store[spec.key] for spec in specs]


def _failure(spec: TrialSpec, error: BaseException) -> ExperimentError:
    return ExperimentError(f"trial {spec.condition} seed {spec.seed} ({spec.key}) failed: "
                           f"{type(error).__name__}: {error}")


def _guarded(trial_function: TrialFunction, spec: TrialSpec) -> tuple[dict, float, float]:
    try:
        return timed_call(trial_function, spec)
    except Exception as error:  # noqa: BLE001 - re-raised with the spec named
        raise _failure(spec, error) from error


def _collect(futures: dict, finish, cancel_pending, wait) -> None:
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


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C reaches the whole process group; the scheduling process alone
    decides (it stores what finished, then terminates the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _store_finished(futures: dict, finish) -> None:
    """Store the futures that finished successfully but were not collected yet."""
    for future, spec in futures.items():
        if future.done() and not future.cancelled() and future.exception() is None:
            with contextlib.suppress(Exception):
                finish(spec, future.result())


def _run_processes(pending: Sequence[TrialSpec], trial_function: TrialFunction, workers: int, finish) -> None:
    context = multiprocessing.get_context("spawn")
    with _worker_environment():  # the workers start with the first submit
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=context,
                                                      initializer=_ignore_sigint)
        futures = {pool.submit(timed_call, trial_function, spec): spec for spec in pending}
    stored: set = set()

    def store(spec, outcome) -> None:
        stored.add(spec.key)
        finish(spec, outcome)

    def cancel_pending() -> None:
        for future in futures:
            future.cancel()  # only those not yet running

    try:
        _collect(futures, store, cancel_pending, concurrent.futures.as_completed)
    except KeyboardInterrupt:
        # Keep what finished, drop what has not started, stop what runs: no waiting for it.
        for future in futures:
            future.cancel()
        _store_finished({f: s for f, s in futures.items() if s.key not in stored}, finish)
        for process in list((getattr(pool, "_processes", None) or {}).values()):  # no public API before 3.14
            with contextlib.suppress(Exception):
                process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(pending: Sequence[TrialSpec], trial_function: TrialFunction, scheduler: str, finish) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as error:  # pragma: no cover - distributed is a declared Debian dependency
        raise ParameterError(f"--scheduler needs Dask's distributed package: {error}") from None
    with Client(scheduler) as client, client.as_current():
        submitted = client.map(timed_call, [trial_function] * len(pending), pending, pure=False)
        futures = dict(zip(submitted, pending))
        stored: set = set()

        def store(spec, outcome) -> None:
            stored.add(spec.key)
            finish(spec, outcome)

        try:
            # Dask cannot tell queued from running tasks here: after a failure the remaining ones run on.
            _collect(futures, store, lambda: None, as_completed)
        except KeyboardInterrupt:
            client.cancel([f for f in submitted if f.status != "finished"])
            for future in submitted:
                spec = futures[future]
                if future.status == "finished" and spec.key not in stored:
                    with contextlib.suppress(Exception):
                        finish(spec, future.result(timeout=5))
            raise
        except BaseException:
            client.cancel(submitted)
            raise
