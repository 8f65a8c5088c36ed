"""Independent jobs on the Python module in one worker process per core, each on 1 OpenMP thread: for the
small scenes of the sweep and the stability maps two single-threaded runs side by side cost less than two
runs one after the other on two threads. Results are the same bits either way (forcelab's sums do not
depend on the thread count). With ranks (make compare MPI=K), the jobs go to the ranks of an mpirun
instead (rank_jobs.py), each on whichever rank is free, with the same results."""
import concurrent.futures
import multiprocessing
import os
import pickle
import subprocess
import sys
import tempfile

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


def run_jobs(jobs, costs, python_dir, simd, progress, what="runs", ranks=0):
    """Each job (the module's function name, its keyword arguments) in the pool, or over `ranks` ranks of
    an mpirun, the dearest (by `costs`, any unit) first so that the last to finish is a short one; their
    results in the jobs' order. The progress is the share of the summed cost done."""
    if ranks > 1:
        return run_on_ranks(jobs, costs, python_dir, simd, progress, what, ranks)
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


def run_on_ranks(jobs, costs, python_dir, simd, progress, what, ranks):
    """run_jobs over the ranks of `mpirun -np ranks` (rank_jobs.py)."""
    order = sorted(range(len(jobs)), key=lambda k: -costs[k])
    total, done = float(sum(costs)) or 1.0, 0.0
    env = dict(os.environ, OMP_WAIT_POLICY=os.environ.get("OMP_WAIT_POLICY", "passive"))
    if os.geteuid() == 0:  # Open MPI will not start as root unless told twice
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with tempfile.TemporaryDirectory() as work:
        jobs_path, results_path = os.path.join(work, "jobs.pickle"), os.path.join(work, "results.pickle")
        with open(jobs_path, "wb") as f:
            pickle.dump([jobs[k] for k in order], f)
        command = ["mpirun", "-q", "--oversubscribe", "-np", str(ranks), sys.executable,
                   os.path.join(os.path.dirname(os.path.abspath(__file__)), "rank_jobs.py"), jobs_path,
                   results_path, python_dir] + ([simd] if simd else [])
        with subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env) as p:
            for finished, line in enumerate(p.stdout, 1):
                done += costs[order[int(line)]]
                progress.update(done / total, f"{finished}/{len(jobs)} {what} on {ranks} ranks")
        if p.returncode != 0:
            sys.exit(f"report: {' '.join(command[:6])} ... exited {p.returncode}")
        with open(results_path, "rb") as f:
            ranked = pickle.load(f)
    results = [None] * len(jobs)
    for k, r in zip(order, ranked):
        results[k] = r
    return results
