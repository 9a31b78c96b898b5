"""Independent pieces of a diagnosis on the machine's cores, with the serial result.

A diagnosis spends its time in simulations, and several of its steps are independent per
run (locating each run's nuisances) or per candidate (the trial fits of one selection round,
the two end moves of a damage segment). :func:`run_all` runs such tasks in forked worker
processes and returns their results in task order. Each task computes from the state the
parent held when the workers were forked and returns plain data, so the numbers are those
of the serial loop whatever the number of workers: only the simulation caches the workers
fill are not shared back (the parent simulates again what it needs later).

Workers: ``GRILLAGE_DIAGNOSIS_JOBS`` when set; otherwise this process's core plus the idle
ones (the cores it may use less the one-minute load average, which counts this process), at
most two: a second worker on a core another job holds only slows both (measured on case_07
with one core taken by another job: 93 s serial, 141 s with two workers). One (serial)
inside a worker process of a pool, where a pool of its own would oversubscribe the cores,
and where ``fork`` is not available.
"""
from __future__ import annotations

import multiprocessing as mp
import os

_TASKS = None


def _call(i):
    return _TASKS[i]()


def n_jobs() -> int:
    env = os.environ.get("GRILLAGE_DIAGNOSIS_JOBS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            raise ValueError(f"GRILLAGE_DIAGNOSIS_JOBS: expected a whole number of worker "
                             f"processes, got {env!r}") from None
    if "fork" not in mp.get_all_start_methods():
        return 1
    if mp.current_process().daemon or mp.parent_process() is not None:
        return 1
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:
        n = os.cpu_count() or 1
    try:
        idle = n - os.getloadavg()[0]
    except OSError:
        idle = 0.0
    return max(1, min(2, n, int(round(1.0 + idle))))


def run_all(tasks, jobs=None):
    """``[t() for t in tasks]``, on up to ``jobs`` forked workers (default :func:`n_jobs`)."""
    global _TASKS
    n = n_jobs() if jobs is None else jobs
    n = min(n, len(tasks))
    if n <= 1:
        return [t() for t in tasks]
    _TASKS = tasks
    try:
        with mp.get_context("fork").Pool(n) as pool:
            return pool.map(_call, range(len(tasks)), chunksize=1)
    finally:
        _TASKS = None
