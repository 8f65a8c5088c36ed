#!/usr/bin/env python3
"""Work-precision summary of a `forcelab sweep` CSV: error against wall time for every validation case.

For each case and model: the runs' headline error (the case's first metric) against their wall seconds,
the Pareto front (the runs no other run beats on both), the scene's own setting (the seed's Table 6.2 where
the scene uses it) placed on it, the best error reached, and the cheapest run that reaches each target
error. Writes work_precision.md and, where matplotlib is importable, one figure per case
(work_precision_<case>.png). The cases' headline metrics come from the forcelab module (--build).
Usage: work_precision.py SWEEP.csv [--out DIR] [--targets 0.05,0.10] [--build build/release]
"""
import argparse
import csv
import math
import os
import sys

def headlines(build):
    """Each validation case's headline metric, from the forcelab module built in `build`."""
    sys.path.insert(0, os.path.join(os.path.abspath(build), "python"))
    try:
        import forcelab
    except ImportError as e:
        sys.exit(f"work_precision: the forcelab module is not importable from {build}/python ({e}); build it, or "
                 "name the build with --build")
    return {c["name"]: c["headline"] for c in forcelab.validation_cases()}


def group(rows, headline):
    """The sweep's rows (dicts of its CSV's columns) by (case, model), each with its headline error (NaN
    where the run did not measure it), wall time and cost per simulated second."""
    groups = {}
    for r in rows:
        metric = headline.get(r["case"])
        if metric is None:
            sys.exit(f"work_precision: unknown case '{r['case']}'")
        value = r.get(metric, "")
        r["error"] = float(value) if r["status"] == "ok" and value else math.nan
        r["wall"] = float(r["wall_s"])
        simulated = float(r["steps"]) * float(r["dt"])  # dt: the mean step of a run at dt "auto"
        r["cost"] = r["wall"] / simulated if simulated > 0 else math.nan  # wall s per simulated s
        groups.setdefault((r["case"], r["model"]), []).append(r)
    return groups


def load(path, headline):
    with open(path, newline="") as f:
        return group(list(csv.DictReader(f)), headline)


def pareto(runs):
    """Runs with a finite error that no cheaper run matches: sorted by wall time, error strictly falling."""
    front, best = [], math.inf
    for r in sorted((r for r in runs if math.isfinite(r["error"])), key=lambda r: (r["wall"], r["error"])):
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def cheapest(runs, target):
    """The run reaching an error of at most target with the least wall time per simulated second."""
    reach = [r for r in runs if math.isfinite(r["error"]) and r["error"] <= target and math.isfinite(r["cost"])]
    return min(reach, key=lambda r: r["cost"]) if reach else None


def bend(front):
    """The cheapest run on the front within 1.25 times the best error: where more cost stops paying."""
    best = front[-1]["error"]
    return next(r for r in front if r["error"] <= 1.25 * best)


def observed_orders(runs, low=1e-5, high=0.3):
    """Least-squares slope of log(error) against log(dt) per integrator, over the runs whose error lies in
    [low, high]: above float's floor (the oscillator's separation resolves ~1e-6 of its amplitude) and
    below saturation."""
    by = {}
    for r in runs:
        if math.isfinite(r["error"]) and low <= r["error"] <= high:
            by.setdefault(r["integrator"], []).append((math.log(float(r["dt"])), math.log(r["error"])))
    orders = {}
    for integrator, pts in by.items():
        if len(pts) < 2:
            continue
        mx = sum(x for x, _ in pts) / len(pts)
        my = sum(y for _, y in pts) / len(pts)
        sxx = sum((x - mx) ** 2 for x, _ in pts)
        orders[integrator] = (sum((x - mx) * (y - my) for x, y in pts) / sxx, len(pts))
    return orders


def setting(r):
    """A run's setting in words: the sweep's setting column (what it changes of its scene), its particles and
    spacing, and its mean dt where dt was "auto"."""
    what = r.get("setting") or r["integrator"]
    dt = f"mean dt {float(r['dt']):.3g} s" if r.get("dt_auto") else f"dt {float(r['dt']):.3g} s"
    return f"{what}; {dt}, {int(r['particles']):,} particles, spacing {float(r['spacing']) * 1e3:.3g} mm"


def summarise(groups, targets, headline):
    lines = ["# Work precision", "",
             "Headline error of each validation case against the wall time of its run; the Pareto front is the "
             "runs that no other run beats on both. `seed` marks the scene's own setting (Table 6.2 where the "
             "scene uses it).", ""]
    for (case, model), runs in groups.items():
        metric = headline[case]
        ok = [r for r in runs if math.isfinite(r["error"])]
        front = pareto(runs)
        lines += [f"## {case}, {model} ({metric})", "",
                  f"{len(runs)} runs, {len(runs) - len(ok)} without a finite error (unstable or unmeasured).", ""]
        lines += ["| on the front | wall s | error | setting |", "|---|---|---|---|"]
        for r in front:
            lines.append(f"| {'seed ' if r['seed'] == '1' else ''}yes | {r['wall']:.3g} | {r['error']:.3g} | "
                         f"{setting(r)} |")
        for r in runs:
            if r["seed"] == "1" and r not in front:
                err = f"{r['error']:.3g}" if math.isfinite(r["error"]) else r["status"]
                lines.append(f"| seed, no | {r['wall']:.3g} | {err} | {setting(r)} |")
        lines.append("")
        for t in targets:
            reach = cheapest(runs, t)
            lines.append(f"- error {t:.0%}: " + (f"cheapest run {reach['wall']:.3g} s, {reach['cost']:.3g} wall s "
                                                 f"per simulated s ({setting(reach)})"
                                                 if reach else "not reached by any run"))
        if front:
            lines.append(f"- best error reached: {front[-1]['error']:.3g} ({setting(front[-1])})")
            b = bend(front)
            lines.append(f"- the front bends at {b['wall']:.3g} s, error {b['error']:.3g}, within 1.25 times the "
                         f"best, which costs {front[-1]['wall'] / b['wall']:.3g} times as much ({setting(b)})")
        if case == "oscillator":  # the one case whose error is the integrator's own (an exact solution)
            for integrator, (order, n) in observed_orders(runs).items():
                lines.append(f"- observed order, {integrator}: {order:.2f} (slope over {n} runs with error in "
                             "[1e-5, 0.3])")
        lines.append("")
    return "\n".join(lines)


def figures(groups, out, headline):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("work_precision: matplotlib is not importable by this python3; no figures "
              "(install python3-matplotlib)", file=sys.stderr)
        return []
    written = []
    for case in dict.fromkeys(c for c, _ in groups):
        fig, ax = plt.subplots(figsize=(6, 4))
        for (c, model), runs in groups.items():
            if c != case:
                continue
            ok = [r for r in runs if math.isfinite(r["error"]) and r["error"] > 0]
            pts = ax.scatter([r["wall"] for r in ok], [r["error"] for r in ok], s=14, alpha=0.6, label=model)
            front = [r for r in pareto(runs) if r["error"] > 0]
            ax.step([r["wall"] for r in front], [r["error"] for r in front], where="post",
                    color=pts.get_facecolor()[0], lw=1)
            for r in ok:
                if r["seed"] == "1":
                    ax.scatter([r["wall"]], [r["error"]], marker="*", s=160, color=pts.get_facecolor()[0],
                               edgecolor="black", zorder=3)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time of the run (s)")
        ax.set_ylabel(headline[case].replace("_", " "))
        ax.set_title(f"{case}: error against cost (star: the scene's own setting)")
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
        path = os.path.join(out, f"work_precision_{case}.png")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="CSV written by forcelab sweep")
    ap.add_argument("--out", default=".", help="folder for work_precision.md and the figures")
    ap.add_argument("--targets", default="0.02,0.05,0.10", help="target errors to find the cheapest run for")
    ap.add_argument("--build", default="build/release", help="the build whose forcelab module names each case's "
                                                             "headline metric")
    args = ap.parse_args()
    headline = headlines(args.build)
    groups = load(args.sweep, headline)
    os.makedirs(args.out, exist_ok=True)
    text = summarise(groups, [float(t) for t in args.targets.split(",")], headline)
    path = os.path.join(args.out, "work_precision.md")
    with open(path, "w") as f:
        f.write(text + "\n")
    print(text)
    for p in [path] + figures(groups, args.out, headline):
        print(f"written: {p}", file=sys.stderr)


if __name__ == "__main__":
    main()
