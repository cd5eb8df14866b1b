"""Running the report's independent pieces (one per analysis × response, the best-configuration
search, the accuracy section) on every core.

Each piece is pure CPU (ANOVA, Tukey critical values, matplotlib drawing) and independent of the
others, so forked worker processes divide the wall time by the number of cores. Where fork is
not available, or one core or one piece is all there is, they run in this process.

The standard library's process pool with a fork context is what serves here, not joblib: its
default (loky) backend starts fresh interpreters that import matplotlib, scipy and pandas again,
seconds per worker, and its fork-based backend is this same pool. So the product does not
depend on joblib.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from doe.core.cpus import default_jobs

from .cache import MISSING


def _call(job):
    function, args = job
    return function(*args)


def run_cached(calls: list[tuple], keys: list[str | None], jobs: int | None = None,
               cache=None) -> list:
    """`run_all`, taking from `cache` (analysis.report.cache.ResultCache) the results of the
    calls whose key it holds and storing the others'; a None key is never cached."""
    if cache is None:
        return run_all(calls, jobs)
    results = [cache.get(key) if key is not None else MISSING for key in keys]
    todo = [i for i, result in enumerate(results) if result is MISSING]
    for i, result in zip(todo, run_all([calls[i] for i in todo], jobs)):
        results[i] = result
        if keys[i] is not None:
            cache.put(keys[i], result)
    return results


def run_all(calls: list[tuple], jobs: int | None = None) -> list:
    """`[f(*args) for f, args in calls]`, in order, on up to `jobs` processes."""
    if not calls:
        return []
    jobs = min(jobs or default_jobs(), len(calls))
    if jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [_call(call) for call in calls]
    # fork: the workers start with everything already imported (spawn would re-import
    # matplotlib, scipy and pandas in each, seconds of start-up per worker)
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(jobs, mp_context=context) as pool:
        return list(pool.map(_call, calls))
