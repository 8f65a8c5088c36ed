#!/usr/bin/env python3
"""Summarises forcelab_bench's JSON output (Google Benchmark) as the README's performance tables.

Medians over repetitions; every ratio is between benchmarks of the same run. Standard library only.
Usage: bench_summary.py reports/results/<machine>/bench.json
"""
import json
import re
import sys
from collections import defaultdict


def load(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    reps = {b["run_name"]: b.get("repetitions", 0) for b in data["benchmarks"]}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        b["repetitions"] = reps.get(b["run_name"], 0)
        m = re.match(r"(BM_\w+)/(.+)/particles:(\d+)/threads:(\d+)", b["run_name"])
        if not m:
            continue
        kind, what, n, t = m.group(1), m.group(2), int(m.group(3)), int(m.group(4))
        rows[(kind, what, n, t)] = b
    return data["context"], rows


def ms(b):
    return b["real_time"] if b["time_unit"] == "ms" else b["real_time"] / 1e6


def main():
    context, rows = load(sys.argv[1])
    cpu = context.get("cpu_model", "?")
    reps = max((b.get("repetitions", 0) for b in rows.values()), default=0)
    print(f"Machine: {cpu}, {context.get('num_cpus')} cores, {context.get('date', '')[:10]}; medians of {reps} "
          f"repetitions, randomly interleaved; each run times steps 3 to 12 of the seed scene.\n")
    counts = sorted({n for (_, _, n, _) in rows})
    print("| particles | threads | sph ms/step | spring_mass ms/step | baseline sph ms/step | baseline ÷ sph |"
          " sph ÷ spring_mass | sph grid share |")
    print("|---|---|---|---|---|---|---|---|")
    for n in counts:
        for t in (1, 2):
            s, sp, base = rows.get(("BM_Step", "sph", n, t)), rows.get(("BM_Step", "spring_mass", n, t)), \
                rows.get(("BM_BaselineStep", "sph", n, t))
            if not (s and sp):
                continue
            b = f"{ms(base):.1f}" if base else "–"
            r = f"{ms(base) / ms(s):.2f}" if base else "–"
            print(f"| {n:,} | {t} | {ms(s):.1f} | {ms(sp):.1f} | {b} | {r} | {ms(s) / ms(sp):.2f} |"
                  f" {100 * s['grid_ms'] / ms(s):.1f}% |")
    print("\n| model | particles | 1 thread ÷ 2 threads | ns per particle-step (2 threads) |"
          " stable dt (ms) | wall s per simulated s |")
    print("|---|---|---|---|---|---|")
    for model in ("sph", "spring_mass"):
        for n in counts:
            one, two = rows.get(("BM_Step", model, n, 1)), rows.get(("BM_Step", model, n, 2))
            if not (one and two):
                continue
            print(f"| {model} | {n:,} | {ms(one) / ms(two):.2f} | {1e6 * ms(two) / n:.1f} |"
                  f" {two.get('stable_dt_ms', 0):.3f} | {two.get('sim_s_cost_ms', 0) / 1e3:.1f} |")
    skips = [(k, b) for k, b in rows.items() if k[0] == "BM_Skip"]
    if skips:
        print("\n| skipped work | model | ms/step | same scene in full | saving | grid builds |")
        print("|---|---|---|---|---|---|")
        for (kind, what, n, t), b in sorted(skips):
            model, option = what.split("/", 1)
            full = rows.get(("BM_Step", model, n, t))
            saving = f"{100 * (1 - ms(b) / ms(full)):.0f}%" if full else "–"
            print(f"| `{option}` | {model} | {ms(b):.1f} | {ms(full):.1f} | {saving} |"
                  f" {int(b.get('grid_builds', 0))} of 13 |")


if __name__ == "__main__":
    main()
