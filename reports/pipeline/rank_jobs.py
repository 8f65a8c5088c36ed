"""The pool's jobs over the ranks of an mpirun (make compare MPI=K), one process per rank:

    mpirun -np K python3 rank_jobs.py JOBS RESULTS PYTHON_DIR [SIMD]

JOBS is a pickle of (the module's function name, its keyword arguments) pairs; each job runs on whichever
rank is free (forcelab.farm), and rank 0 writes their results to RESULTS, a pickle in the jobs' order,
printing each job's index on stdout as it comes in. The results are the module's, so the same bits as in
the pool."""
import os
import pickle
import sys


def main():
    jobs_path, results_path, python_dir = sys.argv[1:4]
    simd = sys.argv[4] if len(sys.argv) > 4 else ""
    sys.path.insert(0, python_dir)
    import forcelab
    rank, _ = forcelab.start_ranks()
    if simd:
        forcelab.choose_simd(simd)
    with open(jobs_path, "rb") as f:
        jobs = pickle.load(f)

    def work(k):
        function, kwargs = jobs[k]
        return pickle.dumps(getattr(forcelab, function)(**kwargs))

    results = forcelab.farm(len(jobs), work, lambda k: print(k, flush=True))
    if rank == 0:
        with open(results_path + ".part", "wb") as f:
            pickle.dump([pickle.loads(r) for r in results], f)
        os.replace(results_path + ".part", results_path)
    forcelab.stop_ranks()


if __name__ == "__main__":
    main()
