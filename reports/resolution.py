#!/usr/bin/env python3
"""wcsph's resolution study on its dam break (reports/pipeline/resolution.py), on its own: writes
resolution.csv (a row per spacing), resolution_curves.csv (each run's front, column height and back-wall
pressure series) and prints the table and the observed orders.
Usage: reports/resolution.py [--build build/release] [--out DIR] [--threads N] [--factors 1 0.5 0.25]
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pipeline import resolution  # noqa: E402


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(root, "build", "release"))
    ap.add_argument("--out", default=".")
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5, 0.25])
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.abspath(args.build), "python"))
    import forcelab
    study = resolution.run(forcelab, os.path.join(root, "scenes", "validation"), args.threads,
                           lambda line: print(line, file=sys.stderr, flush=True), tuple(args.factors))
    os.makedirs(args.out, exist_ok=True)
    keys = ["factor", "spacing", "particles", "steps", "wall_s", "front_error", "height_error"]
    with open(os.path.join(args.out, "resolution.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(keys)
        w.writerows([[f"{r[k]:.6g}" for k in keys] for r in study["rows"]])
    with open(os.path.join(args.out, "resolution_curves.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["factor", "series", "k", "value"])
        for r in study["rows"]:
            for series in ("front", "height", "pressure"):
                w.writerows([f"{r['factor']:g}", series, k, f"{v:.6g}"] for k, v in enumerate(r[series]))
    header, rows, line = resolution.table(study)
    print(" | ".join(header))
    for row in rows:
        print(" | ".join(row))
    print(line)


if __name__ == "__main__":
    main()
