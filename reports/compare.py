#!/usr/bin/env python3
"""The default model comparison: both models on the seed scene at several particle counts.

Runs `forcelab run scenes/seed_water.toml` for each model and each count (a smaller block in the same box
for the smaller counts), reads each run's phase timings, prints a table of ms/step with the phase split and
writes it as CSV. Standard library only.
"""
import argparse
import csv
import os
import platform
import subprocess
import sys
import tempfile

# Block shapes (x, y, z particles) at the seed spacing; 128 x 64 x 64 is the seed scene itself.
COUNTS = [(32, 16, 32), (64, 16, 64), (64, 32, 64), (128, 32, 64), (128, 64, 64)]
MODELS = ["spring_mass", "sph"]


def run(forcelab, scene, model, shape, steps, threads):
    with tempfile.NamedTemporaryFile(suffix=".csv", delete=False) as tmp:
        timing = tmp.name
    try:
        cmd = [forcelab, "run", scene, "--model", model, "--steps", str(steps),
               "--set", "block.0.count=[{},{},{}]".format(*shape), "--timing", timing]
        if threads:
            cmd += ["--threads", str(threads)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(timing, newline="") as f:
            rows = list(csv.DictReader(f))
    finally:
        os.unlink(timing)
    return {r["phase"]: float(r["ms_per_step"]) for r in rows}, int(rows[0]["particles"])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--forcelab", required=True, help="path to the forcelab executable")
    ap.add_argument("--scene", default="scenes/seed_water.toml")
    ap.add_argument("--steps", type=int, default=10, help="steps per run (the first includes the first evaluation)")
    ap.add_argument("--threads", type=int, default=0, help="OpenMP threads (default: all cores)")
    ap.add_argument("--out", default="reports/latest", help="folder for compare.csv")
    args = ap.parse_args()

    os.makedirs(args.out, exist_ok=True)
    results = []
    for shape in COUNTS:
        for model in MODELS:
            print(f"  {model:<12} {shape[0] * shape[1] * shape[2]:>9,} particles ...", file=sys.stderr, flush=True)
            phases, n = run(args.forcelab, args.scene, model, shape, args.steps, args.threads)
            results.append((model, n, phases))

    # grid first, then the models' passes, then external accelerations and integration
    rank = {"grid": 0, "external": 2, "integrate": 3}
    phase_names = sorted({p for _, _, phases in results for p in phases if p not in ("total", "other")},
                         key=lambda p: (rank.get(p, 1), p))
    header = ["model", "particles", "ms_per_step"] + phase_names + ["other"]
    out_csv = os.path.join(args.out, "compare.csv")
    with open(out_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for model, n, phases in results:
            w.writerow([model, n, f"{phases['total']:.4f}"] + [f"{phases.get(p, 0.0):.4f}" for p in phase_names]
                       + [f"{phases['other']:.4f}"])

    print(f"\nforcelab model comparison: {args.scene}, {args.steps} steps per run, "
          f"{args.threads or os.cpu_count()} threads, {platform.processor() or platform.machine()}")
    widths = [12, 10, 11] + [max(10, len(p)) for p in phase_names] + [8]
    print("  ".join(h.rjust(wd) for h, wd in zip(header, widths)))
    for model, n, phases in results:
        cells = [model, f"{n:,}", f"{phases['total']:.2f}"] + [f"{phases.get(p, 0.0):.2f}" for p in phase_names] \
            + [f"{phases['other']:.2f}"]
        print("  ".join(c.rjust(wd) for c, wd in zip(cells, widths)))
    print("\nSPH / spring_mass, ms per step:")
    by = {(m, n): ph["total"] for m, n, ph in results}
    for n in sorted({n for _, n, _ in results}):
        print(f"  {n:>9,} particles: {by[('sph', n)] / by[('spring_mass', n)]:.2f}")
    print(f"\nwritten: {out_csv}")


if __name__ == "__main__":
    main()
