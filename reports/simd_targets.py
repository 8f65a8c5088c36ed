#!/usr/bin/env python3
"""The speed of every SIMD target this CPU runs, side by side: BM_Versus (the straightforward baseline
compiled for that target and compiled portably, sph and spring_mass, timed one right after the other) at 524,288 particles on 2 threads, once per target and
repetition, the targets interleaved so that each repetition sees them in one machine state. Optionally the
same benchmark of another build (--before: forcelab_bench of an earlier commit) in the same rounds.

Writes OUT/simd_targets.json (every run's counters) and OUT/simd_targets.md (medians and ranges).
Usage: simd_targets.py --build build/release --out reports/results/<machine> [--repetitions 5]
                       [--before PATH/forcelab_bench --before-name NAME]
"""
import argparse
import json
import os
import statistics
import subprocess

FILTER = "^BM_Versus/seed/particles:524288/threads:2/"
COUNTERS = ["ms_baseline", "ms_baseline_portable", "ms_sph", "ms_spring_mass", "speedup", "speedup_portable",
            "sph_per_spring_mass"]


def targets(forcelab):
    out = subprocess.run([forcelab, "--version"], capture_output=True, text=True, check=True).stdout
    line = next(l for l in out.splitlines() if l.startswith("simd targets this CPU runs:"))
    return [t.strip() for t in line.split(":", 1)[1].split(",")]


def versus(command):
    out = subprocess.run(command + [f"--benchmark_filter={FILTER}", "--benchmark_format=json"],
                         capture_output=True, text=True, check=True).stdout
    doc = json.loads(out)
    run = doc["benchmarks"][0]
    return {k: run[k] for k in COUNTERS if k in run}, doc["context"]  # an older build has fewer


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/release")
    ap.add_argument("--out", required=True)
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--before", help="forcelab_bench of another build, timed in the same rounds")
    ap.add_argument("--before-name", default="before")
    args = ap.parse_args()
    bench = os.path.join(args.build, "bench", "forcelab_bench")
    runs = {t: [bench, "--simd", t] for t in targets(os.path.join(args.build, "apps", "forcelab"))}
    if args.before:
        runs[args.before_name] = [args.before]
    results, context = {name: [] for name in runs}, None
    for rep in range(args.repetitions):
        for name, command in runs.items():
            counters, ctx = versus(command)
            results[name].append(counters)
            context = context or ctx
            print(f"[{rep + 1}/{args.repetitions}] {name}: " +
                  " ".join(f"{k} {v:.3g}" for k, v in counters.items()), flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "simd_targets.json"), "w") as f:
        json.dump({"context": context, "filter": FILTER, "runs": results}, f, indent=1)
    lines = [f"Machine: {context.get('cpu_model', '?')}, {context.get('num_cpus', '?')} logical cores, "
             f"{context.get('date', '')}. BM_Versus at 524,288 particles on 2 threads, "
             f"{args.repetitions} rounds with every build and target in turn: median (min to max).", "",
             "| target | baseline ms, its target | baseline ms, portable | sph ms | spring_mass ms "
             "| its baseline ÷ sph, paired | portable baseline ÷ sph, paired | sph ÷ spring_mass, paired |",
             "|---|---|---|---|---|---|---|---|"]
    def spread(values):
        if not values:
            return "–"
        return f"{statistics.median(values):.3g} ({min(values):.3g} to {max(values):.3g})"

    for name, rows in results.items():
        lines.append(f"| {name} | " + " | ".join(spread([r[k] for r in rows if k in r]) for k in COUNTERS) + " |")
    if args.before:
        # Each target against the other build within a round (minutes apart, not paired within a run).
        lines += ["", f"Against {args.before_name}, round by round: median (min to max) of the ratios.", "",
                  "| target | sph ÷ its sph | spring_mass ÷ its spring_mass |", "|---|---|---|"]
        before = results[args.before_name]
        for name, rows in results.items():
            if name == args.before_name:
                continue
            ratios = [spread([r[k] / b[k] for r, b in zip(rows, before)]) for k in ("ms_sph", "ms_spring_mass")]
            lines.append(f"| {name} | " + " | ".join(ratios) + " |")
    with open(os.path.join(args.out, "simd_targets.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
