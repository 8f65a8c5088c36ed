"""Independent jobs on the Python module in one worker process per core, each on 1 OpenMP thread: for the
small scenes of the sweep and the stability maps two single-threaded runs side by side cost less than two
runs one after the other on two threads. Results are the same bits either way (forcelab's sums do not
depend on the thread count)."""
import concurrent.futures
import multiprocessing
import os
import sys

_module = None  # the worker's forcelab module


def _start(python_dir, simd):
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")
    sys.path.insert(0, python_dir)
    global _module
    import forcelab
    _module = forcelab
    if simd:
        forcelab.choose_simd(simd)


def _call(job):
    function, kwargs = job
    return getattr(_module, function)(**kwargs)


def run_jobs(jobs, costs, python_dir, simd, progress, what="runs"):
    """Each job (the module's function name, its keyword arguments) in the pool, the dearest (by `costs`,
    any unit) first so that the last to finish is a short one; their results in the jobs' order. The
    progress is the share of the summed cost done."""
    results = [None] * len(jobs)
    total, done, finished = float(sum(costs)) or 1.0, 0.0, 0
    workers = min(os.cpu_count() or 1, max(1, len(jobs)))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers,
                                                mp_context=multiprocessing.get_context("spawn"),
                                                initializer=_start, initargs=(python_dir, simd)) as pool:
        order = sorted(range(len(jobs)), key=lambda k: -costs[k])
        futures = {pool.submit(_call, jobs[k]): k for k in order}
        for future in concurrent.futures.as_completed(futures):
            k = futures[future]
            results[k] = future.result()
            done += costs[k]
            finished += 1
            progress.update(done / total, f"{finished}/{len(jobs)} {what}")
    return results
