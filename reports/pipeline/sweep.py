"""Stage 3: the work-precision sweep, every validation case over dt, resolution, stiffness and model, its
runs spread over the worker pool (pool.py); written as forcelab sweep writes it (sweep.csv, and
sweep_curves.csv as --curves does), and the measured curve of the case the setting is chosen on drawn over
its published points."""
import csv
import os
import textwrap

from . import pool
from .figures import save


def run(fl, python_dir, simd, scenes, options, progress, ranks=0):
    """Every run's row (a dict of the CSV's columns, strings, and 'curve'), in the sweep's order."""
    plan = fl.sweep_plan(scenes=scenes, **options)
    jobs = [("sweep", dict(scenes=scenes, index=[k], **options)) for k in range(len(plan))]
    costs = [p["particles"] * p["steps"] for p in plan]
    return [rows[0] for rows in pool.run_jobs(jobs, costs, python_dir, simd, progress, "runs", ranks)]


def write(rows, metrics, out):
    """sweep.csv and sweep_curves.csv; the rows without their curves, and the curves by row (1 first)."""
    fixed = [k for k in rows[0] if k != "curve" and k not in metrics] if rows else []
    table = [{k: r.get(k, "") for k in fixed + metrics} for r in rows]
    with open(os.path.join(out, "sweep.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fixed + metrics, lineterminator="\n")
        w.writeheader()
        w.writerows(table)
    curves = {k: r["curve"] for k, r in enumerate(rows, 1) if r["curve"]}
    with open(os.path.join(out, "sweep_curves.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["run", "case", "model", "x", "y"])
        for k, curve in curves.items():
            w.writerows([k, rows[k - 1]["case"], rows[k - 1]["model"], f"{x:.6g}", f"{y:.6g}"] for x, y in curve)
    return table, curves


def reference_points(path):
    """A published series beside its scene: '#' comments, a header naming the two axes, rows of numbers."""
    with open(path, newline="") as f:
        data = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header, points = data[0], []
    for r in data[1:]:
        try:
            points.append((float(r[0]), float(r[1])))
        except (ValueError, IndexError):
            pass
    return header, points


def curve_figure(plt, case, scenes, rows, curves, best, colours, out):
    """The case's measured curve of each model's seed setting (dashed) and best run (solid) over the case's
    published points (its reference file)."""
    header, ref = reference_points(os.path.join(scenes, case["reference"]))
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(*zip(*ref), "ks", mfc="none", label=case["reference"])
    metric = case["headline"]
    for m, colour in colours.items():
        runs = [(k, r) for k, r in enumerate(rows, 1) if r["case"] == case["name"] and r["model"] == m]
        seed = next(((k, r) for k, r in runs if r["seed"] == "1"), None)
        top = next(((k, r) for k, r in runs if r is best.get(m)), None)
        for pick, style, what in ((seed, "--", "seed setting"), (top, "-", "best run")):
            if pick and pick[0] in curves and (style == "--" or pick != seed):
                k, r = pick
                label = f"{m}, {what}" + (f": {metric} {float(r[metric]):.3f}" if r.get(metric) else "")
                ax.plot(*zip(*curves[k]), style, color=colour, label=label)
    ax.set(xlabel=header[0], ylabel=header[1])
    ax.set_title(textwrap.fill(f"{case['name']}: {case['description']}", 70), fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return save(fig, out, f"{case['name']}_front.png")
