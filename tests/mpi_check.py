#!/usr/bin/env python3
"""forcelab under mpirun (Open MPI), end to end.

1. Sweeps: `mpirun -np K forcelab sweep` for K = 2 and 3 (oversubscribed on a 2-core machine) writes the
   CSV of the serial sweep, row for row, but for wall_s, and the same curves file, byte for byte.
2. Stability: `mpirun -np 3 forcelab stability` writes the serial map and critical dt, byte for byte.
3. Errors: a bad option value, an unknown case and an output that cannot be written are refused under
   3 ranks with exit code 2 and one line on stderr, within a time limit (no rank left waiting).
Exits non-zero with a message on the first failure.
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys

TIMEOUT_S = 600  # a whole sweep here takes ~10 s; a rank left waiting would hang until this


def fail(message):
    sys.exit(f"mpi_check: {message}")


def run(command, cwd):
    try:
        return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        fail(f"{' '.join(command)} did not finish in {TIMEOUT_S} s (a rank left waiting?)")


def rows_but_wall_time(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    wall = rows[0].index("wall_s")
    return [r[:wall] + r[wall + 1:] for r in rows]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--forcelab", required=True)
    parser.add_argument("--mpirun", required=True)
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--work", required=True)
    a = parser.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    mpirun = [a.mpirun, "-q", "--oversubscribe"]  # -q: without mpirun's own notices of a non-zero exit

    # 1. A sweep of two models, with curves, against the serial one.
    sweep = [a.forcelab, "sweep", "--scenes", a.scenes, "--case", "spring_pair", "--case", "dam_break_small",
             "--model", "spring_mass", "--model", "sph"]
    serial = run(sweep + ["--out", "serial.csv", "--curves", "serial_curves.csv"], a.work)
    if serial.returncode != 0:
        fail(f"serial sweep: exit {serial.returncode}: {serial.stderr}")
    reference = rows_but_wall_time(os.path.join(a.work, "serial.csv"))
    if len(reference) < 10:
        fail(f"serial sweep: only {len(reference) - 1} rows")
    for k in (2, 3):
        r = run(mpirun + ["-np", str(k)] + sweep + ["--out", f"np{k}.csv", "--curves", f"np{k}_curves.csv"],
                a.work)
        if r.returncode != 0:
            fail(f"sweep on {k} ranks: exit {r.returncode}: {r.stderr}")
        rows = rows_but_wall_time(os.path.join(a.work, f"np{k}.csv"))
        if rows != reference:
            bad = next((i for i, (x, y) in enumerate(zip(rows, reference)) if x != y), min(len(rows), len(reference)))
            fail(f"sweep on {k} ranks: row {bad} differs from the serial sweep's ({len(rows)} rows against "
                 f"{len(reference)})")
        with open(os.path.join(a.work, "serial_curves.csv"), "rb") as f, \
                open(os.path.join(a.work, f"np{k}_curves.csv"), "rb") as g:
            if f.read() != g.read():
                fail(f"sweep on {k} ranks: its curves differ from the serial sweep's")
        if f"on {k} ranks" not in r.stdout:
            fail(f"sweep on {k} ranks: its summary does not say so: {r.stdout!r}")
        print(f"mpi_check: sweep on {k} ranks: {len(rows) - 1} rows equal to the serial sweep's but wall_s")

    # 2. A short stability study over 3 ranks.
    stability = [a.forcelab, "stability", "--scenes", a.scenes, "--model", "spring_mass", "--integrator",
                 "leapfrog", "--integrator", "symplectic_euler", "--duration-factor", "0.25"]
    os.makedirs(os.path.join(a.work, "s1")), os.makedirs(os.path.join(a.work, "s3"))
    r1 = run(stability + ["--out", "s1"], a.work)
    r3 = run(mpirun + ["-np", "3"] + stability + ["--out", "s3"], a.work)
    for name, r in (("serial", r1), ("3 ranks", r3)):
        if r.returncode != 0:
            fail(f"stability on {name}: exit {r.returncode}: {r.stderr}")
    for name in ("stability_map.csv", "stability_critical.csv"):
        with open(os.path.join(a.work, "s1", name)) as f, open(os.path.join(a.work, "s3", name)) as g:
            x, y = f.read(), g.read()
        if x != y or x.count("\n") < 2:
            fail(f"stability on 3 ranks: {name} differs from the serial one's")
    if r1.stdout != r3.stdout:
        fail("stability on 3 ranks: its table differs from the serial one's")
    print("mpi_check: stability on 3 ranks equal to the serial study")

    # 3. Bad input under 3 ranks: exit 2, one line, nobody left waiting.
    for what, args in (("an unknown case", sweep + ["--case", "no_such_case"]),
                       ("an unwritable output", sweep + ["--out", "no/such/folder/x.csv"]),
                       ("a bad --threads", sweep + ["--threads", "0"]),
                       ("run on 3 ranks", [a.forcelab, "run", os.path.join(a.scenes, "dam_break.toml")])):
        r = run(mpirun + ["-np", "3"] + args, a.work)
        lines = [line for line in r.stderr.splitlines() if line.strip()]
        if r.returncode != 2 or len(lines) != 1 or not lines[0].startswith("forcelab:"):
            fail(f"{what} under 3 ranks: exit {r.returncode}, stderr {r.stderr!r} (want 2 and one line)")
        print(f"mpi_check: {what} under 3 ranks: exit 2, {lines[0]}")


if __name__ == "__main__":
    main()
