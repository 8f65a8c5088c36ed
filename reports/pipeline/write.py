"""Stage 6: the report, index.html and report.md, from every stage's data (document.py writes both)."""
import os

from . import accuracy, bench, resolution, seedcost, stability
from .accuracy import work_precision
from .document import Document
from .stages import clock


def machine_section(doc, info, size_name, records):
    doc.section("1. Machine and build", "machine")
    doc.table(["", ""], [["CPU", info["cpu"]], ["SIMD target", info["simd"]], ["OpenMP threads", info["threads"]],
                         ["compiler", info["compiler"]], ["flags", f"`{info['flags']}`"],
                         ["forcelab version", info["version"]], ["forcelab version (git)", info["commit"]],
                         ["date", info["date"]],
                         ["report size", f"{size_name} (`make compare FULL=1` for the full one)"]])
    doc.para("What each stage took; a stage from the cache took that long when it ran, on the build named. "
             f"In all: {clock(sum(r['seconds'] for r in records if not r['cached']))} run now.")
    doc.table(["stage", "time (m:s)", "run"],
              [[r["stage"], clock(r["seconds"]), f"from the cache (build {r['version']}, {r['when']})"
                if r["cached"] else "now"] for r in records])


def seed_section(doc, steps, scaling, tank, ranks, figs, seed_rows, models, names, seed_stiffness):
    doc.section(f"2. The seed's comparison: {models[0]} against {', '.join(models[1:])}" if len(models) > 1
                else f"2. The seed scene: {models[0]}", "seed")
    reps = max(r.count for r in steps.values())
    doc.para(f"The seed scene (`scenes/seed_water.toml`, Table 6.2), the block shrunk in the same box for the "
             f"smaller counts; Google Benchmark times steps 3 to 12 of each run, fastest of {reps} randomly "
             f"interleaved repetition(s), ratios between fastest times of this one run (raw data: `bench.json`). "
             f"Thread scaling is measured apart (`threads.json`, BM_Threads): the same steps on 1 thread pinned "
             f"to each core and on 2, one right after the other, kept where the two 1-thread times agree within "
             f"10% (the share kept in brackets).")
    doc.figure(figs["ms_per_step"], "ms per step against particle count, log-log, with a linear-scaling "
               f"guide through {models[0]}'s first point")
    doc.figure(figs["phases"], "the phase split of a step, stacked: grid build, each model pass (the last "
               "includes the external accelerations and the integrator's closing update), integration")
    doc.figure(figs["scaling"], f"thread scaling, and each model's step over the {models[0]} step")
    doc.table(*bench.table(steps, scaling, models))
    header, rows = bench.pass_table(steps, tank, models)
    if rows:
        doc.para("Each pass at 524,288 particles on 2 threads, on the seed scene and with its block in a tank of "
                 "boundary particles (BM_Walls: 3 layers on the floor and the sides in place of the penalty "
                 "walls): a pass's pair terms per second are the pairs it meets over its own time (the state's "
                 "per-particle work included), the neighbours per particle those within the model's radius; "
                 "the walls' pass meets the pairs of fluid against boundary alone, wcsph's pair pass those "
                 "with a fluid particle (it skips two boundary particles' pairs, which add nothing it reads).")
        doc.table(header, rows)
    if ranks:
        doc.para(f"**Over ranks** (mpirun, the same bits as one process): the seed scene's sph, "
                 f"{bench.RANKS_STEPS} steps, {ranks['runs']} interleaved runs each: {ranks['two']:.2f} ms a step "
                 f"on 2 ranks × 1 thread against {ranks['one']:.2f} on 1 rank × 2 threads "
                 f"({ranks['two'] / ranks['one']:.2f}×, medians). The 2-rank run's summary: {ranks['traffic']}")
    doc.para("**Per simulated second.** A model's cost per simulated second is its step's cost over its dt, "
             "at two steps: (a) its own `stable_dt` estimate for the bench's state, and (b) "
             f"{seedcost.FRACTION:g} of its critical dt measured on the seed scene's own state: a "
             f"{'×'.join(map(str, stability.SEED_BLOCK))} block of the seed scene at its spacing and parameters, "
             "with the seed's integrator, by the stability search (raw data: `seed_critical.csv`). (a) compares "
             "the two estimates' safety margins as much as the models; (b) gives each the same margin of its "
             "measured limit. The critical dt is a property of the spacing and the parameters, so one block "
             "serves every particle count.")
    doc.figure(figs["seed_cost"], "wall seconds per simulated second on the seed scene at (a) and (b)")
    doc.table(*seedcost.table(steps, seed_rows, models, seed_stiffness))
    crit = [[c["model"], f"{c['stiffness']:g}", f"{c['estimate_dt'] * 1e3:.4g}", f"{c['measured_dt'] * 1e3:.4g}",
             f"{c['measured_over_estimate']:.3g}"] for c in seed_rows]
    doc.table(["model", "stiffness", "stable_dt estimate (ms)", "measured critical dt (ms)", "measured ÷ estimate"],
              crit)
    found = seedcost.ratios(steps, seed_rows, models)
    if found:
        doc.para(f"At (b), each model over {models[0]} per simulated second, over every stiffness of each "
                 "model's stability map (a step's cost is measured at the seed's stiffness and taken for all of "
                 "them; below 1: cheaper than " + models[0] + "). " + seedcost.verdict(found, models, names))
        for header, rows in seedcost.matrix(found, models, names).values():
            doc.table(header, rows)
    return found


def accuracy_section(doc, groups, rows, cases, wp_figs, curve_fig):
    doc.section("3. Accuracy: error against run time", "accuracy")
    doc.para("Each validation case over dt, resolution, stiffness, viscosity, integrator and model (the sweep; "
             "raw data: `sweep.csv`, `sweep_curves.csv`), each run on one core and one thread, two at once. Each "
             "figure shows every run's headline error against its wall time, the Pareto front as a line and the "
             "scene's own setting as a star.")
    doc.table(["case", "what it measures", "headline metric", "targets"],
              [[c["name"], c["description"], c["headline"],
                ", ".join(f"{m} <= {t:g}" for m, t in c["targets"].items()) or "–"] for c in cases.values()])
    for name in wp_figs:
        doc.figure(name, f"work precision: {name[len('work_precision_'):-4].replace('_', ' ')}")
    if curve_fig:
        doc.figure(curve_fig, "the measured curve of each model's seed setting (dashed) and best run (solid) over "
                   "the published points")
    headline = {c: cases[c]["headline"] for c in cases}
    doc.table(*accuracy.overview(groups, headline))
    doc.para("The cost of accuracy on the cases with a target on their headline metric: wall seconds per simulated "
             "second of the cheapest run that reaches each error, and where the front bends (its cheapest run "
             "within 1.25 times the best error).")
    doc.table(*accuracy.costs(groups, cases))
    recs = accuracy.recommended(rows, cases)
    if recs:
        doc.para(f"Each model's recommended accurate setting, chosen on `{recs[0]['case']}` as its lowest headline "
                 "error at dt = \"auto\" and the scene's spacing: "
                 + "; ".join(f"{r['model']}, {r['setting']}" for r in recs)
                 + ". Every case at it and at its scene's own setting, without retuning; targets from the "
                 "validation cases:")
        long = accuracy.long_runs({r["case"] for r in rows})
        unrun = [name for name, c in cases.items() if c["targets"] and not any(r["case"] == name for r in rows + long)]
        doc.table(*accuracy.per_case(rows + long, cases, recs))
        for case in dict.fromkeys(r["case"] for r in long):
            ran = [r for r in long if r["case"] == case]
            doc.para(f"{case}: not run in this report (the full one's, `make compare FULL=1`); its rows above are "
                     "the committed ones of `reports/long_runs.csv`, `forcelab sweep --case " + case + " --own "
                     "--full` by " + ", ".join(f"{r['model']} at forcelab {r['version']} ({float(r['wall_s']):.0f} "
                                               f"s on {r['machine']})" for r in ran) + ".")
        if unrun:
            doc.para(f"Not run in this report (the full one's, `make compare FULL=1`): {', '.join(unrun)}.")
    for item, (header, table) in accuracy.option_effects(rows, cases).items():
        doc.para(f"`{item}` against its absence, each pair of runs otherwise alike at dt = \"auto\" and its "
                 "scene's spacing:")
        doc.table(header, table)
    return recs


def stability_section(doc, critical, figs):
    doc.section("4. Stability", "stability")
    doc.para("Each model's small standard scene run at a series of dt and each stiffness, classified stable, "
             "energy growth or blowup; the critical dt bracketed from the model's own estimate by factors of 2, "
             "then bisected to 2%, against theory (raw data: `stability_map.csv`, `stability_critical.csv`).")
    for m, fig in figs.items():
        doc.figure(fig, f"stability map of {m}: dt × stiffness, one panel per integrator")
    crit, est = stability.tables(critical)
    doc.table(*crit)
    doc.para("The models' own estimates (`stable_dt`, the step `dt = \"auto\"` and the run guard use) against "
             "the measured critical dt, for the schemes that have one: an estimate is conservative where the "
             "ratio is at least 1, and wastes no more than a factor 3.3 where it is at most 3.3.")
    doc.table(*est)


def write(out, size_name, info, records, model_info, bench_part, sweep_part, stab_part, pics, study=None):
    """model_info: the models in the registry's order, each with its stiffness parameter, that parameter's unit
    and the seed scene's stiffness."""
    models = list(model_info)
    names = {m: model_info[m]["stiffness"] or "stiffness" for m in models}
    seed_stiffness = {m: model_info[m]["seed_stiffness"] for m in models}
    steps, scaling, tank, ranks, bench_figs = bench_part
    groups, rows, cases, wp_figs, curve_fig = sweep_part
    critical, seed_rows, stab_figs = stab_part
    pic_figs, auto = pics
    doc = Document("forcelab: model comparison report")
    machine_section(doc, info, size_name, records)
    found = seed_section(doc, steps, scaling, tank, ranks, bench_figs, seed_rows, models, names, seed_stiffness)
    recs = accuracy_section(doc, groups, rows, cases, wp_figs, curve_fig)
    chosen = recs[0]["case"] if recs else None
    for m in models:
        if not any(r["model"] == m for r in rows):
            doc.para(f"{m} has no validation case, so no error is measured for it here: its speed is in section 2 "
                     "and its stability in section 4.")
    if study:
        header, rows_, line = resolution.table(study)
        doc.para("**Resolution.** " + resolution.__doc__.split("\n\n")[0].replace("\n", " ") + " "
                 + line + ".")
        doc.table(header, rows_)
    stability_section(doc, critical, stab_figs)

    doc.section("5. Pictures of the runs", "pictures")
    doc.para("Side views (x–z) of the particles of each run (`forcelab.Simulation`), coloured by speed; large "
             "sets are subsampled.")
    for (name, m), fig in pic_figs.items():
        doc.figure(fig, f"{name.replace('_', ' ')}, {m}, at four times" + (
            "; unstable at the scene's dt, so run at the model's own stable step (`dt = \"auto\"`)"
            if (name, m) in auto else ""))

    doc.section("6. Conclusions", "conclusions")
    threads = bench.threads_of(steps)
    n = max(n for (_, n, _) in steps)
    conc = []
    for m in models:
        r = steps.get((m, n, threads))
        best = min((g for g in groups.get((chosen, m), []) if g["error"] == g["error"]),
                   key=lambda g: g["error"], default=None) if chosen else None
        unit = f" {model_info[m]['unit']}" if model_info[m]["unit"] else ""
        lf = [c for c in critical if c["model"] == m and c["integrator"] == "leapfrog"]
        conc.append([m, f"{r.fastest:.1f} ms/step at {n:,} particles ({threads} threads)" if r else "–",
                     f"{chosen} {cases[chosen]['headline']} {best['error']:.3f} "
                     f"({work_precision.setting(best)})" if best else "–",
                     "leapfrog's critical dt " + ", ".join(f"{c['measured_dt'] * 1e3:.3g} ms at {names[m]} "
                                                           f"{c['stiffness']:g}{unit}" for c in lf)])
    doc.table(["model", "speed at the seed scale", "best accuracy reached", "stability limit"], conc)
    if found:
        doc.para("Per simulated second at (b), each model at the same fraction of its measured critical dt on "
                 "the seed scene: " + seedcost.verdict(found, models, names))
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write(doc.markdown())
    with open(os.path.join(out, "index.html"), "w") as f:
        f.write(doc.html())
