"""The report's command line: which build, where to, how much (--size), on which SIMD target, with which
plug-ins; then the stages in order (see __init__.py)."""
import argparse
import os
import subprocess
import sys
import time
import tomllib

from . import accuracy, bench, machine, pictures, resolution, seedcost, stability, sweep, write
from .figures import pyplot
from .stages import Stages, file_digest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import work_precision  # noqa: E402

TINY_CASES = ["spring_pair", "oscillator", "hydrostatic", "dam_break", "dam_break_small", "resting_block"]

# What each size runs. Block shapes for the pictures' seed scene are (x, y, z) particles at the seed spacing.
SIZES = {
    # tiny: each model's own stiffness only, on leapfrog, and each case once at its own setting, but for
    # Koshizuka & Oka's column and the tanks of Lobovsky and SPHERIC Test 2 (wcsph's column and Lobovsky's
    # tank take three and two minutes on one core).
    "tiny": dict(counts=[16384], repetitions=1, sweep=dict(own=True, case=TINY_CASES),
                 stability=dict(integrators=["leapfrog"], own=True), dam_steps=90, seed_steps=30,
                 seed_block=(16, 8, 16)),
    "default": dict(counts=[16384, 65536, 262144, 524288], repetitions=3, sweep={}, stability={},
                    dam_steps=800, seed_steps=1200, seed_block=(32, 16, 32)),
    # full: 1,048,576 particles too, the larger sweep, and the maps' runs at 2^-3 ... 2^3 of the prediction.
    "full": dict(counts=[16384, 65536, 262144, 524288, 1048576], repetitions=5, sweep=dict(full=True),
                 stability=dict(grid=True), dam_steps=800, seed_steps=1200, seed_block=(64, 32, 64)),
}


def arguments():
    ap = argparse.ArgumentParser(description=sys.modules[__package__].__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/release", help="the build folder (its module and forcelab_bench)")
    ap.add_argument("--out", default="reports/latest", help="folder for the report, its figures and data")
    ap.add_argument("--size", choices=list(SIZES), default="default")
    ap.add_argument("--simd", default="", help="SIMD target of every run (forcelab --simd; default: the best)")
    ap.add_argument("--plugin", action="append", default=[], metavar="PATH",
                    help="a model plug-in (shared library) for every run, added to FORCELAB_PLUGINS (repeatable)")
    ap.add_argument("--ranks", type=int, default=0,
                    help="run the sweep's and the stability maps' jobs over this many ranks of an mpirun (MPI)")
    ap.add_argument("--fresh", action="store_true", help="run every stage, ignoring the cache")
    ap.add_argument("--cache", default="", help="folder of the stages' cached results (default: BUILD/report-cache)")
    return ap.parse_args()


def import_module(build):
    sys.path.insert(0, os.path.join(os.path.abspath(build), "python"))
    try:
        import forcelab
        return forcelab
    except ImportError as e:
        sys.exit(f"report: the forcelab Python module is not importable from {build}/python by this python3 "
                 f"({e}); build it (make) with pybind11-dev installed")


def build_identity(build, fl, plugins):
    """The build as the cache keys it: forcelab's version line and the digest of its binaries and plug-ins."""
    version = subprocess.run([os.path.join(build, "apps", "forcelab"), "--version"], capture_output=True,
                             text=True).stdout.splitlines()[0]
    binaries = [fl.__file__, os.path.join(build, "libforcelab.so"), os.path.join(build, "bench", "forcelab_bench")]
    return {"version": version, "binaries": file_digest(*[b for b in binaries if os.path.exists(b)] + plugins)}


def model_table(fl, seed):
    """Each model of the registry, in its order: its stiffness parameter, the map's stiffnesses and the seed
    scene's stiffness (the scene's value, else the parameter's default)."""
    models = {}
    for m in fl.models():
        defaults = {p["name"]: p["default"] for p in m["parameters"]}
        units = {p["name"]: p["unit"] for p in m["parameters"]}
        k = m["stiffness"]
        models[m["name"]] = dict(name=m["name"], stiffness=k, stability_stiffnesses=m["stability_stiffnesses"],
                                 seed_stiffness=float(seed.get(m["name"], {}).get(k, defaults.get(k, 0.0)))
                                 if k else 0.0,
                                 unit=units.get(k, "") if k else "",
                                 label=f"{k} ({units[k]})" if k and units.get(k) else (k or "stiffness"))
    if not models:
        sys.exit("report: the registry holds no model")
    return models


def main():
    args = arguments()
    if args.plugin:
        paths = [p for p in os.environ.get("FORCELAB_PLUGINS", "").split(":") if p]
        os.environ["FORCELAB_PLUGINS"] = ":".join(paths + [os.path.abspath(p) for p in args.plugin])
    plugins = [p for p in os.environ.get("FORCELAB_PLUGINS", "").split(":") if p]
    plt = pyplot()
    size = SIZES[args.size]
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    scenes = os.path.join(root, "scenes", "validation")
    seed_path = os.path.join(root, "scenes", "seed_water.toml")
    fl = import_module(args.build)
    if args.simd:
        fl.choose_simd(args.simd)
    python_dir = os.path.join(os.path.abspath(args.build), "python")
    os.makedirs(args.out, exist_ok=True)
    start = time.monotonic()
    build = build_identity(args.build, fl, plugins)
    options = {"simd": args.simd, "size": args.size, "runs": size}  # what the size runs, not only its name
    stages = Stages(["machine", "bench", "sweep", "stability", "pictures", "report"],
                    args.cache or os.path.join(args.build, "report-cache"), build, options, args.fresh)
    info = stages.uncached("machine", "CPU, compiler, flags, commit, models",
                           lambda: machine.describe(args.build, root, build["version"], fl.simd_target()))
    with open(seed_path, "rb") as f:
        seed = tomllib.load(f)
    models = model_table(fl, seed)
    names = list(models)
    cases = {c["name"]: c for c in fl.validation_cases()}

    texts = stages.run("bench", f"seed scene at {', '.join(f'{n:,}' for n in size['counts'])} particles, 1 and 2 "
                       f"threads, {size['repetitions']} repetition(s)", names,
                       lambda p: bench.run(args.build, args.simd, names, size))
    rows = stages.run("sweep", "work-precision sweep, one run per core", file_digest(scenes),
                      lambda p: sweep.run(fl, python_dir, args.simd, scenes, size["sweep"], p, args.ranks))
    stab = stages.run("stability", "critical dt per model, integrator and stiffness, and on the seed scene",
                      [file_digest(scenes, seed_path), stability.SEED_BLOCK],
                      lambda p: stability.run(models, [i["name"] for i in fl.integrators()], seed_path,
                                              seed["simulation"].get("integrator", "leapfrog"), python_dir,
                                              args.simd, scenes, size["stability"], p, args.ranks))
    shots = stages.run("pictures", "dam break and seed scene, every model, four frames each",
                       file_digest(scenes, seed_path), lambda p: pictures.run(fl, root, size, names, p))
    study = (stages.run("resolution", "wcsph's dam break at its spacing x 1, 1/2, 1/4", file_digest(scenes),
                        lambda p: resolution.run(fl, scenes, os.cpu_count(), lambda line: p.update(0.0, line)))
             if args.size == "full" and "wcsph" in names else None)

    def report():
        colours = {m: f"C{i}" for i, m in enumerate(names)}
        labels = {m: models[m]["label"] for m in names}
        steps, scaling, tank, ranks = bench.load(texts, args.out, names)
        bench_figs = bench.figures(plt, steps, scaling, colours, args.out)
        metrics = list(dict.fromkeys(m for c in cases.values() for m in c["metrics"]))
        table, curves = sweep.write(rows, metrics, args.out)
        headline = {c: cases[c]["headline"] for c in cases}
        groups = work_precision.group(table, headline)
        wp_figs = [os.path.basename(p) for p in work_precision.figures(groups, args.out, headline)]
        with open(os.path.join(args.out, "work_precision.md"), "w") as f:
            f.write(work_precision.summarise(groups, accuracy.TARGETS, headline) + "\n")
        chosen = next((c for c in cases.values() if c["chooses_setting"] and c["reference"]), None)
        best = {m: min((r for r in groups.get((chosen["name"], m), []) if r["error"] == r["error"]),
                       key=lambda r: r["error"], default=None) for m in names} if chosen else {}
        curve_fig = (sweep.curve_figure(plt, chosen, scenes, table, curves, best, colours, args.out)
                     if chosen and any(r["case"] == chosen["name"] for r in table) else None)
        critical, seed_rows = stability.write(stab, args.out)
        stab_figs = stability.figures(plt, stab, [i["name"] for i in fl.integrators()], labels, args.out)
        bench_figs["seed_cost"] = seedcost.figure(plt, steps, seed_rows, colours,
                                                  {m: models[m]["seed_stiffness"] for m in names}, args.out)
        pic_figs = pictures.figures(plt, shots[0], args.out)
        write.write(args.out, args.size, info, stages.records, models, (steps, scaling, tank, ranks, bench_figs),
                    (groups, table, cases, wp_figs, curve_fig), (critical, seed_rows, stab_figs),
                    (pic_figs, shots[1]), study)

    stages.uncached("report", "index.html and report.md", report)
    print(f"report: {os.path.join(args.out, 'index.html')} ({time.monotonic() - start:.0f} s)", file=sys.stderr)
