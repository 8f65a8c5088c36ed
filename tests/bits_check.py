#!/usr/bin/env python3
"""The seed's two models give the same bits as the committed dumps (tests/data/bits/): runs of the shipped
dam_break_small scene with sph (leapfrog; rk4 with walls.particles) and spring_mass (leapfrog), whose
--dump must equal the committed one in every column the committed file has (id to pressure: 9 significant
digits, so a float's exact bits). A change that is meant to change these results rewrites them with
--write, and says why in its commit.
Usage: bits_check.py --forcelab PATH --scenes scenes/validation --work DIR [--write]
"""
import argparse
import csv
import gzip
import os
import subprocess
import sys

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "bits")
RUNS = {
    "sph_leapfrog": ["--steps", "200"],
    "sph_rk4_wall_particles": ["--integrator", "rk4", "--set", "walls.particles=true", "--steps", "60"],
    "spring_mass_leapfrog": ["--model", "spring_mass", "--steps", "200"],
}


def rows(path, opener=open):
    with opener(path, "rt", newline="") as f:
        return list(csv.reader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--forcelab", required=True)
    ap.add_argument("--scenes", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--write", action="store_true", help="rewrite the committed dumps")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    scene = os.path.join(args.scenes, "dam_break_small.toml")
    failed = []
    for name, options in RUNS.items():
        dump = os.path.join(args.work, name + ".csv")
        subprocess.run([args.forcelab, "run", scene, "--threads", "2", "--dump", dump] + options, check=True,
                       stdout=subprocess.DEVNULL)
        committed = os.path.join(DATA, name + ".csv.gz")
        if args.write:
            with open(dump, "rb") as src, open(committed, "wb") as raw:
                with gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as dst:  # the same bytes for the same dump
                    dst.write(src.read())
            print(f"{name}: written")
            continue
        want, got = rows(committed, gzip.open), rows(dump)
        width = len(want[0])
        if got[0][:width] != want[0]:
            failed.append(f"{name}: header {got[0][:width]} != {want[0]}")
            continue
        diff = [w[0] for w, g in zip(want[1:], got[1:]) if g[:width] != w]
        if len(got) != len(want) or diff:
            failed.append(f"{name}: {len(diff)} of {len(want) - 1} particles differ (first ids: {diff[:5]}), "
                          f"{len(got) - 1} rows against {len(want) - 1}")
        else:
            print(f"{name}: {len(want) - 1} particles, the same bits")
    for line in failed:
        print(line, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
