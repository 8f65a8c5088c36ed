"""forcelab's comparison report, the pipeline behind `make compare`, as stages:

  machine    CPU, compiler, flags, threads, commit, date (machine.py)
  bench      the seed scene's step for every model at several particle counts, 1 and 2 threads
             (forcelab_bench, Google Benchmark JSON; bench.py)
  sweep      the work-precision sweep of every validation case (sweep.py, accuracy.py)
  stability  each model's stability map and critical dt per integrator and stiffness, and its critical dt
             on the seed scene's own state (stability.py)
  pictures   side views of the dam break and of the seed scene, every model, at four times (pictures.py)
  report     index.html and report.md beside the figures and the raw data (document.py, write.py)

The sweep and the stability maps run through the Python module, as independent jobs in one worker process
per core on 1 OpenMP thread each (pool.py); the benchmarks through forcelab_bench. Each stage's result is
cached under the build folder, keyed by the build, the stage's inputs and every option (stages.py), so a
rerun with nothing changed only redraws the report. No model is named here: the models, their stiffness
parameters and the validation cases with their targets come from the module's registry.
"""
